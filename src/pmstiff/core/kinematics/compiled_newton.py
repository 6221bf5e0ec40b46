"""A wave of the batched assembly in one compiled pass: damped Gauss–Newton, pose by pose.

:func:`pmstiff.core.kinematics.batch_assembly.solve_batch` iterates with numpy over the poses of a wave
still active; here each pose runs the same iteration on its own inside one numba loop, over blocks
of poses on a pool of threads (:func:`over_blocks`): the closure rows of
:mod:`pmstiff.core.kinematics.compiled_closure`, the damped step
δ = −Aᵀ·(A·Aᵀ + μ·I)⁻¹·r (or its column form), q ⊕ δ, the trial kept where it lowers the residual
(λ ÷ 10) or refused (λ × 100), and the same stopping rules. A pose's iterations do not depend on
the other poses, so the result is the same on any number of threads, bit for bit. The continuation
that schedules the waves stays in :func:`pmstiff.core.kinematics.continuation.continuation`.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

from .assembly import MAX_ITER
from .compiled_closure import announce, closure_rows, integrate, row_layout, scratch
from .tree import CONTINUOUS, PRISMATIC, REVOLUTE, SPHERICAL, UNIVERSAL

LAM_MIN = 1e-12
POLISH = 1e-3             # a pose converged above this fraction of the tolerance takes a chord step
JACOBIAN_ABOVE = 1e6      # a trial from a residual above this × the tolerance is evaluated with its Jacobian
BLOCKS = 1                # blocks of poses per thread of the pool (each allocates its work arrays)
SERIAL_BELOW = 32         # fewer poses than this run in the calling thread


@numba.njit(cache=True)
def gram(B, G):
    """The upper triangle of G = B·Bᵀ (``B`` ``(r, n)``), four entries at a time so that the sums pipeline
    (each still in column order)."""
    r, n = B.shape
    for i in range(r):
        bi = B[i]
        j = i
        while j + 3 < r:
            b0, b1, b2, b3 = B[j], B[j + 1], B[j + 2], B[j + 3]
            s0 = s1 = s2 = s3 = 0.0
            for c in range(n):
                x = bi[c]
                s0 += x * b0[c]
                s1 += x * b1[c]
                s2 += x * b2[c]
                s3 += x * b3[c]
            G[i, j], G[i, j + 1], G[i, j + 2], G[i, j + 3] = s0, s1, s2, s3
            j += 4
        while j < r:
            bj = B[j]
            s0 = 0.0
            for c in range(n):
                s0 += bi[c] * bj[c]
            G[i, j] = s0
            j += 1


@numba.njit(cache=True)
def damped_step(a, b, lam, G, y, out, T):
    """−aᵀ·(a·aᵀ + μ·I)⁻¹·b (or −(aᵀa + μ·I)⁻¹·aᵀ·b when ``a`` ``(m, k)`` is tall) into ``out`` ``(k,)``,
    μ = λ·‖a‖²_F, by Cholesky; ``G`` ``(r, r)`` and ``y`` ``(r,)`` (r = min(m, k)) and ``T`` ``(k, m)``
    (for a tall ``a``) are work arrays, G and T left as :func:`damped_resolve` takes them."""
    damped_factor(a, lam, G, T)
    damped_resolve(a, b, G, y, out, T)


@numba.njit(cache=True)
def damped_factor(a, lam, G, T):
    """The Cholesky factor U (upper triangle of ``G``, U = Lᵀ) of a·aᵀ + μ·I (or aᵀa + μ·I, with aᵀ in
    ``T``, when ``a`` is tall). The factorisation runs over independent entries innermost, so that it
    pipelines."""
    m, k = a.shape
    r = min(m, k)
    if m <= k:
        gram(a, G)
    else:
        for c in range(m):
            for i in range(k):
                T[i, c] = a[c, i]
        gram(T, G)
    mu = 0.0                                            # ‖a‖²_F = trace of the Gram matrix
    for i in range(r):
        mu += G[i, i]
    mu = lam * max(mu, 1e-300)
    for i in range(r):
        G[i, i] += mu
    for j in range(r):                                  # G = Uᵀ·U, right-looking
        d = G[j, j]
        d = np.sqrt(d) if d > 0 else np.nan
        G[j, j] = d
        for i in range(j + 1, r):
            G[j, i] /= d
        for l in range(j + 1, r):
            gjl = G[j, l]
            for i in range(l, r):
                G[l, i] -= gjl * G[j, i]


@numba.njit(cache=True)
def damped_resolve(a, b, G, y, out, T):
    """:func:`damped_step`'s answer for the right-hand side ``b`` from the factor :func:`damped_factor` left
    in ``G`` (and ``T``)."""
    m, k = a.shape
    r = min(m, k)
    if m <= k:
        for i in range(r):
            y[i] = b[i]
    else:
        for i in range(k):
            acc = 0.0
            for c in range(m):
                acc += T[i, c] * b[c]
            y[i] = acc
    for c in range(r):                                  # Uᵀ·z = y, column by column
        y[c] /= G[c, c]
        yc = y[c]
        for i in range(c + 1, r):
            y[i] -= G[c, i] * yc
    for c in range(r - 1, -1, -1):                      # U·x = z
        y[c] /= G[c, c]
        yc = y[c]
        for i in range(c):
            y[i] -= G[i, c] * yc
    if m <= k:
        for c in range(k):
            out[c] = 0.0
        for i in range(m):
            yi = y[i]
            for c in range(k):
                out[c] -= a[i, c] * yi
    else:
        for c in range(k):
            out[c] = -y[c]


@numba.njit(cache=True, inline="always")
def _norm(v):
    s = 0.0
    for i in range(len(v)):
        s += v[i] * v[i]
    return np.sqrt(s)


@numba.njit(cache=True)
def _trial(q, dv, free, scale, K, idx, target, want_J, S, step, trial, t_err, t_jac):
    """q ⊕ (``scale`` · ``dv`` on the columns ``free``) into ``trial``, its residual rows into ``t_err``
    (and with ``want_J`` their derivatives into ``t_jac``); returns their norm."""
    for c in range(len(free)):
        step[free[c]] = scale[c] * dv[c]
    integrate(q, step, K, trial)
    closure_rows(trial, K, idx, target, want_J, S, t_err, t_jac)
    return _norm(t_err)


@numba.njit(cache=True)
def newton(q, target, free, scale, rows, tol, idx, K, S, W):
    """Close the loops at ``q`` (updated in place) moving the velocity columns ``free``; ``W`` the work
    arrays of :func:`_work`. Returns (converged, residual norm).

    A trial from a residual under :data:`JACOBIAN_ABOVE` × the tolerance (a Newton step then ends far
    below it) is evaluated without its Jacobian, which only a trial kept still above the tolerance
    needs. One kept below the tolerance but not yet polished takes one chord step (the last Jacobian,
    the factor of the step just taken: a step that small is as good as Newton's), kept if it lowers the
    residual: polished as the single-pose solver, without another Jacobian."""
    err, jac, t_err, t_jac, A, b, G, y, dv, step, trial, Tw = W
    m, k = A.shape
    closure_rows(q, K, idx, target, True, S, err, jac)
    norm = _norm(err)
    lam = LAM_MIN
    active = norm >= POLISH * tol
    fresh = True                                        # jac is at q
    step[:] = 0.0
    for _ in range(MAX_ITER):
        if not active:
            break
        if not fresh:
            closure_rows(q, K, idx, target, True, S, err, jac)
            fresh = True
        for i in range(m):
            for c in range(k):
                A[i, c] = rows[i] * jac[i, free[c]] * scale[c]
            b[i] = rows[i] * err[i]
        damped_step(A, b, lam, G, y, dv, Tw)
        want_J = norm > JACOBIAN_ABOVE * tol
        t_norm = _trial(q, dv, free, scale, K, idx, target, want_J, S, step, trial, t_err, t_jac)
        if t_norm < norm:
            q[:] = trial
            err, t_err = t_err, err
            if want_J:
                jac, t_jac = t_jac, jac
            norm = t_norm
            fresh = want_J
            if norm < tol:
                active = False
                if norm >= POLISH * tol:                # the chord step that polishes
                    for i in range(m):
                        b[i] = rows[i] * err[i]
                    damped_resolve(A, b, G, y, dv, Tw)
                    t_norm = _trial(q, dv, free, scale, K, idx, target, False, S, step, trial, t_err, t_jac)
                    if t_norm < norm:
                        q[:] = trial
                        err, t_err = t_err, err
                        norm = t_norm
            lam = max(lam * 0.1, LAM_MIN)
        else:
            lam *= 100.0
            if norm < tol or lam > 1e4:
                active = False
    return norm < tol, norm


@numba.njit(cache=True)
def _work(m, k, nv, nq):
    r = min(m, k)
    # The Jacobians start at zero: closure_rows writes their supporting columns only.
    return (np.empty(m), np.zeros((m, nv)), np.empty(m), np.zeros((m, nv)), np.empty((m, k)), np.empty(m),
            np.empty((r, r)), np.empty(r), np.empty(k), np.zeros(nv), np.empty(nq), np.empty((k, m)))


@numba.njit(cache=True, nogil=True)
def solve_poses(Q, T, free, scale, rows, tol, idx, K, ok, norm, lo, hi):
    """:func:`newton` for rows ``lo``…``hi − 1`` of ``Q`` ``(n, nq)`` (in place), targets ``T`` ``(n, len(idx))``."""
    nq = Q.shape[1]
    m, nv = len(rows), K.mask.shape[1]
    S = scratch(K, m)
    W = _work(m, len(free), nv, nq)
    for p in range(lo, hi):
        ok[p], norm[p] = newton(Q[p], T[p], free, scale, rows, tol, idx, K, S, W)


@numba.njit(cache=True, nogil=True)
def residual_poses(Q, K, out, lo, hi):
    """The closure rows ``out`` ``(n, m)`` (m | rad) at rows ``lo``…``hi − 1`` of ``Q`` ``(n, nq)``."""
    m = out.shape[1]
    idx = np.zeros(0, np.int64)
    target = np.zeros(0)
    jac = np.zeros((0, 0))
    S = scratch(K, m)
    for p in range(lo, hi):
        closure_rows(Q[p], K, idx, target, False, S, out[p], jac)


@numba.njit(cache=True, nogil=True)
def jacobian_poses(Q, K, frame, jac, J, lo, hi):
    """The closure rows' derivatives ``jac`` ``(n, m, nv)`` (zero on entry) and the LOCAL_WORLD_ALIGNED
    Jacobian ``J`` ``(n, 6, nv)`` of frame ``frame`` (a position in ``K.frames``) at rows ``lo``…``hi − 1``
    of ``Q`` ``(n, nq)``."""
    m = jac.shape[1]
    idx = np.zeros(0, np.int64)
    target = np.zeros(0)
    err = np.empty(m)
    S = scratch(K, m)
    for p in range(lo, hi):
        closure_rows(Q[p], K, idx, target, True, S, err, jac[p])
        J[p] = S[9][frame]


@numba.njit(cache=True)
def difference(q0, q1, K, out):
    """``pin.difference`` of one configuration (q₁ ⊖ q₀, :func:`pmstiff.core.kinematics.tree.difference`'s
    rules) into ``out``."""
    for j in range(1, len(K.kind)):
        k, qi, vi = K.kind[j], K.idx_q[j], K.idx_v[j]
        if k == REVOLUTE or k == PRISMATIC:
            out[vi] = q1[qi] - q0[qi]
        elif k == UNIVERSAL:
            out[vi], out[vi + 1] = q1[qi] - q0[qi], q1[qi + 1] - q0[qi + 1]
        elif k == CONTINUOUS:
            c0, s0, c1, s1 = q0[qi], q0[qi + 1], q1[qi], q1[qi + 1]
            out[vi] = np.arctan2(c0 * s1 - s0 * c1, c0 * c1 + s0 * s1)
        elif k == SPHERICAL:
            x0, y0, z0, w0 = q0[qi], q0[qi + 1], q0[qi + 2], q0[qi + 3]
            x1, y1, z1, w1 = q1[qi], q1[qi + 1], q1[qi + 2], q1[qi + 3]
            x = w0 * x1 - x0 * w1 - y0 * z1 + z0 * y1
            y = w0 * y1 + x0 * z1 - y0 * w1 - z0 * x1
            z = w0 * z1 - x0 * y1 + y0 * x1 - z0 * w1
            w = w0 * w1 + x0 * x1 + y0 * y1 + z0 * z1
            if w < 0:                                   # the shorter rotation
                x, y, z, w = -x, -y, -z, -w
            n = np.sqrt(x * x + y * y + z * z)
            f = 2.0 / max(w, 1e-300) if n < 1e-8 else 2.0 * np.arctan2(n, w) / n
            out[vi], out[vi + 1], out[vi + 2] = x * f, y * f, z * f


@numba.njit(cache=True, nogil=True)
def secant_poses(Qs, Qc, c, K, out, lo, hi):
    """q_s ⊕ Σ_j c_j·(q_j ⊖ q_s) into ``out`` at rows ``lo``…``hi − 1`` (``Qc`` ``(n, J, nq)``, ``c`` ``(n, J)``):
    the continuation's extrapolated starts."""
    nv = K.mask.shape[1]
    v, d = np.empty(nv), np.empty(nv)
    for p in range(lo, hi):
        v[:] = 0.0
        for j in range(Qc.shape[1]):
            if c[p, j] != 0.0:
                difference(Qs[p], Qc[p, j], K, d)
                for i in range(nv):
                    v[i] += c[p, j] * d[i]
        integrate(Qs[p], v, K, out[p])


_POOLS: dict[int, ThreadPoolExecutor] = {}
os.register_at_fork(after_in_child=_POOLS.clear)     # a forked child has none of its parent's threads


def over_blocks(kernel, n: int, *args) -> None:
    """``kernel(*args, lo, hi)`` over the poses 0…n − 1: in the calling thread for fewer than
    :data:`SERIAL_BELOW` poses or one thread (``numba.get_num_threads()``), where waking a pool would cost
    more than it gives; else in :data:`BLOCKS` blocks per thread, the first in the calling thread and the
    others on a pool of the other threads (the kernels release the GIL). A pose is computed the same way
    in any block, so the result is the same on any number of threads, bit for bit; and no parallel variant
    of a kernel is compiled (it would double the first run's compilation)."""
    announce(kernel)
    threads = numba.get_num_threads()
    if n < SERIAL_BELOW or threads < 2:
        kernel(*args, 0, n)
        return
    pool = _POOLS.get(threads)
    if pool is None:
        pool = _POOLS[threads] = ThreadPoolExecutor(threads - 1, thread_name_prefix="pmstiff-poses")
    edges = np.linspace(0, n, BLOCKS * threads + 1).round().astype(int)
    blocks = [(int(lo), int(hi)) for lo, hi in zip(edges[:-1], edges[1:]) if hi > lo]
    jobs = [pool.submit(kernel, *args, lo, hi) for lo, hi in blocks[1:]]
    try:
        kernel(*args, *blocks[0])
    finally:
        for job in jobs:
            job.result()


def solve(mech, K, Q0: np.ndarray, free_v: np.ndarray, task_names=(), targets=None):
    """:func:`pmstiff.core.kinematics.batch_assembly.solve_batch` on the compiled pass (``K``: the mechanism's
    :class:`pmstiff.core.kinematics.compiled_closure.Kinematics`). Returns (Q ``(n, nq)``, converged ``(n,)``,
    residual norms ``(n,)``)."""
    Q = np.array(Q0, float, order="C")
    n = len(Q)
    key = (tuple(task_names), np.asarray(free_v, bool).tobytes())
    cache = mech.__dict__.setdefault("_newton_layouts", {})          # the same for every wave of a batch
    if key not in cache:
        L = mech.length_scale
        lin, idx = row_layout(mech, task_names)
        free = np.flatnonzero(free_v).astype(np.int64)
        cache[key] = (len(lin), idx, free, np.ascontiguousarray(mech.v_scale[free]), np.where(lin, 1.0 / L, 1.0),
                      1e-12 * max(1.0, L))
    m, idx, free, scale, rows, tol = cache[key]
    if not m:
        return Q, np.ones(n, bool), np.zeros(n)
    T = np.zeros((n, 0)) if targets is None else np.ascontiguousarray(targets, float).reshape(n, len(idx))
    ok, norm = np.empty(n, np.bool_), np.empty(n)
    args = (Q, T, free, scale, rows, tol, idx, K, ok, norm)
    over_blocks(solve_poses, n, *args)
    return Q, ok, norm


def residuals(mech, K, qs: np.ndarray) -> np.ndarray:
    """``(n, m)`` the closure rows at ``qs`` ``(n, nq)`` (m | rad), as
    :func:`pmstiff.core.kinematics.configuration.residuals`."""
    m = sum(6 if kind == "6d" else 3 for _, _, kind in mech.closure_index)
    out = np.empty((len(qs), m))
    qs = np.ascontiguousarray(qs, float)
    over_blocks(residual_poses, len(qs), qs, K, out)
    return out


def jacobians(mech, K, qs: np.ndarray, frame: int) -> tuple[np.ndarray, np.ndarray]:
    """(``(n, m, nv)`` the closure rows' derivatives, ``(n, 6, nv)`` the LOCAL_WORLD_ALIGNED Jacobian of
    ``mech.kin_frames[frame]``) at ``qs`` ``(n, nq)``, as :func:`pmstiff.core.kinematics.batch_assembly.closure_error_batch`
    and :meth:`pmstiff.core.kinematics.linkage.Linkage.frame_batch`."""
    m = sum(6 if kind == "6d" else 3 for _, _, kind in mech.closure_index)
    qs = np.ascontiguousarray(qs, float)
    nv = K.mask.shape[1]
    jac, J = np.zeros((len(qs), m, nv)), np.empty((len(qs), 6, nv))
    over_blocks(jacobian_poses, len(qs), qs, K, frame, jac, J)
    return jac, J


def secant(K, Qs: np.ndarray, Qc: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``(n, nq)`` q_s ⊕ Σ_j c_j·(q_j ⊖ q_s) of each row (``Qc`` ``(n, J, nq)``, ``c`` ``(n, J)``; ``K``: the
    mechanism's compiled kinematics)."""
    Qs, Qc = np.ascontiguousarray(Qs, float), np.ascontiguousarray(Qc, float)
    out = np.empty_like(Qs)
    over_blocks(secant_poses, len(Qs), Qs, Qc, np.ascontiguousarray(c, float), K, out)
    return out
