"""Output files and folders of the command line: checked before any work, written atomically.

Every command that writes (``report --out``, ``urdf --out``, ``map --out``,
``view --html``) checks its path first, so a bad path costs one error line and no
computation, and writes through :func:`pmstiff.atomic.atomic_path` / :func:`~pmstiff.atomic.atomic_write` (a
temporary file in the same folder, then ``os.replace``), so a file is complete or
absent, never half-written. The accepted extensions of each output live here.
"""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

from ..errors import InputError

#: Figure formats of ``pmstiff map --out`` (matplotlib picks the format from the suffix).
FIGURE_EXTENSIONS = (".png", ".pdf", ".svg")
#: Data formats of ``pmstiff map --out`` (the map's numbers rather than a picture).
MAP_DATA_EXTENSIONS = (".csv", ".npz", ".nc")
#: Everything ``pmstiff map --out`` accepts.
MAP_EXTENSIONS = FIGURE_EXTENSIONS + MAP_DATA_EXTENSIONS
#: What ``pmstiff map --machine --out`` accepts (a task-coordinate map: no netCDF layout).
MACHINE_MAP_EXTENSIONS = FIGURE_EXTENSIONS + (".csv", ".npz")
#: ``pmstiff view --html``.
HTML_EXTENSIONS = (".html", ".htm")


def _quote(path) -> str:
    return repr(str(path))


def _expected(extensions) -> str:
    names = list(extensions)
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]


def _existing_ancestor(path: Path) -> Path:
    """The nearest ancestor of ``path`` that exists (``.`` at worst)."""
    for parent in path.parents:
        if parent == Path("") or os.path.lexists(parent):
            return parent if parent != Path("") else Path(".")
    return Path(".")


def _check_writable_folder(folder: Path, option: str, path: Path) -> None:
    """``folder`` exists: it must be a folder and accept a new file (probed, not guessed:
    permission bits say nothing for root, nor for /proc)."""
    if not folder.is_dir():
        raise InputError(f"{option} {_quote(path)}: {_quote(folder)} is a file, not a folder")
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".pmstiff-probe-")
    except OSError as exc:
        raise InputError(f"{option} {_quote(path)}: cannot write in folder {_quote(folder)} "
                         f"({exc.strerror or exc}); expected a writable folder") from None
    os.close(fd)
    os.unlink(probe)


def check_file(path, extensions, option: str = "--out") -> Path:
    """Check an output file path before any work is done.

    Args:
        path: the file to write. extensions: the accepted suffixes (lower case, with dot).
        option: the command-line option, for messages.

    Returns:
        the path.

    Raises:
        InputError: empty path, no or unknown extension, a folder at the path, a
            parent that is a file or does not exist, or a folder that cannot be written.
    """
    text = "" if path is None else str(path)
    if text.strip() == "":
        raise InputError(f"{option} {_quote(text)}: expected a file name ending in "
                         f"{_expected(extensions)}")
    p = Path(text)
    if p.is_dir():
        raise InputError(f"{option} {_quote(p)} is a folder: expected a file name ending in "
                         f"{_expected(extensions)}")
    suffix = p.suffix.lower()
    if suffix == "":
        raise InputError(f"{option} {_quote(p)} has no extension: expected a file name ending in "
                         f"{_expected(extensions)}")
    if suffix not in extensions:
        raise InputError(f"{option} {_quote(p)}: unknown extension {suffix!r}, expected "
                         f"{_expected(extensions)}")
    if os.path.lexists(p) and not p.is_file():
        raise InputError(f"{option} {_quote(p)} exists and is not a regular file: expected a "
                         "file to write")
    parent = p.parent
    if not parent.exists():
        ancestor = _existing_ancestor(p)
        if not ancestor.is_dir():
            raise InputError(f"{option} {_quote(p)}: {_quote(ancestor)} is a file, not a folder")
        raise InputError(f"{option} {_quote(p)}: folder {_quote(parent)} does not exist")
    _check_writable_folder(parent, option, p)
    return p


def check_folder(path, option: str = "--out") -> Path:
    """Check an output folder (created later by the writer, parents included).

    Raises:
        InputError: empty path, a file at the path or at an ancestor, or no right
            to create or write the folder.
    """
    text = "" if path is None else str(path)
    if text.strip() == "":
        raise InputError(f"{option} {_quote(text)}: expected a folder name")
    p = Path(text)
    if os.path.lexists(p) and not p.is_dir():
        raise InputError(f"{option} {_quote(p)} is a file: expected a folder")
    _check_writable_folder(p if p.is_dir() else _existing_ancestor(p), option, p)
    return p


#: The files of a folder written by :func:`install_folder`, one name a line.
MANIFEST = ".pmstiff-report"


def install_folder(tmp: Path, out: Path, main: str) -> None:
    """Replace the files that an earlier install put in ``out`` by the complete set in ``tmp``.

    ``main`` (e.g. ``report.md``) is removed first and moved in last, so it never sits beside
    files it does not describe. The previous set is read from the manifest ``MANIFEST`` or from
    the links of the old ``main``; other files in ``out`` stay.
    """
    new = sorted(p.name for p in tmp.iterdir() if p.is_file() and p.name != main)
    out.mkdir(parents=True, exist_ok=True)
    old: set[str] = set()
    if (out / MANIFEST).is_file():
        old |= set((out / MANIFEST).read_text(encoding="utf-8").split())
    if (out / main).is_file():
        old |= set(re.findall(r"\]\(([^)/\\]+)\)", (out / main).read_text(encoding="utf-8")))
    (out / main).unlink(missing_ok=True)
    for name in old - set(new) - {main, MANIFEST}:
        if (out / name).is_file():
            (out / name).unlink()
    (tmp / MANIFEST).write_text("".join(f"{n}\n" for n in [main, *new]), encoding="utf-8")
    for name in [*new, MANIFEST, main]:
        os.replace(tmp / name, out / name)
