"""Batched assembly: many poses closed at once, each starting from a solved neighbour.

The closure residual and its derivative are those of :mod:`pmstiff.core.kinematics.assembly`, evaluated for
a stack of configurations (one frame batch, then numpy over the poses). Newton runs on every pose
of a *wave* at once: poses are taken in waves by their distance to the poses already solved (the
task or actuator values scaled by the machine's size, angles as they are), and each starts from
its nearest solved pose (the first wave from the start configuration, as a single-pose
``assemble`` does). A small step from a solved neighbour keeps the assembly branch; docs/format.md
section 4 says how.

The step is the Levenberg–Marquardt (Tikhonov) form of the single-pose solver's damped
pseudo-inverse, δ = −Aᵀ·(A·Aᵀ + μ·I)⁻¹·r (or the column form when A has more rows than
columns), with μ = λ·‖A‖²_F and λ ≥ 1e-12: the directions the single-pose solver truncates are
damped instead, so redundant 6D closure rows do not spoil the step.
"""

from __future__ import annotations

import numba
import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from ...errors import ConvergenceError, InputError
from ..description.sidecar import TASK_COORDINATES
from ..spatial.screws import skew
from . import assembly, compiled_closure, compiled_newton
from . import model as model_mod
from .angles import canonical, gimbal_lock, locked, tait_bryan
from .assembly import MAX_ITER
from .continuation import WAVE_REACH, continuation
from .reach import out_of_reach
from .tree import difference as tree_difference
from .tree import integrate as tree_integrate

LAM_MIN = compiled_newton.LAM_MIN
POLISH = compiled_newton.POLISH           # a pose converged above this fraction of the tolerance takes a chord step


def log3(R: np.ndarray) -> np.ndarray:
    """``(n, 3)`` rotation vectors of ``(n, 3, 3)`` rotations (Pinocchio's ``log3``, batched).

    θ = atan2(s, c) with s = |vee(R − Rᵀ)|/2 = sin θ, c = (tr R − 1)/2, and r = θ/s · vee(R − Rᵀ)/2 (its
    series 1 + θ²/6 + 7θ⁴/360 where s is small and c > 0); scipy's quaternion route for the few rotations
    within 1e-3 of a half-turn, where that quotient loses its digits.
    """
    v = 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], -1)
    s = np.linalg.norm(v, axis=-1)
    c = 0.5 * (R[:, 0, 0] + R[:, 1, 1] + R[:, 2, 2] - 1.0)
    th = np.arctan2(s, c)
    small = s < 1e-4
    f = np.where(small, 1.0 + th**2 / 6 + 7 * th**4 / 360, th / np.where(small, 1.0, s))
    out = f[:, None] * v
    far = (c < 0) & (np.pi - th < 1e-3)
    if far.any():
        out[far] = Rotation.from_matrix(R[far]).as_rotvec()
    return out


