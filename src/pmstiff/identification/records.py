"""Measurement records: poses, applied wrenches, target points and their measured displacements.

Loads and displacements are **differences between the loaded and the unloaded state** at the same
commanded pose (measure, hang the load, measure again): the machine's own weight then cancels and the
linear model's D = C_M·w is the prediction. Wrenches are at the platform frame's origin o, base axes
(N, N·m); target points are in the platform frame (m); displacements in base axes (m); the optional
platform rotation is a small rotation vector (rad, base axes). The CSV layout is in docs/identify.md.
"""

from __future__ import annotations

import csv
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..atomic import atomic_write
from ..errors import ConvergenceError, InputError, PmStiffError, PmStiffWarning, UnreachablePoseError

__all__ = ["Records", "records", "read_records", "write_records", "WRENCH", "TARGET", "DISPLACEMENT", "ROTATION"]

WRENCH = ("fx", "fy", "fz", "mx", "my", "mz")
TARGET = ("px", "py", "pz")
DISPLACEMENT = ("dx", "dy", "dz")
ROTATION = ("drx", "dry", "drz")
FAR = 2.0            # machine sizes: a target farther from o than this is not on the platform (or in mm)
LARGE = 0.05         # machine sizes: a measured displacement larger than this is not small (or in mm)
FAR_POSE = 10.0      # machine sizes: a record's position this far from the base origin that does not assemble (mm?)


@dataclass(frozen=True)
class Records:
    """A set of N measurement records (T target points each), SI units.

    Attributes:
        q: ``(N, nq)`` assembled configurations.
        wrench: ``(N, 6)`` load at o, base axes (N, N·m): loaded minus unloaded.
        targets: ``(N, T, 3)`` target points in the platform frame (m).
        displacement: ``(N, T, 3)`` measured displacements, base axes (m), or ``None`` (a plan).
        rotation: ``(N, 3)`` measured platform rotations (rad, base axes), or ``None``.
    """

    q: np.ndarray
    wrench: np.ndarray
    targets: np.ndarray
    displacement: np.ndarray | None = None
    rotation: np.ndarray | None = None

    def __post_init__(self) -> None:
        N = len(np.asarray(self.q))
        T = np.shape(self.targets)[1] if np.ndim(self.targets) == 3 else -1
        for what, a, shape in (("q", self.q, (N, np.shape(self.q)[-1])), ("wrench", self.wrench, (N, 6)),
                               ("targets", self.targets, (N, T, 3)), ("displacement", self.displacement, (N, T, 3)),
                               ("rotation", self.rotation, (N, 3))):
            if a is not None and (not isinstance(a, np.ndarray) or a.shape != shape or a.dtype.kind != "f"):
                raise InputError(f"Records: {what} of shape {np.shape(a)}; expected float arrays of shape {shape} "
                                 "for N records of T targets (records(...) builds them)")
        for a in (self.q, self.wrench, self.targets, self.displacement, self.rotation):
            if isinstance(a, np.ndarray):
                a.setflags(write=False)               # frozen: the arrays too

    def __len__(self) -> int:
        return len(self.q)

    def subset(self, index) -> "Records":
        """The records at ``index`` (an index array, or a boolean mask of the N records).

        Raises:
            InputError: an index that is not an integer of 0…N − 1, a mask of another length, no record."""
        index = np.asarray(index)
        if index.dtype == bool and index.shape == (len(self),):
            index = np.flatnonzero(index)
        if index.dtype.kind not in "iu" or not index.size or not ((index >= -len(self)) & (index < len(self))).all():
            raise InputError(f"subset({index.tolist()!r:.80}): expected record indices 0…{len(self) - 1} (at least "
                             "one), or a boolean mask of the records")
        pick = lambda a: None if a is None else a[index]
        return Records(pick(self.q), pick(self.wrench), pick(self.targets), pick(self.displacement),
                       pick(self.rotation))

    def with_measurements(self, displacement, rotation=None, *, length_scale: float | None = None) -> "Records":
        """The same poses and loads with these measurements (``(N, T, 3)`` m; ``(N, 3)`` rad).

        Warns:
            PmStiffWarning: a displacement over 5 % of ``length_scale`` (the machine's size, m; default: the
                targets' largest distance from o) is beyond small deflections (mm?)."""
        d = _measured(displacement, "displacement", self.targets.shape)
        L = length_scale or float(np.linalg.norm(self.targets, axis=-1).max()) or None
        if L is not None:
            _warn_large(d, L, "the machine's size" if length_scale else "the targets' farthest distance from o")
        return Records(self.q, self.wrench, self.targets, d,
                       None if rotation is None else _measured(rotation, "rotation", (len(self.q), 3)))


