"""A tool path as :mod:`pmstiff.core.machining.path` takes it: task poses and the wrench at the tool for each (docs/path.md).

Two spellings: a dict of arrays of task coordinates in SI (m, rad), as ``Mechanism.assemble(task=...)``
takes it, or a CSV file whose header names the task coordinates, in mm and degrees, and optionally the
six wrench columns ``fx, fy, fz`` (N) and ``mx, my, mz`` (N·m), base axes, at the tool.
"""

from __future__ import annotations

import csv
import math
import sys
import warnings
from pathlib import Path

import numpy as np

from ...errors import InputError, PmStiffWarning
from ..description.sidecar import TASK_COORDINATES
from ..spatial.screws import wrench_rows

#: The wrench columns of a path CSV (N, N·m at the tool, base axes), linear first.
WRENCH_COLUMNS = ("fx", "fy", "fz", "mx", "my", "mz")
#: A path's translations (m) below this share of the machine's size look like metres typed for mm (CSV),
#: above its inverse like mm typed for metres (dict).
UNIT_SLIP = 0.01


def read(mech, path, wrenches) -> tuple[dict, np.ndarray]:
    """(task ``{coordinate: (N,)}`` in m | rad, wrenches ``(N, 6)`` at the tool in N, N·m).

    Args:
        path: a dict ``{coordinate: array}`` (SI, every task coordinate of the YAML, arrays broadcast
            together and flattened), or a CSV file (str | Path) as the module says.
        wrenches: ``(6,)`` one wrench for every point, ``(N, 6)`` one each, or None to take the CSV's
            wrench columns.

    Raises:
        InputError: no task in the description; unknown or missing coordinates or columns; cells that
            are not finite numbers (naming the row and column); wrench columns and ``wrenches`` both
            given, or neither; a wrench count that is not the number of points (the message names both).

    Warns:
        PmStiffWarning: translations that look like the wrong unit (m for mm in a CSV, mm for m in a
            dict), or dict rotations past 2π (degrees for radians).
    """
    task, from_file = poses(mech, path)
    n = len(next(iter(task.values())))
    if from_file is not None and wrenches is not None:
        raise InputError(f"{path}: the file has the wrench columns {list(WRENCH_COLUMNS)} and wrenches were given "
                         "too; expected one of them")
    if from_file is None and wrenches is None:
        raise InputError(f"wrenches = None for a path of {n} points: expected (6,) one wrench for all, ({n}, 6) "
                         "one per point (N, N·m at the tool, base axes; zeros for none), or wrench columns "
                         f"{list(WRENCH_COLUMNS)} in the CSV")
    w = wrench_rows(from_file if from_file is not None else wrenches, n)
    return task, np.array(w, float)


def poses(mech, path) -> tuple[dict, np.ndarray | None]:
    """(task ``{coordinate: (N,)}`` in m | rad, the CSV's wrench columns ``(N, 6)`` in N, N·m or None).

    Raises and warns as :func:`read`, but for the wrenches (the caller pairs them with the file's).
    """
    if mech.task is None:
        raise InputError(f"{mech.description.source}: no key task; a path is a sequence of task poses, expected "
                         "task: {coordinates: [...]} in the YAML")
    if isinstance(path, (str, Path)):
        return _read_csv(mech, Path(path))
    if isinstance(path, dict):
        return _from_dict(mech, path), None
    raise InputError(f"path = {type(path).__name__}: expected a dict {{coordinate: array}} of the task "
                     f"coordinates {list(mech.task_coordinates)} (m, rad) or the path of a CSV file (mm, degrees)")


def _caller_level() -> int:
    """The ``stacklevel`` that points a warning at the first frame outside pmstiff (the user's call)."""
    level, frame = 1, sys._getframe(1)
    package = str(Path(__file__).resolve().parents[1])
    while frame is not None and str(Path(frame.f_code.co_filename).resolve()).startswith(package):
        frame, level = frame.f_back, level + 1
    return level


