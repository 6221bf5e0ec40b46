"""Closing the loops: closure equations, task coordinates, damped Gauss–Newton.

Closure residuals (exact derivatives, so Gauss–Newton converges quadratically):
- ``6d``: r = log3(R1ᵀ·R2) (rad) and p2 − p1 (m); d log3(R)/dt = Jlog3(R)·R2ᵀ·(ω2 − ω1).
- ``3d``: r = p2 − p1.

Lower-mobility machines have redundant 6D closure rows, so the step is an SVD pseudo-inverse
with a relative tolerance, damped (Levenberg–Marquardt) when a step does not reduce the
residual; configurations are moved with ``pin.integrate`` (nq ≠ nv with spherical joints).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from ...errors import ConvergenceError, InputError
from ..description.sidecar import TASK_COORDINATES
from . import model as model_mod
from .angles import canonical, gimbal_lock, tait_bryan

MAX_ITER = 80
SVD_RTOL = 1e-10


def closure_error(mech, q: np.ndarray, task: dict | None = None, closures=None):
    """Stacked residual ``(m,)`` (m | rad), its derivative ``(m, nv)`` and ``(m,)`` True on length rows.

    ``task`` ``{coordinate: target}`` appends the task coordinates' errors; ``closures`` (positions in
    ``mech.closures``; default all) the loops to close.
    """
    fb = mech.frame_batch(q[None], mech.kin_frames, jacobians=True)
    p, R, J = fb.p[0], fb.R[0], fb.J[0]
    res, jac, lin = [], [], []
    for k1, k2, kind in _chosen(mech.closure_index, closures):
        if kind == "6d":
            Rrel = R[k1].T @ R[k2]
            res.append(pin.log3(Rrel))
            jac.append(pin.Jlog3(Rrel) @ R[k2].T @ (J[k2, 3:] - J[k1, 3:]))
            lin.append(np.zeros(3, bool))
        res.append(p[k2] - p[k1])
        jac.append(J[k2, :3] - J[k1, :3])
        lin.append(np.ones(3, bool))
    if task:
        kt = mech.task_index
        order = mech.task.rotation_order
        values, rates = task_coordinates(p[kt], R[kt], J[kt], order)
        goal = canonical(task, np.array(list(task.values()), float), order)   # the middle angle within ±90°
        for name, target in zip(task, goal):
            i = TASK_COORDINATES.index(name)
            err = values[i] - target
            if i >= 3:
                err = (err + np.pi) % (2 * np.pi) - np.pi
            res.append(np.atleast_1d(err))
            jac.append(rates[i][None])
            lin.append(np.array([i < 3]))
    if not res:
        return np.zeros(0), np.zeros((0, mech.model.nv)), np.zeros(0, bool)
    return np.concatenate(res), np.concatenate(jac), np.concatenate(lin)



def _chosen(items, closures):
    return list(items) if closures is None else [c for k, c in enumerate(items) if k in closures]


def task_coordinates(p: np.ndarray, R: np.ndarray, J: np.ndarray | None, order: str):
    """All six coordinates (x, y, z, rx, ry, rz) of a frame and their derivatives ``(6, nv)``.

    R = R_a(a)·R_b(b)·R_c(c) for ``order`` "abc" (intrinsic); the angle about axis x is rx etc.
    """
    idx = ["xyz".index(a) for a in order]
    angles = tait_bryan(np.asarray(R)[None], *idx)[0]
    values = np.empty(6)
    values[:3] = p
    for axis, angle in zip(order, angles):
        values[3 + "xyz".index(axis)] = angle
    if J is None:
        return values, None
    # ω = e_a·ȧ + R_a·e_b·ḃ + R_a·R_b·e_c·ċ (world axes): invert for the angle rates.
    e = np.eye(3)
    Ra = Rotation.from_euler(order[0], angles[0]).as_matrix()
    Rb = Rotation.from_euler(order[1], angles[1]).as_matrix()
    E = np.stack([e[idx[0]], Ra @ e[idx[1]], Ra @ Rb @ e[idx[2]]], 1)
    angle_rates = np.linalg.solve(E, J[3:])
    rates = np.empty((6, J.shape[1]))
    rates[:3] = J[:3]
    for k, axis in enumerate(order):
        rates[3 + "xyz".index(axis)] = angle_rates[k]
    return values, rates


def solve(mech, q0: np.ndarray, free_v: np.ndarray, task: dict | None, what: str, closures=None) -> np.ndarray:
    """Close the loops from ``q0`` moving only the velocity coordinates where ``free_v`` (``closures``: the
    loops to close, as :func:`closure_error`'s).

    Raises:
        ConvergenceError: the residual stays above the tolerance (names ``what``).
    """
    model = mech.model
    tol = 1e-12 * max(1.0, mech.length_scale)
    L = mech.length_scale
    scale = mech.v_scale[free_v]
    q = q0.copy()
    err, jac, lin = closure_error(mech, q, task, closures)
    if err.size == 0:
        return q
    rows = np.where(lin, 1.0 / L, 1.0)          # residual in units of rotation (m / m)
    norm, lam = np.linalg.norm(err), 1e-12
    for _ in range(MAX_ITER):
        A = rows[:, None] * jac[:, free_v] * scale[None, :]
        U, s, Vt = np.linalg.svd(A, full_matrices=False)
        if s.size == 0 or s[0] == 0:
            break
        keep = s > SVD_RTOL * s[0]
        s, U, Vt = s[keep], U[:, keep], Vt[keep]
        step = np.zeros(model.nv)
        step[free_v] = -scale * (Vt.T @ ((s / (s**2 + lam * s[0] ** 2)) * (U.T @ (rows * err))))
        trial = pin.integrate(model, q, step)
        trial_err, trial_jac, _ = closure_error(mech, trial, task, closures)
        trial_norm = np.linalg.norm(trial_err)
        if trial_norm < norm:
            q, err, jac, norm = trial, trial_err, trial_jac, trial_norm
            lam = max(lam * 0.1, 1e-16)
            if norm == 0.0:
                break
        elif norm < tol:
            break
        else:
            lam *= 100.0
            if lam > 1e4:
                break
    if not norm < tol:
        hint = ""
        A = rows[:, None] * jac[:, free_v] * scale[None, :]
        rank = int((np.linalg.svd(A, compute_uv=False) > SVD_RTOL * max(np.abs(A).max(), 1e-300)).sum())
        if norm < 1e-6 * max(1.0, L) and rank < A.shape[0]:
            hint = (f"; the rows are dependent there (rank {rank} of {A.shape[0]}): an overconstrained machine "
                    "closes only where its geometry is consistent to the tolerance (a planar machine's 6d welds "
                    "need it exactly planar, docs/format.md 6), or this is a singular pose")
        raise ConvergenceError(f"{mech.name}: {what} did not converge: closure residual {norm:.3g} "
                               f"(m | rad) > {tol:.3g}, largest {_largest(mech, err, rows, task, closures)}; expected values "
                               f"of an assembled pose{hint}")
    return q


def _largest(mech, err: np.ndarray, rows: np.ndarray, task: dict | None, closures=None) -> str:
    """Where the residual ``err`` (rows of :func:`closure_error`) is largest (lengths per unit of the
    machine's size ``rows``): ``at closure [frame1, frame2]`` (names the limb) or ``in task coordinate z``."""
    scaled = np.abs(err * rows)
    k = 0
    where, worst = "", -1.0
    for c in _chosen(mech.closures, closures):
        size = 6 if c.kind == "6d" else 3
        v = float(scaled[k:k + size].max())
        if v > worst:
            where, worst = f"at closure [{c.frame1}, {c.frame2}]", v
        k += size
    for name in (task or {}):
        if float(scaled[k]) > worst:
            where, worst = f"in task coordinate {name}", float(scaled[k])
        k += 1
    return where


def is_batch(actuators, task, on_invalid: str = "raise") -> bool:
    """Whether an assembly request is a batch (actuators ``(N, n_act)`` or task arrays).

    Raises:
        InputError: neither or both of ``actuators`` and ``task``, or a bad ``on_invalid``.
    """
    if (actuators is None) == (task is None):
        raise InputError("assemble: expected exactly one of actuators=[...] or task={...}")
    if on_invalid not in ("raise", "nan"):
        raise InputError(f"on_invalid = {on_invalid!r}: expected 'raise' or 'nan'")
    try:
        if actuators is not None:
            return np.ndim(actuators) == 2
        return isinstance(task, dict) and any(np.ndim(v) >= 1 for v in task.values())
    except (TypeError, ValueError):
        return False


def assemble(mech, actuators, task, q0, on_invalid: str = "raise") -> np.ndarray:
    """One pose of :meth:`pmstiff.core.mechanism.Mechanism.assemble` (see there).

    From ``q0`` (default: home) first; when that does not converge, by continuation along the straight
    line from ``q0``'s values to the target (:func:`attempts`), as a batch continues from its solved
    neighbours. With ``on_invalid="nan"``, NaN where the values are not finite or the loops do not close.
    """
    is_batch(actuators, task, on_invalid)
    q = mech.home.copy() if q0 is None else mech.check_q(q0).copy()
    free = np.ones(mech.model.nv, bool)
    if actuators is not None:
        try:
            values = np.asarray(actuators, float)
        except (TypeError, ValueError):
            raise InputError(f"actuators = {actuators!r}: expected {len(mech.actuators)} numbers") from None
        n = len(mech.actuators)
        if values.ndim > 1 or values.size != n:
            raise InputError(f"actuators = {values.tolist()!r} (shape {values.shape}): expected {n} values "
                             f"(m | rad) for {list(mech.actuators)}, or (N, {n}) for a batch")
        if not np.isfinite(values).all():
            if on_invalid == "nan":
                return np.full(mech.model.nq, np.nan)
            raise InputError(f"actuators = {values.tolist()!r} is not finite: expected {n} finite values "
                             f"(m | rad) for {list(mech.actuators)}")
        free[mech.actuator_v] = False
        what = f"assembly for actuators {[float(v) for v in values]}"
        start = mech.actuator_values(q)

        def attempt(x):
            return lambda q_from: solve(mech, _with_values(mech, q_from, x), free, None, what)
        turns = ~actuator_slides(mech)                   # a revolute actuator's way: the short way round
        return attempts(mech, q, start, values, turns, attempt, what, on_invalid)
    if mech.task is None:
        raise InputError(f"{mech.description.source}: no key task; expected task: {{coordinates: "
                         "[...]}} to assemble from task coordinates")
    check_task_keys(mech, task)
    target = {}
    for k, v in task.items():
        try:
            if isinstance(v, (str, bytes, bool)):
                raise TypeError
            target[k] = float(v)
        except (TypeError, ValueError):
            raise InputError(f"task[{k!r}] = {v!r}: expected a number (m | rad)") from None
    bad = [k for k, v in target.items() if not np.isfinite(v)]
    if bad:
        if on_invalid == "nan":
            return np.full(mech.model.nq, np.nan)
        raise InputError(f"task[{bad[0]!r}] = {target[bad[0]]} is not finite: expected a finite number (m | rad)")
    names = list(target)
    locked = gimbal_lock(names, np.array(list(target.values())), mech.task.rotation_order)
    if locked:
        if on_invalid == "nan":
            return np.full(mech.model.nq, np.nan)
        raise InputError(f"task: {locked}")
    goal = np.array([target[k] for k in names])
    angles = np.array([k not in ("x", "y", "z") for k in names])
    values = mech.task_values(q)
    start = np.array([values[k] for k in names])
    what = f"assembly for task {target}"

    def attempt(x):
        return lambda q_from: solve(mech, q_from, free, dict(zip(names, x)), what)
    return attempts(mech, q, start, goal, angles, attempt, what, on_invalid)


def actuator_slides(mech) -> np.ndarray:
    """``(n_act,)`` True on the prismatic actuators (``name_mot`` order)."""
    return np.array([model_mod.slides(mech.model.joints[mech.model.getJointId(a)]) for a in mech.actuators], bool)


def check_task_keys(mech, task) -> None:
    """Raises InputError unless ``task`` is a dict with a value for each of the YAML's task coordinates,
    naming the keys it has that are not among them and those it lacks."""
    names = list(mech.task.coordinates)
    if not isinstance(task, dict):
        raise InputError(f"task = {task!r}: expected a dict with a value for each of {names}")
    unknown = [k for k in task if k not in names]
    missing = [k for k in names if k not in task]
    if unknown or missing:
        said = [f"unknown key{'s' * (len(unknown) > 1)} {unknown}"] if unknown else []
        said += [f"no value for {missing}"] if missing else []
        raise InputError(f"task = {task!r}: {'; '.join(said)}; expected a value for each of {names} (the task "
                         f"coordinates of {mech.description.source})")


def _with_values(mech, q, values) -> np.ndarray:
    """``q`` with the actuators set to ``values`` (m | rad, ``name_mot`` order)."""
    q = q.copy()
    for name, value in zip(mech.actuators, values):
        i, vals = model_mod.joint_values(mech.model, name, float(value))
        q[i:i + len(vals)] = vals
    return q


#: Smallest step of the continuation of :func:`attempts`, as a share of the way (of the largest step, for
#: a pose more than 1 / MIN_SHARE largest steps off).
MIN_SHARE = 1.0 / 512
#: Largest step of that continuation (rad; lengths in machine sizes): a pose farther from its start is
#: reached along the line in steps of at most this, so that it stays on the start's assembly branch; in
#: at most MAX_STEPS steps (a pose more than 10 machine sizes off: longer ones).
MAX_STEP = 0.1
MAX_STEPS = 100


def attempts(mech, q0, start, goal, angles, attempt, what: str, on_invalid: str, max_step: float = MAX_STEP) -> np.ndarray:
    """The configuration at ``goal`` (task or actuator values): from ``q0`` directly where it is within
    :data:`MAX_STEP` of ``start``, else by continuation (and directly if that does not get there).

    ``attempt(x)`` returns the solver of the values ``x`` from a configuration. The continuation walks
    the straight line from ``start`` (``q0``'s values; angles the short way round) to ``goal``, each step
    from the last solved configuration, doubling a step that converges (up to :data:`MAX_STEP`, or a
    :data:`MAX_STEPS`-th of the way) and halving one that does not, down to :data:`MIN_SHARE` of the way
    (or of the largest step), measured in radians (lengths divided by the machine's size). A large step
    from ``q0`` may land on another assembly branch (another working mode of a limb): a pose far off is
    reached in steps (``max_step``: inf where the branch does not matter, as whether a limb reaches).
    """
    way = goal - start
    way[angles] = (way[angles] + np.pi) % (2 * np.pi) - np.pi
    metric = np.where(angles, 1.0, 1.0 / mech.length_scale)
    longest = max(max_step / max(float(np.linalg.norm(way * metric)), 1e-300), 1.0 / MAX_STEPS)  # of the way
    first = None
    if longest >= 1.0:
        try:
            return attempt(goal)(q0)
        except ConvergenceError as exc:
            first = exc
    q, s, ds = q0, 0.0, min(0.5, longest)
    while ds >= MIN_SHARE * min(1.0, longest):
        t = min(1.0, s + ds)
        try:
            q = attempt(goal if t == 1.0 else start + t * way)(q)
        except ConvergenceError:
            ds /= 2
            continue
        if t == 1.0:
            return q
        s, ds = t, min(2 * ds, longest)
    if first is None:
        try:
            return attempt(goal)(q0)
        except ConvergenceError as exc:
            first = exc
    if on_invalid == "nan":
        return np.full(mech.model.nq, np.nan)
    head, sep, tail = str(first).rpartition("; expected")
    raise ConvergenceError(f"{head} (from the start; by continuation from it the loops close up to {s:.0%} of "
                           f"the way){sep}{tail}") from None


def assemble_grid(mech, centre: dict, axes: tuple[str, str], a, b, *, on_wave=None):
    """Configurations over a grid of two task coordinates, the others at ``centre`` (SI).

    One batched assembly (:mod:`pmstiff.core.kinematics.batch_assembly`): each pose starts from its nearest
    solved neighbour, the first from the machine's home, so the grid stays on home's assembly
    branch. A pose whose loops do not close is left out. ``on_wave(done, N)``: after each wave of
    the continuation (:meth:`pmstiff.core.kinematics.linkage.Linkage.assemble`), a progress bar.

    Returns:
        (qs ``(M, nq)``, where): the configurations found and their grid indices ``(i, j)``
        (``a[i]``, ``b[j]``).
    """
    A, B = np.meshgrid(np.asarray(a, float), np.asarray(b, float), indexing="ij")
    Q = mech.assemble(task=dict(centre, **{axes[0]: A.ravel(), axes[1]: B.ravel()}), on_invalid="nan",
                      on_wave=on_wave)
    ok = np.isfinite(Q).all(1)
    nb = A.shape[1]
    where = [(int(k // nb), int(k % nb)) for k in np.flatnonzero(ok)]
    return Q[ok], where