def _measured(a, what: str, shape: tuple) -> np.ndarray:
    """A measurement of exactly ``shape`` (one per record and target; ``(N, 3)`` for one target), not
    broadcast: a measurement repeated across records or targets is a slip, not data."""
    try:
        x = np.array(a, float)
    except (TypeError, ValueError):
        raise InputError(f"{what}: got {a!r:.80}; expected numbers of shape {shape}") from None
    if x.shape != shape and not (len(shape) == 3 and shape[1] == 1 and x.shape == (shape[0], 3)):
        raise InputError(f"{what}: got shape {x.shape}; expected {shape}, one measurement per record"
                         + (" and target" if len(shape) == 3 else "") + " (m | rad)")
    return _array(x.reshape(shape), what, shape)


def _array(a, what: str, shape: tuple) -> np.ndarray:
    try:
        x = np.array(a, float)                 # a copy: the records never share the caller's arrays
    except (TypeError, ValueError):
        raise InputError(f"{what}: got {a!r:.80}; expected numbers of shape {shape}") from None
    if x.shape != shape:
        try:
            x = np.broadcast_to(x, shape).copy()
        except ValueError:
            raise InputError(f"{what}: got shape {x.shape}; expected {shape}") from None
    bad = np.argwhere(~np.isfinite(x))
    if len(bad):
        raise InputError(f"{what}: value {float(x[tuple(bad[0])])!r} at index {tuple(int(i) for i in bad[0])} (record "
                         f"{int(bad[0][0])}); expected finite numbers (SI units)")
    return x


def records(m, *, q=None, task=None, actuators=None, wrench, targets, displacement=None,
            rotation=None, at=None) -> Records:
    """Records from arrays: the poses by exactly one of ``q`` ``(N, nq)``, ``task`` (``{coordinate: (N,)}``,
    m | rad) or ``actuators`` ``(N, n_act)`` (m | rad); ``wrench`` ``(N, 6)`` or ``(6,)`` at o, base axes
    (N, N·m); ``targets`` ``(T, 3)`` or ``(N, T, 3)`` in the platform frame (m); ``displacement``
    ``(N, T, 3)`` measured, base axes (m), or None for a plan; ``rotation`` ``(N, 3)`` rad or None.
    ``at``: ``(3,)`` or ``(N, 3)`` the point of the platform (platform frame, m; a tool tip, a hook) where
    the wrench acts, base axes still: it is moved to o (moment m_o = m + (R·p) × f).

    Raises:
        InputError: none or several pose inputs, shapes that do not match, values that are not finite.
        UnreachablePoseError: a pose where the loops do not close (the message names the record).

    Warns:
        PmStiffWarning: a target farther than 2 machine sizes from o, or a displacement over 5 % of the
            machine's size (millimetres where metres are expected?).
    """
    if sum(x is not None for x in (q, task, actuators)) != 1:
        raise InputError("records: expected exactly one of q=, task= or actuators= for the poses")
    if q is not None:
        try:
            qs = np.atleast_2d(np.array(q, float))
        except (TypeError, ValueError):
            raise InputError(f"records: q = {q!r:.60}; expected configurations (N, {m.model.nq})") from None
        if qs.ndim != 2 or qs.shape[1] != m.model.nq:
            raise InputError(f"records: q of shape {qs.shape}; expected (N, {m.model.nq})")
        bad = np.flatnonzero(~np.isfinite(qs).all(1))
        if len(bad):
            raise InputError(f"records: q of record {int(bad[0])} is not finite; expected configurations")
        res = [m.closure_residual(x) for x in qs]
        far = [i for i, r in enumerate(res) if not r <= 1e-9 * max(1.0, m.length_scale)]
        if far:
            raise UnreachablePoseError(f"records: record {far[0]}'s q does not close the loops (residual "
                                       f"{res[far[0]]:.3g}); expected assembled configurations (Mechanism.assemble)")
    else:
        qs = _assemble(m, task, actuators)
    N = len(qs)
    if wrench is None or isinstance(wrench, (bool, str)) or np.asarray(wrench).dtype.kind not in "iuf":
        raise InputError(f"wrench = {wrench!r:.60}; expected numbers (6,) or (N, 6) at o, base axes (N, N·m)")
    w = _array(wrench, "wrench", (N, 6))
    if at is not None:
        p = _array(at, "at", (N, 3))
        for i in range(N):
            r = m.placement(qs[i], m.platform_frame).rotation @ p[i]
            w[i, 3:] += np.cross(r, w[i, :3])
    try:
        shape = np.array(targets, float).shape
    except (TypeError, ValueError):
        raise InputError(f"targets = {targets!r:.60}; expected (T, 3) or (N, T, 3) points (m)") from None
    if len(shape) not in (2, 3) or shape[-1] != 3 or shape[-2] == 0:
        raise InputError(f"targets: got shape {shape}; expected (T, 3) or (N, T, 3) points (m), T ≥ 1")
    t = _array(targets, "targets", (N,) + tuple(shape[-2:]))
    d = None if displacement is None else _measured(displacement, "displacement", t.shape)
    r = None if rotation is None else _measured(rotation, "rotation", (N, 3))
    L = m.length_scale
    if (np.linalg.norm(t, axis=-1) > FAR * L).any():
        warnings.warn(f"targets: a point {np.linalg.norm(t, axis=-1).max():.4g} m from the platform origin, more "
                      f"than {FAR:g} machine sizes ({L:.3g} m): outside the platform's body, or in mm? SI units "
                      "(m) expected", PmStiffWarning, stacklevel=2)
    if d is not None:
        _warn_large(d, L)
    return Records(qs, w, t, d, r)


