"""The files of a description: ``Mechanism.load``'s arguments read into a checked :class:`Description`."""

from __future__ import annotations

from pathlib import Path

from ...deprecation import deprecated
from ...errors import InputError
from . import sidecar
from .sidecar import Description


def read(yaml, urdf=None) -> Description:
    """The description in ``yaml`` (a path; it names its URDF, key ``urdf``, relative to itself) or in
    ``yaml`` and ``urdf``. 0.3's order, the URDF first, still works with a ``DeprecationWarning``.

    Raises:
        InputError: a path that is not a str or Path, a file that cannot be read or is not UTF-8 text, a
            URDF given alone, or a malformed description (as :func:`pmstiff.core.description.sidecar.parse`).
    """
    first, second = yaml, urdf
    for arg in (first,) if second is None else (first, second):
        if not isinstance(arg, (str, Path)):
            raise InputError(f"Mechanism.load({arg!r}): expected the path (str or pathlib.Path) of a YAML "
                             "sidecar, and optionally of its URDF")
    if second is None:
        urdf_path, yaml_path = None, Path(first)
    else:
        yaml_path, urdf_path = Path(first), Path(second)
        if yaml_path.suffix.lower() in (".urdf", ".xml") and urdf_path.suffix.lower() in (".yaml", ".yml"):
            deprecated("Mechanism.load(urdf, yaml)", f"Mechanism.load({str(urdf_path)!r}, "
                       f"urdf={str(yaml_path)!r})", stacklevel=4)
            urdf_path, yaml_path = yaml_path, urdf_path
    yaml_text = _read(yaml_path, "YAML sidecar")
    if second is None and (yaml_path.suffix.lower() in (".urdf", ".xml") or yaml_text.lstrip().startswith("<")):
        raise InputError(f"{str(yaml_path)!r} is a URDF: a machine also needs its YAML sidecar (closures, "
                         "actuated joints, elastic data; docs/format.md). Pass both, "
                         f"Mechanism.load('robot.yaml', urdf={str(yaml_path)!r}), or give the sidecar alone "
                         f"with the key `urdf: {yaml_path.name}`: Mechanism.load('robot.yaml')")
    urdf_text = None if urdf_path is None else _read(urdf_path, "URDF")
    return parse_texts(urdf_text, yaml_text, yaml_path.parent, str(yaml_path),
                       None if urdf_path is None else str(urdf_path))


def parse_texts(urdf_text, yaml_text, base_dir=None, source: str = "<yaml>", urdf_source: str | None = None
                ) -> Description:
    """The description in the URDF and YAML texts (``urdf_text=None``: the URDF the YAML names, relative to
    ``base_dir``).

    Raises:
        InputError: a text that is not a str, or a malformed description.
    """
    for text, what in ((yaml_text, "yaml_text"), (urdf_text, "urdf_text")):
        if not isinstance(text, str) and not (text is None and what == "urdf_text"):
            raise InputError(f"Mechanism.from_texts: {what} = {text!r:.60}: expected the file's text (a str)"
                             + (", or None to read the URDF the YAML names" if what == "urdf_text" else ""))
    return sidecar.parse(yaml_text, source, urdf_text, base_dir, urdf_source or f"{source} (URDF)")


def _read(path: Path, what: str) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read the {what} {str(path)!r} ({exc.strerror}); expected a readable file") \
            from None
    except UnicodeDecodeError as exc:
        raise InputError(f"cannot read the {what} {str(path)!r}: not UTF-8 text (byte 0x{exc.object[exc.start]:02x} "
                         f"at position {exc.start}); expected a text file") from None