def _from_dict(mech, path: dict) -> dict:
    names = mech.task_coordinates
    _same_names(list(path), names, "path", "keys")
    try:
        raw = [np.asarray(path[c]) for c in names]
        if any(a.dtype.kind not in "iuf" for a in raw):        # no booleans, strings, complex or objects
            raise TypeError
        arrays = np.broadcast_arrays(*(a.astype(float) for a in raw))
    except (TypeError, ValueError):
        raise InputError(f"path {_short(path)}: expected arrays of numbers (m, rad) that broadcast together, one "
                         f"per task coordinate {list(names)}") from None
    task = {c: a.ravel().copy() for c, a in zip(names, arrays)}
    if len(task[names[0]]) == 0:
        raise InputError("path of 0 points: expected at least one pose")
    lengths = [np.abs(task[c]) for c in names if c in ("x", "y", "z")]
    if lengths and np.nanmax(np.concatenate(lengths)) > mech.length_scale / UNIT_SLIP:
        warnings.warn(f"path: a translation of {np.nanmax(np.concatenate(lengths)):g} m, over "
                      f"{1 / UNIT_SLIP:g} times the machine's size ({mech.length_scale:.3g} m); a dict path is in "
                      "metres (mm belong in a CSV)", PmStiffWarning, stacklevel=_caller_level())
    angles = [np.abs(task[c]) for c in names if c.startswith("r")]
    if angles and np.nanmax(np.concatenate(angles)) > 2 * math.pi:
        warnings.warn(f"path: a rotation of {np.nanmax(np.concatenate(angles)):g} rad, past 2π; a dict path is in "
                      "radians (degrees belong in a CSV)", PmStiffWarning, stacklevel=_caller_level())
    return task


def _read_csv(mech, file: Path) -> tuple[dict, np.ndarray | None]:
    names = mech.task_coordinates
    try:
        with file.open(encoding="utf-8-sig", newline="") as fh:         # -sig: a spreadsheet's byte-order mark
            rows = [r for r in csv.reader(fh) if r and any(cell.strip() for cell in r)]
    except OSError as exc:
        raise InputError(f"cannot read the path {str(file)!r} ({exc.strerror}); expected a readable CSV file") \
            from None
    except UnicodeDecodeError:
        raise InputError(f"cannot read the path {str(file)!r}: not UTF-8 text; expected a CSV file") from None
    if len(rows) < 2:
        raise InputError(f"{file}: {len(rows)} line(s); expected a header naming the task coordinates "
                         f"{list(names)} (mm, degrees) and at least one row")
    header = [h.strip().lower() for h in rows[0]]
    wrench_cols = [h for h in header if h in WRENCH_COLUMNS]
    if len(set(header)) != len(header):
        raise InputError(f"{file}: header {header} names a column twice; expected distinct columns")
    _same_names([h for h in header if h not in WRENCH_COLUMNS], names, str(file), "columns",
                f" and optionally the wrench columns {list(WRENCH_COLUMNS)}")
    if wrench_cols and len(wrench_cols) != 6:
        missing = [c for c in WRENCH_COLUMNS if c not in wrench_cols]
        raise InputError(f"{file}: wrench columns {wrench_cols} without {missing}; expected all six "
                         f"{list(WRENCH_COLUMNS)} (N, N·m) or none")
    values = np.empty((len(rows) - 1, len(header)))
    for i, row in enumerate(rows[1:]):
        if len(row) != len(header):
            raise InputError(f"{file}: row {i + 1} has {len(row)} cells; expected {len(header)} as the header")
        for k, cell in enumerate(row):
            try:
                values[i, k] = float(cell)
            except ValueError:
                raise InputError(f"{file}: row {i + 1}, column {header[k]}: got {cell.strip()!r}; expected a "
                                 "number") from None
            if not math.isfinite(values[i, k]):        # 'nan', 'inf': a hole in the table, not a pose
                raise InputError(f"{file}: row {i + 1} (path point {i}), column {header[k]}: got "
                                 f"{cell.strip()!r}; expected a finite number")
    col = {h: values[:, k] for k, h in enumerate(header)}
    task = {c: col[c] * (1e-3 if c in ("x", "y", "z") else math.pi / 180) for c in names}
    lengths = [np.abs(task[c]) for c in names if c in ("x", "y", "z")]
    if lengths and np.nanmax(np.concatenate(lengths)) < UNIT_SLIP * mech.length_scale:
        warnings.warn(f"{file}: every translation is under {UNIT_SLIP * mech.length_scale * 1e3:.3g} mm "
                      f"({UNIT_SLIP:g} of the machine's size, {mech.length_scale * 1e3:.4g} mm): a path CSV is in "
                      "mm (metres typed?)", PmStiffWarning, stacklevel=_caller_level())
    w = np.column_stack([col[c] for c in WRENCH_COLUMNS]) if wrench_cols else None
    return task, w


def _same_names(given, names, where: str, what: str, more: str = "") -> None:
    unknown = [g for g in given if g not in names]
    missing = [c for c in names if c not in given]
    if unknown or missing:
        hint = [u for u in unknown if u in TASK_COORDINATES]
        why = f" ({hint} are not task coordinates of this machine)" if hint else ""
        raise InputError(f"{where}: {what} {list(given)}: unknown {unknown}, missing {missing}{why}; expected "
                         f"the task coordinates {list(names)}{more}")


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