def _warn_large(d: np.ndarray, L: float, what: str = "the machine's size") -> None:
    if np.abs(d).max() > LARGE * L:
        warnings.warn(f"displacement: {np.abs(d).max():.4g} m is more than {LARGE:.0%} of {what} "
                      f"({L:.3g} m), beyond small deflections: in mm? SI units (m) expected", PmStiffWarning,
                      stacklevel=3)


def _assemble(m, task, actuators) -> np.ndarray:
    try:
        if task is not None:
            if not isinstance(task, dict):
                raise InputError(f"records: task = {task!r:.60}; expected {{coordinate: values}}")
            vals = {k: np.atleast_1d(np.asarray(v, float)) for k, v in task.items()}
            n = max([len(v) for v in vals.values()] or [0])
            if not n or any(len(v) not in (1, n) for v in vals.values()):
                raise InputError(f"records: task values of lengths {[len(v) for v in vals.values()]}; expected one "
                                 "length N for every coordinate (or single values)")
            rows = [{k: float(v[i] if len(v) > 1 else v[0]) for k, v in vals.items()} for i in range(n)]
        else:
            a = np.atleast_2d(np.asarray(actuators, float))
            rows = list(a)
        out, q0 = [], None
        for i, row in enumerate(rows):
            if not np.isfinite(list(row.values()) if isinstance(row, dict) else row).all():
                raise InputError(f"records: the pose of record {i} ({_pose(row)}) is not finite; expected finite "
                                 "values (m, rad)")
            try:
                q = m.assemble(task=row, q0=q0) if isinstance(row, dict) else m.assemble(actuators=row, q0=q0)
            except ConvergenceError as exc:
                far = isinstance(row, dict) and any(abs(v) > FAR_POSE * m.length_scale for k, v in row.items()
                                                    if k in ("x", "y", "z"))
                hint = (f" (a position over {FAR_POSE:g} machine sizes, {m.length_scale:.3g} m, from the origin: in mm? "
                        "the records' poses are in m)") if far else ""
                raise UnreachablePoseError(f"records: record {i} ({_pose(row)}) is out of reach{hint}: {exc}") from None
            out.append(q)
            q0 = q
        return np.array(out)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, PmStiffError):
            raise
        raise InputError(f"records: poses could not be read ({exc}); expected numbers (m, rad)") from None


def _pose(row) -> str:
    if isinstance(row, dict):
        return ", ".join(f"{k} = {v:.6g}" for k, v in row.items())
    return "actuators " + ", ".join(f"{v:.6g}" for v in row)