def jlog3(R: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``(n, 3, 3)`` Pinocchio's ``Jlog3`` (the inverse right Jacobian of exp) at ``R = exp(r)``."""
    th = np.linalg.norm(r, axis=-1)
    S = skew(r)
    small = th < 1e-2                    # the closed form cancels there: its series instead
    t = np.where(small, 1.0, th)
    # 1/θ² − (1 + cos θ)/(2θ sin θ) = 1/12 + θ²/720 + θ⁴/30240 + …
    c = np.where(small, 1 / 12 + th**2 / 720 + th**4 / 30240, 1 / t**2 - (1 + np.cos(t)) / (2 * t * np.sin(t)))
    return np.eye(3) + 0.5 * S + c[:, None, None] * (S @ S)


def _axis_rotations(axis: int, a: np.ndarray) -> np.ndarray:
    """``(n, 3, 3)`` rotations by ``a`` (rad) about base axis ``axis`` (0, 1, 2)."""
    R = np.zeros((len(a), 3, 3))
    i, j = (axis + 1) % 3, (axis + 2) % 3
    c, s = np.cos(a), np.sin(a)
    R[:, axis, axis] = 1.0
    R[:, i, i], R[:, i, j], R[:, j, i], R[:, j, j] = c, -s, s, c
    return R


def task_values_batch(p, R, J, order: str, angles: bool = True):
    """Batched :func:`pmstiff.core.kinematics.assembly.task_coordinates`: ``(n, 6)`` values, ``(n, 6, nv)`` rates.

    ``angles=False``: positions only (the angle entries are left unset)."""
    n = len(p)
    values = np.empty((n, 6))
    values[:, :3] = p
    if not angles:
        if J is None:
            return values, None
        rates = np.empty((n, 6, J.shape[-1]))
        rates[:, :3] = J[:, :3]
        return values, rates
    idx = ["xyz".index(a) for a in order]
    angles = tait_bryan(R, *idx)
    for k, a in enumerate(idx):
        values[:, 3 + a] = angles[:, k]
    if J is None:
        return values, None
    e = np.eye(3)
    Ra, Rb = _axis_rotations(idx[0], angles[:, 0]), _axis_rotations(idx[1], angles[:, 1])
    E = np.stack([np.broadcast_to(e[idx[0]], (n, 3)), Ra @ e[idx[1]], Ra @ Rb @ e[idx[2]]], -1)
    angle_rates = np.linalg.solve(E, J[:, 3:])
    rates = np.empty((n, 6, J.shape[-1]))
    rates[:, :3] = J[:, :3]
    for k, a in enumerate(idx):
        rates[:, 3 + a] = angle_rates[:, k]
    return values, rates


def closure_error_batch(mech, qs: np.ndarray, task_names=(), targets=None, jacobians: bool = True):
    """Residuals ``(n, m)``, derivatives ``(n, m, nv)`` and ``(m,)`` True on length rows.

    The rows of :func:`pmstiff.core.kinematics.assembly.closure_error`, for ``qs`` ``(n, nq)``; ``targets``
    ``(n, len(task_names))`` appends the task coordinates' errors.
    """
    fb = mech.frame_batch(qs, mech.kin_frames, jacobians=jacobians)
    p, R, J = fb.p, fb.R, fb.J
    res, jac, lin = [], [], []
    for k1, k2, kind in mech.closure_index:
        if kind == "6d":
            Rrel = np.swapaxes(R[:, k1], -1, -2) @ R[:, k2]
            r = log3(Rrel)
            res.append(r)
            if jacobians:
                jac.append(jlog3(Rrel, r) @ np.swapaxes(R[:, k2], -1, -2) @ (J[:, k2, 3:] - J[:, k1, 3:]))
            lin.append(np.zeros(3, bool))
        res.append(p[:, k2] - p[:, k1])
        if jacobians:
            jac.append(J[:, k2, :3] - J[:, k1, :3])
        lin.append(np.ones(3, bool))
    if len(task_names):
        kt = mech.task_index
        values, rates = task_values_batch(p[:, kt], R[:, kt], J[:, kt] if jacobians else None,
                                          mech.task.rotation_order, bool(set(task_names) - {"x", "y", "z"}))
        for c, name in enumerate(task_names):
            i = TASK_COORDINATES.index(name)
            err = values[:, i] - targets[:, c]
            if i >= 3:
                err = (err + np.pi) % (2 * np.pi) - np.pi
            res.append(err[:, None])
            if jacobians:
                jac.append(rates[:, i][:, None])
            lin.append(np.array([i < 3]))
    n, nv = len(qs), mech.model.nv
    if not res:
        return np.zeros((n, 0)), np.zeros((n, 0, nv)), np.zeros(0, bool)
    return (np.concatenate(res, 1), np.concatenate(jac, 1) if jacobians else None, np.concatenate(lin))


def integrate(mech, qs: np.ndarray, vs: np.ndarray) -> np.ndarray:
    """``pin.integrate`` of each row: vectorised on the compiled tree, per pose otherwise."""
    model = mech.model
    if model.nq == model.nv:
        return qs + vs
    if mech.tree_layout is not None:
        return tree_integrate(mech.tree_layout, qs, vs)
    return np.array([pin.integrate(model, q, v) for q, v in zip(qs, vs)])


@numba.njit(cache=True)
def _damped_steps(A, b, lam):
    """Per pose n: :func:`pmstiff.core.kinematics.compiled_newton.damped_step` of ``A`` ``(n, m, k)``, ``b`` ``(n, m)``,
    ``lam`` ``(n,)`` → ``(n, k)``."""
    n, m, k = A.shape
    r = min(m, k)
    out = np.empty((n, k))
    G = np.empty((r, r))
    y = np.empty(r)
    T = np.empty((k, m))
    for p in range(n):
        compiled_newton.damped_step(A[p], b[p], lam[p], G, y, out[p], T)
    return out


def solve_batch(mech, Q0: np.ndarray, free_v: np.ndarray, task_names=(), targets=None, batch: int | None = None):
    """Close the loops of every row of ``Q0`` ``(n, nq)`` moving only the columns ``free_v``.

    Returns:
        (Q ``(n, nq)``, converged ``(n,)``, residual norms ``(n,)``).

    On the compiled pass (:mod:`pmstiff.core.kinematics.compiled_newton`) where the mechanism has one, for a
    batch of ``batch`` poses (default n; a continuation wave: its whole batch, so that the small waves of
    a long path run compiled as its big ones) from :data:`~pmstiff.core.kinematics.compiled_closure.MIN_POSES`,
    else numpy.
    """
    if targets is not None:                             # the middle angle within ±90°: what the residual reaches
        targets = canonical(task_names, targets, mech.task.rotation_order)
    K = compiled_closure.for_batch(mech, len(Q0) if batch is None else batch)
    if K is not None:
        return compiled_newton.solve(mech, K, Q0, free_v, task_names, targets)
    model = mech.model
    L = mech.length_scale
    tol = 1e-12 * max(1.0, L)
    scale = mech.v_scale[free_v]
    Q = np.array(Q0, float)
    n = len(Q)
    err, jac, lin = closure_error_batch(mech, Q, task_names, targets)
    if err.shape[1] == 0:
        return Q, np.ones(n, bool), np.zeros(n)
    rows = np.where(lin, 1.0 / L, 1.0)
    norm = np.linalg.norm(err, axis=1)
    lam = np.full(n, LAM_MIN)
    active = norm >= POLISH * tol
    fresh = np.ones(n, bool)                         # jac is at Q
    tgt = (lambda k: None) if targets is None else (lambda k: targets[k])

    def trial(k, A, b, lam_k, want_J=False):         # q ⊕ the damped step, its residual (and Jacobian)
        step = np.zeros((len(k), model.nv))
        step[:, free_v] = scale * _damped_steps(np.ascontiguousarray(A), np.ascontiguousarray(b), lam_k)
        t = integrate(mech, Q[k], step)
        t_err, t_jac = closure_error_batch(mech, t, task_names, tgt(k), jacobians=want_J)[:2]
        return t, t_err, np.linalg.norm(t_err, axis=1), t_jac

    for _ in range(MAX_ITER):
        idx = np.flatnonzero(active)
        if not idx.size:
            break
        stale = idx[~fresh[idx]]
        if stale.size:
            err[stale], jac[stale] = closure_error_batch(mech, Q[stale], task_names, tgt(stale))[:2]
            fresh[stale] = True
        A = rows[None, :, None] * jac[idx][:, :, free_v] * scale[None, None, :]
        # Far above the tolerance, a trial is evaluated with its Jacobian (as the compiled pass decides)
        far = norm[idx] > compiled_newton.JACOBIAN_ABOVE * tol
        t, t_err, t_norm = np.empty((len(idx), Q.shape[1])), np.empty_like(err[idx]), np.empty(len(idx))
        for sel, want_J in ((far, True), (~far, False)):
            if sel.any():
                t[sel], t_err[sel], t_norm[sel], t_jac = trial(idx[sel], A[sel], rows[None, :] * err[idx[sel]],
                                                               lam[idx[sel]], want_J)
                if want_J:
                    kept = t_norm[sel] < norm[idx[sel]]
                    jac[idx[sel][kept]] = t_jac[kept]
        better = t_norm < norm[idx]
        good = idx[better]
        Q[good], err[good], norm[good], fresh[good] = t[better], t_err[better], t_norm[better], far[better]
        # Kept below the tolerance: converged; above POLISH × it, one chord step polishes (the factor of
        # the step just taken), kept where it lowers the residual, as the compiled pass does.
        done = better & (t_norm < tol)
        polish = done & (t_norm >= POLISH * tol)
        if polish.any():
            k = idx[polish]
            t, t_err, t_norm = trial(k, A[polish], rows[None, :] * err[k], lam[k])[:3]
            lower = t_norm < norm[k]
            Q[k[lower]], err[k[lower]], norm[k[lower]] = t[lower], t_err[lower], t_norm[lower]
        active[idx[done]] = False
        lam[good] = np.maximum(lam[good] * 0.1, LAM_MIN)
        worse = idx[~better]
        lam[worse] *= 100.0
        # A step that no longer helps: stop (converged if below the tolerance).
        active[worse[(norm[worse] < tol) | (lam[worse] > 1e4)]] = False
    return Q, norm < tol, norm


def _check_batch_task(mech, task: dict):
    names = tuple(mech.task.coordinates)
    try:
        arrays = np.broadcast_arrays(*[np.asarray(task[c], float) for c in names])
    except (TypeError, ValueError):
        raise InputError(f"task = {task!r}: expected numbers or arrays of one shape (m | rad) for "
                         f"each of {list(names)}") from None
    return names, np.stack([a.reshape(-1) for a in arrays], 1)


def _finite_rows(X: np.ndarray, names, what: str, on_invalid: str) -> np.ndarray:
    """``(N,)`` True on the rows of ``X`` that are finite; raises for the first other with ``"raise"``."""
    ok = np.isfinite(X).all(1)
    if not ok.all() and on_invalid == "raise":
        bad = int(np.flatnonzero(~ok)[0])
        raise InputError(f"{what} pose {bad} = {dict(zip(names, X[bad].tolist()))} is not finite: expected "
                         "finite values (m | rad)")
    return ok


def _not_locked(mech, names, X: np.ndarray, on_invalid: str) -> np.ndarray:
    """``(N,)`` False on the task rows at the gimbal lock of the task's angles (:func:`gimbal_lock`); raises
    for the first with ``"raise"``."""
    order = mech.task.rotation_order
    ok = ~locked(names, X, order)
    if not ok.all() and on_invalid == "raise":
        bad = int(np.flatnonzero(~ok)[0])
        raise InputError(f"task pose {bad} = {dict(zip(names, X[bad].tolist()))}: "
                         f"{gimbal_lock(names, X[bad], order)}")
    return ok


def _secant(mech, n: int):
    """The continuation's extrapolation (:func:`pmstiff.core.kinematics.continuation.continuation`'s ``linear``):
    q_s + Σ_j c_j·(q_j − q_s) where configurations add, q_s ⊕ Σ_j c_j·(q_j ⊖ q_s) on the compiled tree's groups
    (a spherical or continuous joint; compiled where the batch of ``n`` poses is), none on a tree it does not
    know."""
    if mech.model.nq == mech.model.nv:
        return True
    lay = mech.tree_layout
    if lay is None:
        return False

    def secant(Qs, Qc, c):
        K = compiled_closure.for_batch(mech, n)
        if K is not None:
            return compiled_newton.secant(K, Qs, Qc, c)
        return tree_integrate(lay, Qs, sum(c[:, j, None] * tree_difference(lay, Qs, Qc[:, j]) for j in range(c.shape[1])))
    return secant


def _metric(mech, names_are_lengths: np.ndarray) -> np.ndarray:
    return np.where(names_are_lengths, 1.0 / mech.length_scale, 1.0)


def assemble_batch(mech, actuators, task, q0, on_invalid: str, on_wave=None, reach: float = WAVE_REACH) -> np.ndarray:
    """Batched :meth:`Mechanism.assemble`: ``(N, nq)`` configurations, NaN rows where allowed
    (``on_wave``, ``reach``: see :func:`pmstiff.core.kinematics.continuation.continuation`)."""
    if on_invalid not in ("raise", "nan"):
        raise InputError(f"on_invalid = {on_invalid!r}: expected 'raise' or 'nan'")
    model = mech.model
    start = mech.home.copy() if q0 is None else mech.check_q(q0).copy()
    free = np.ones(model.nv, bool)
    if actuators is not None:
        try:
            A = np.asarray(actuators, float)
        except (TypeError, ValueError):
            raise InputError(f"actuators = {actuators!r}: expected (N, {len(mech.actuators)}) numbers") from None
        n_act = len(mech.actuators)
        if A.ndim != 2 or A.shape[1] != n_act:
            raise InputError(f"actuators of shape {A.shape}: expected (N, {n_act}) finite values (m | rad) "
                             f"for {list(mech.actuators)}")
        finite = _finite_rows(A, mech.actuators, "actuator", on_invalid)
        A = A[finite]
        free[mech.actuator_v] = False
        slots = [model_mod.joint_values(model, a, 0.0)[0] for a in mech.actuators]
        nqs = [model.joints[model.getJointId(a)].nq for a in mech.actuators]
        lengths = assembly.actuator_slides(mech)
        x0 = mech.actuator_values(start)

        def solve_at(V, Q0):
            Q0 = Q0.copy()
            for c, (i, nq) in enumerate(zip(slots, nqs)):
                if nq == 2:
                    Q0[:, i], Q0[:, i + 1] = np.cos(V[:, c]), np.sin(V[:, c])
                else:
                    Q0[:, i] = V[:, c]
            Q, ok, _ = solve_batch(mech, Q0, free, batch=len(X))
            return Q, ok

        X, names, what = A, list(mech.actuators), "actuators"
    else:
        if mech.task is None:
            raise InputError(f"{mech.description.source}: no key task; expected task: {{coordinates: "
                             "[...]}} to assemble from task coordinates")
        assembly.check_task_keys(mech, task)
        names, X = _check_batch_task(mech, task)
        finite = _finite_rows(X, names, "task", on_invalid) & _not_locked(mech, names, X, on_invalid)
        X = X[finite]
        lengths = np.array([c in ("x", "y", "z") for c in names])
        x0 = np.array([mech.task_values(start)[c] for c in names])

        def solve_at(V, Q0):
            Q, ok, _ = solve_batch(mech, Q0, free, names, V, batch=len(X))
            return Q, ok

        what = "task"
    Q = np.full((len(finite), model.nq), np.nan)
    if not len(X):
        return Q
    metric = _metric(mech, lengths)

    def solve_far(idx, Q_src, X_src):
        """Poses more than MAX_STEP from their sources: along the line in steps of at most that, all of them a
        step at a time (a first wave from a far start, a scattered batch: a step straight from the source may
        land on another assembly branch); one that stalls on the way, as a single pose (halving its steps)."""
        way = X[idx] - X_src
        way[:, ~lengths] = (way[:, ~lengths] + np.pi) % (2 * np.pi) - np.pi          # angles the short way round
        k = np.clip(np.ceil(np.linalg.norm(way * metric, axis=1) / assembly.MAX_STEP), 1, assembly.MAX_STEPS)
        Q, ok = Q_src.copy(), np.ones(len(idx), bool)
        for j in range(1, int(k.max()) + 1):
            live = np.flatnonzero(ok & (j <= k))
            if not live.size:
                break
            Qn, okn = solve_at(X_src[live] + (j / k[live])[:, None] * way[live], Q[live])
            Q[live[okn]], ok[live[~okn]] = Qn[okn], False
        for r in np.flatnonzero(~ok):               # from the source, then from the start as a single pose
            for q_from in (Q_src[r], start):
                Q[r] = assembly.assemble(mech, None, dict(zip(names, X[idx[r]].tolist())), q_from, "nan") \
                    if what == "task" else assembly.assemble(mech, X[idx[r]], None, q_from, "nan")
                ok[r] = np.isfinite(Q[r]).all()
                if ok[r]:
                    break
        return Q, ok

    Q_ok, solved, _ = continuation(X, start, x0, metric, lambda idx, Q0: solve_at(X[idx], Q0), _secant(mech, len(X)),
                                   on_wave, reach, (assembly.MAX_STEP, solve_far))
    if on_invalid == "raise" and not solved.all():
        k = int(np.flatnonzero(~solved)[0])
        i = int(np.flatnonzero(finite)[k])
        values = dict(zip(names, X[k].tolist()))
        limb = out_of_reach(mech, start, values) if what == "task" else ""
        raise ConvergenceError(f"{mech.name}: assembly of pose {i} of the batch ({what} {values}) did not "
                               "converge (closure residual above 1e-12 m | rad from its nearest solved "
                               "neighbour); expected values of an assembled pose" + (f"; {limb}" if limb else ""))
    Q[finite] = Q_ok
    return Q