def read_records(m, path: str | Path) -> Records:
    """Records from a CSV file (docs/identify.md): one row per record and target point, a header naming
    ``record``, the pose (the task coordinates or the actuated joints' names), fx..mz, px..pz, dx..dz and
    optionally drx..drz. Rows of one record share its pose, wrench and rotation.

    Raises:
        InputError: unreadable file, missing or unknown columns, non-numbers, records that disagree.
        UnreachablePoseError, Warns: as :func:`records`.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")                   # -sig: a spreadsheet's byte-order mark
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the measurements {str(path)!r} ({getattr(exc, 'strerror', None) or exc}); "
                         "expected a CSV text file") from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    rows = list(csv.reader(lines))
    if len(rows) < 2:
        raise InputError(f"{path}: expected a header line and at least one row of measurements")
    head = [h.strip() for h in rows[0]]
    twice = sorted({h for h in head if head.count(h) > 1})
    if twice:
        raise InputError(f"{path}: header {head}: columns {twice} appear more than once; expected each once")
    task = tuple(m.task_coordinates) if m.task is not None else ()
    pose = [h for h in head if h in task] or [h for h in head if h in m.actuators]
    if not pose:
        raise InputError(f"{path}: no pose columns; expected the task coordinates {list(task)} or the actuated "
                         f"joints {list(m.actuators)}")
    kind = "task" if pose[0] in task else "actuators"
    need = (["record"] + (list(task) if kind == "task" else list(m.actuators)) + list(WRENCH) + list(TARGET)
            + list(DISPLACEMENT))
    missing = [h for h in need if h not in head]
    rot = [h for h in ROTATION if h in head]
    unknown = [h for h in head if h not in need and h not in ROTATION]
    if missing or unknown or rot and len(rot) != 3:
        raise InputError(f"{path}: header {head}: missing {missing}, unknown {unknown}; expected {need} "
                         f"(+ optionally {list(ROTATION)})")
    col = {h: i for i, h in enumerate(head)}
    order, groups = [], {}
    for k, row in enumerate(rows[1:], start=2):
        if len(row) != len(head):
            raise InputError(f"{path}: line {k} has {len(row)} fields; expected {len(head)}")
        vals = {}
        for h in need[1:] + rot:
            try:
                vals[h] = float(row[col[h]])
            except ValueError:
                raise InputError(f"{path}: line {k}, column {h}: got {row[col[h]]!r}; expected a number (SI)") from None
            if not math.isfinite(vals[h]):
                raise InputError(f"{path}: line {k}, column {h}: got {row[col[h]]!r}; expected a finite number (SI)")
        rid = row[col["record"]].strip()
        if rid not in groups:
            order.append(rid)
            groups[rid] = []
        groups[rid].append((k, vals))
    shared = need[1:len(need) - 6] + rot
    T = len(groups[order[0]])
    for rid in order:
        g = groups[rid]
        if len(g) != T:
            raise InputError(f"{path}: record {rid!r} has {len(g)} target rows, record {order[0]!r} {T}; expected "
                             "the same targets in every record")
        for k, vals in g[1:]:
            diff = [h for h in shared if vals[h] != g[0][1][h]]
            if diff:
                raise InputError(f"{path}: line {k}: record {rid!r} changes {diff} between its rows; expected one "
                                 "pose, wrench and rotation per record")
    first = [groups[r][0][1] for r in order]
    poses = ({c: [v[c] for v in first] for c in task} if kind == "task" else None)
    acts = None if kind == "task" else [[v[a] for a in m.actuators] for v in first]
    per = lambda names: np.array([[[vals[h] for h in names] for _, vals in groups[r]] for r in order])
    return records(m, task=poses, actuators=acts, wrench=[[v[h] for h in WRENCH] for v in first],
                   targets=per(TARGET), displacement=per(DISPLACEMENT),
                   rotation=[[v[h] for h in ROTATION] for v in first] if rot else None)


def write_records(path: str | Path, m, recs: Records) -> None:
    """Write ``recs`` as the CSV of :func:`read_records` (task coordinates when the machine has them).

    Raises:
        InputError: ``recs`` not Records, or a plan (no measured displacement)."""
    if not isinstance(recs, Records):
        raise InputError(f"write_records: recs = {type(recs).__name__}; expected Records (records(...))")
    if recs.displacement is None:
        raise InputError("write_records: the records have no measured displacement (a plan); expected "
                         "measurements (Records.with_measurements)")
    task = tuple(m.task_coordinates) if m.task is not None else ()
    head = ["record"] + (list(task) or list(m.actuators)) + list(WRENCH) + list(TARGET) + list(DISPLACEMENT)
    if recs.rotation is not None:
        head += list(ROTATION)
    lines = [",".join(head)]
    for i in range(len(recs)):
        pose = ([m.task_values(recs.q[i])[c] for c in task] if task else list(m.actuator_values(recs.q[i])))
        for t in range(recs.targets.shape[1]):
            vals = [str(i)] + [repr(float(x)) for x in (*pose, *recs.wrench[i], *recs.targets[i, t],
                                                         *recs.displacement[i, t])]
            if recs.rotation is not None:
                vals += [repr(float(x)) for x in recs.rotation[i]]
            lines.append(",".join(vals))
    atomic_write(path, "\n".join(lines) + "\n")
