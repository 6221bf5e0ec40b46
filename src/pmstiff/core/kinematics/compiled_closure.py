"""The closure rows of one pose, compiled: placements, residuals and their derivatives.

The numbers of :func:`pmstiff.core.kinematics.batch_assembly.closure_error_batch` for one configuration, on
the arrays of :mod:`pmstiff.core.kinematics.tree` (:class:`Kinematics`, laid out once per mechanism): the
joints' placements and world twists, the placements and LOCAL_WORLD_ALIGNED Jacobians of the
closure, task and platform frames, then per closure its rows (a ``6d`` closure the rotation
vector log3(R₁ᵀ·R₂) and its derivative Jlog3·R₂ᵀ·(J₂ − J₁) on the angular rows, then frame2 −
frame1's position; a ``3d`` closure the position only), then the task coordinates' errors. Also
q ⊕ v (``pin.integrate``) of one configuration. :mod:`pmstiff.core.kinematics.compiled_newton` runs the
Gauss–Newton of a wave of poses on them.

No fastmath: the results are held to the numpy path at 1e-12 and a pose's bits must not depend on
the thread that computes it. numba's cache tracks each function's own file only; the core's kernel
modules are tied together (:data:`pmstiff.core.KERNEL_MODULES`, :mod:`pmstiff.kernel_cache`), so that
editing one recompiles the kernels that call it in the others.
"""

from __future__ import annotations

import sys
import warnings
from typing import NamedTuple

import numba
import numpy as np

from ...errors import PmStiffWarning
from ..description.sidecar import TASK_COORDINATES
from .tree import (
    CONTINUOUS,
    PRISMATIC,
    REVOLUTE,
    SPHERICAL,
    UNIVERSAL,
    frame_placement,
    joint_poses,
    matmul3,
    unknown_joint,
)


class Kinematics(NamedTuple):
    """The compiled closure rows' arrays of one mechanism: :class:`pmstiff.core.kinematics.tree.Layout`'s, then
    the evaluated frames (``frames`` ``(F,)`` ids, ``mask`` ``(F, nv)`` the joints that move each),
    ``closures`` ``(C, 3)`` (positions of frame1 and frame2 in ``frames``, 1 for ``6d``), the task
    frame's position (−1: none) and its rotation order ``order`` ``(3,)`` (axes 0, 1, 2); ``sup_first``,
    ``sup_cols``: each frame's supporting velocity columns, ``cl_first``, ``cl_cols``: each closure's (either
    frame's), so that the loops skip the columns that are zero for every configuration."""

    kind: np.ndarray
    parent: np.ndarray
    M_R: np.ndarray
    M_p: np.ndarray
    axis1: np.ndarray
    axis2: np.ndarray
    idx_q: np.ndarray
    idx_v: np.ndarray
    frame_joint: np.ndarray
    frame_R: np.ndarray
    frame_p: np.ndarray
    frames: np.ndarray
    mask: np.ndarray
    closures: np.ndarray
    task_frame: int
    order: np.ndarray
    sup_first: np.ndarray
    sup_cols: np.ndarray
    cl_first: np.ndarray
    cl_cols: np.ndarray


def kinematics(mech) -> Kinematics | None:
    """The arrays of ``mech`` (a :class:`pmstiff.core.kinematics.linkage.Linkage`), ``None`` where the compiled
    tree does not apply (a joint type :mod:`pmstiff.core.kinematics.tree` does not know)."""
    lay = mech.tree_layout
    if lay is None:
        return None
    frames = tuple(mech.kin_frames)
    closures = np.array([(k1, k2, kind == "6d") for k1, k2, kind in mech.closure_index], np.int64).reshape(-1, 3)
    task = mech.task
    order = np.array(["xyz".index(a) for a in (task.rotation_order if task is not None else "xyz")], np.int64)
    mask = np.ascontiguousarray(mech.support_mask(frames), np.bool_)
    sup = [np.flatnonzero(row) for row in mask]
    union = [np.flatnonzero(mask[k1] | mask[k2]) for k1, k2, _ in closures]
    csr = lambda groups: (np.r_[0, np.cumsum([len(g) for g in groups])].astype(np.int64),
                          np.concatenate(groups + [np.zeros(0)]).astype(np.int64))
    return Kinematics(lay.kind.astype(np.int64), lay.parent, lay.M_R, lay.M_p, lay.axis1, lay.axis2, lay.idx_q,
                      lay.idx_v, lay.frame_joint, lay.frame_R, lay.frame_p, np.array(frames, np.int64), mask, closures,
                      int(mech.task_index) if task is not None else -1, order, *csr(sup), *csr(union))


#: Fewest poses of a batch (or a continuation wave) that run compiled: smaller ones, a single pose above all,
#: run on the numpy path, so that a first call never waits for the compiler (as the paper machine's kernel).
MIN_POSES = 64


def for_batch(mech, n: int) -> Kinematics | None:
    """``mech.compiled_kinematics`` for a batch of ``n`` poses: ``None`` (the numpy path) under
    :data:`MIN_POSES`, and for a machine the compiled pass cannot take (a joint type it does not know),
    which one PmStiffWarning per mechanism says at its first batch that would have run compiled."""
    if n < MIN_POSES:
        return None
    K = mech.compiled_kinematics
    if K is None and mech.tree_layout is None and not mech.__dict__.get("_numpy_path_told"):
        mech.__dict__["_numpy_path_told"] = True
        name, kind = unknown_joint(mech.model) or ("?", "joint type")
        warnings.warn(f"{mech.name}: joint {name!r} is a {kind}, which the compiled pass does not take "
                      "(revolute, continuous, prismatic, spherical and universal joints only): batched "
                      "assembly and stiffness run on the numpy path, the same results some 10-100 times "
                      "slower", PmStiffWarning, stacklevel=4)
    return K


def numpy_reference(mech):
    """A copy of ``mech`` (a Linkage, or a Mechanism and its linkage; the same description) whose batches
    run on the numpy path: the reference the compiled pass is held to (tests, benchmarks)."""
    ref = type(mech)(mech.description)
    getattr(ref, "linkage", ref).__dict__["compiled_kinematics"] = None
    return ref


_TOLD = []
_SEEN = set()                   # the kernels already looked at (numba's signatures take a while to list)


def announce(kernel) -> None:
    """One line on stderr, once per process, before numba compiles ``kernel`` for the first time in
    this environment (no cached build beside the sources yet)."""
    if _TOLD or kernel in _SEEN:
        return
    _SEEN.add(kernel)
    if kernel.signatures:
        return
    try:
        cached = bool(kernel._cache._cache_file._load_index())     # numba's cache index, if current
    except Exception:                                               # another numba: say it anyway
        cached = False
    if not cached:
        _TOLD.append(True)
        print("pmstiff: compiling the batched assembly and stiffness kernels (numba; once per environment, "
              "one to three minutes; later runs load them from the cache)", file=sys.stderr, flush=True)


def row_layout(mech, task_names) -> tuple[np.ndarray, np.ndarray]:
    """(``(m,)`` True on the length rows, ``(nt,)`` task coordinates' indices in TASK_COORDINATES): the rows
    of :func:`closure_rows` in the order of :func:`pmstiff.core.kinematics.batch_assembly.closure_error_batch`."""
    lin = []
    for _, _, kind in mech.closure_index:
        lin += ([False] * 3 if kind == "6d" else []) + [True] * 3
    idx = [TASK_COORDINATES.index(c) for c in task_names]
    return np.array(lin + [i < 3 for i in idx], bool), np.array(idx, np.int64)


@numba.njit(cache=True)
def scratch(K, m):
    """Work arrays of :func:`closure_rows` for ``m`` rows (tuple; one per thread). The Jacobians start at
    zero and only their supporting columns are written."""
    nj, F, nv = len(K.kind), len(K.frames), K.mask.shape[1]
    oR = np.empty((nj, 3, 3))
    oR[0] = np.eye(3)
    op = np.zeros((nj, 3))
    m3 = np.empty((3, 3))
    return (oR, op, np.zeros((6, nv)), m3.copy(), m3.copy(), m3.copy(), np.empty(3), np.empty((F, 3)),
            np.empty((F, 3, 3)), np.zeros((F, 6, nv)), m3.copy(), m3.copy(), np.empty(6), np.zeros((6, nv)),
            np.empty(3), m3.copy(), m3.copy(), m3.copy(), m3.copy())


@numba.njit(cache=True, inline="always")
def frames_at(q, K, want_J, S):
    """Placements (and Jacobians) of the frames of ``K`` at ``q`` into ``S`` (:func:`scratch`): the
    formulas of :func:`pmstiff.core.kinematics.tree.batch`."""
    oR, op, Jw, base, Rj, Rk, w, pf, Rf, Jf = S[0], S[1], S[2], S[3], S[4], S[5], S[6], S[7], S[8], S[9]
    joint_poses(q, K.kind, K.parent, K.M_R, K.M_p, K.axis1, K.axis2, K.idx_q, K.idx_v, oR, op, Jw, want_J,
                base, Rj, Rk, w)
    for f in range(len(K.frames)):
        frame_placement(f, K.frames[f], oR, op, K.frame_joint, K.frame_R, K.frame_p, Rf, pf)
        if want_J:
            px, py, pz = pf[f, 0], pf[f, 1], pf[f, 2]
            for t in range(K.sup_first[f], K.sup_first[f + 1]):
                c = K.sup_cols[t]
                wx, wy, wz = Jw[3, c], Jw[4, c], Jw[5, c]
                Jf[f, 0, c] = Jw[0, c] + wy * pz - wz * py
                Jf[f, 1, c] = Jw[1, c] + wz * px - wx * pz
                Jf[f, 2, c] = Jw[2, c] + wx * py - wy * px
                Jf[f, 3, c], Jf[f, 4, c], Jf[f, 5, c] = wx, wy, wz


@numba.njit(cache=True)
def rotvec_far(R, out):
    """Rotation vector of R by its quaternion (scipy's ``as_rotvec``): near a half-turn, where θ/sin θ
    of :func:`log3` loses its digits."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    q = np.empty(4)
    k = 0
    for i in range(1, 3):
        if R[i, i] > R[k, k]:
            k = i
    if tr > R[k, k]:
        q[0], q[1], q[2], q[3] = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1], 1.0 + tr
    else:
        i, j, l = k, (k + 1) % 3, (k + 2) % 3
        q[i] = 1.0 - tr + 2.0 * R[i, i]
        q[j] = R[j, i] + R[i, j]
        q[l] = R[l, i] + R[i, l]
        q[3] = R[l, j] - R[j, l]
    n = np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    s = 1.0 if q[3] >= 0 else -1.0
    x, y, z, w = s * q[0] / n, s * q[1] / n, s * q[2] / n, s * q[3] / n
    angle = 2.0 * np.arctan2(np.sqrt(x * x + y * y + z * z), w)
    if angle <= 1e-3:
        scale = 2.0 + angle * angle / 12.0 + 7.0 * angle**4 / 2880.0
    else:
        scale = angle / np.sin(angle / 2.0)
    out[0], out[1], out[2] = scale * x, scale * y, scale * z


@numba.njit(cache=True, inline="always")
def log3(R, out):
    """Rotation vector of R (:func:`pmstiff.core.kinematics.batch_assembly.log3` for one rotation)."""
    vx, vy, vz = 0.5 * (R[2, 1] - R[1, 2]), 0.5 * (R[0, 2] - R[2, 0]), 0.5 * (R[1, 0] - R[0, 1])
    s = np.sqrt(vx * vx + vy * vy + vz * vz)
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    th = np.arctan2(s, c)
    if c < 0 and np.pi - th < 1e-3:
        rotvec_far(R, out)
        return
    f = 1.0 + th**2 / 6 + 7 * th**4 / 360 if s < 1e-4 else th / s
    out[0], out[1], out[2] = f * vx, f * vy, f * vz


@numba.njit(cache=True, inline="always")
def jlog3(r, out):
    """Pinocchio's Jlog3 at exp(r) (:func:`pmstiff.core.kinematics.batch_assembly.jlog3` for one rotation)."""
    th = np.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    if th < 1e-2:
        c = 1 / 12 + th**2 / 720 + th**4 / 30240
    else:
        c = 1 / th**2 - (1 + np.cos(th)) / (2 * th * np.sin(th))
    rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
    for i in range(3):                                   # I + S/2 + c·S², S = [r]×, S² = r·rᵀ − |r|²·I
        for k in range(3):
            out[i, k] = (1.0 - c * rr if i == k else 0.0) + c * r[i] * r[k]
    out[0, 1] -= 0.5 * r[2]
    out[0, 2] += 0.5 * r[1]
    out[1, 0] += 0.5 * r[2]
    out[1, 2] -= 0.5 * r[0]
    out[2, 0] -= 0.5 * r[1]
    out[2, 1] += 0.5 * r[0]


@numba.njit(cache=True, inline="always")
def _axis_rotation(axis, a, out):
    out[:] = 0.0
    i, j = (axis + 1) % 3, (axis + 2) % 3
    c, s = np.cos(a), np.sin(a)
    out[axis, axis] = 1.0
    out[i, i], out[i, j], out[j, i], out[j, j] = c, -s, s, c


@numba.njit(cache=True, inline="always")
def inverse3(A, out):
    """The inverse of a 3 × 3 matrix by its cofactors."""
    c00 = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
    c01 = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
    c02 = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
    det = A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02
    out[0, 0], out[1, 0], out[2, 0] = c00 / det, c01 / det, c02 / det
    out[0, 1] = (A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]) / det
    out[0, 2] = (A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]) / det
    out[1, 1] = (A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]) / det
    out[1, 2] = (A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]) / det
    out[2, 1] = (A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]) / det
    out[2, 2] = (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]) / det


@numba.njit(cache=True, inline="always")
def task_rows(K, kt, idx, target, want_J, S, err, jac, r0):
    """The task coordinates' errors (and rates) into rows r0… of ``err`` (``jac``): the values of
    :func:`pmstiff.core.kinematics.batch_assembly.task_values_batch` minus ``target``, angles wrapped to (−π, π]."""
    pf, Rf, Jf, values, rates = S[7], S[8], S[9], S[12], S[13]
    angles = False
    for c in range(len(idx)):
        angles |= idx[c] >= 3
    for i in range(3):
        values[i] = pf[kt, i]
    if angles:
        R = Rf[kt]
        a0, a1, a2 = K.order[0], K.order[1], K.order[2]
        e = 1.0 if (a1 - a0) % 3 == 1 else -1.0
        b = np.arctan2(e * R[a0, a2], np.hypot(R[a0, a0], R[a0, a1]))       # not arcsin: exact near ±90°
        a = np.arctan2(-e * R[a1, a2], R[a2, a2])
        g = np.arctan2(-e * R[a0, a1], R[a0, a0])
        values[3 + a0], values[3 + a1], values[3 + a2] = a, b, g
        if want_J:
            Ra, Rb, RR, E, inv = S[10], S[11], S[16], S[17], S[18]
            _axis_rotation(a0, a, Ra)
            _axis_rotation(a1, b, Rb)
            matmul3(Ra, Rb, RR)
            for i in range(3):
                E[i, 0] = 1.0 if i == a0 else 0.0
                E[i, 1] = Ra[i, a1]
                E[i, 2] = RR[i, a2]
            inverse3(E, inv)
            for k in range(3):
                for t in range(K.sup_first[kt], K.sup_first[kt + 1]):
                    col = K.sup_cols[t]
                    rates[3 + K.order[k], col] = inv[k, 0] * Jf[kt, 3, col] + inv[k, 1] * Jf[kt, 4, col] \
                        + inv[k, 2] * Jf[kt, 5, col]
    for c in range(len(idx)):
        i = idx[c]
        v = values[i] - target[c]
        if i >= 3:
            v = (v + np.pi) % (2 * np.pi) - np.pi
        err[r0 + c] = v
        if want_J:
            for t in range(K.sup_first[kt], K.sup_first[kt + 1]):
                col = K.sup_cols[t]
                jac[r0 + c, col] = Jf[kt, i, col] if i < 3 else rates[i, col]


@numba.njit(cache=True)
def closure_rows(q, K, idx, target, want_J, S, err, jac):
    """Residual rows ``err`` ``(m,)`` (m | rad) and, with ``want_J``, their derivatives ``jac`` ``(m, nv)``
    at ``q``: the closures', then the task coordinates' ``idx`` against ``target``."""
    frames_at(q, K, want_J, S)
    pf, Rf, Jf, Rrel, M, v3 = S[7], S[8], S[9], S[10], S[11], S[14]
    r = 0
    for c in range(K.closures.shape[0]):
        k1, k2 = K.closures[c, 0], K.closures[c, 1]
        if K.closures[c, 2]:
            R1, R2 = Rf[k1], Rf[k2]
            for a in range(3):
                for b in range(3):
                    Rrel[a, b] = R1[0, a] * R2[0, b] + R1[1, a] * R2[1, b] + R1[2, a] * R2[2, b]
            log3(Rrel, v3)
            err[r], err[r + 1], err[r + 2] = v3[0], v3[1], v3[2]
            if want_J:
                Jl = S[15]
                jlog3(v3, Jl)
                for a in range(3):
                    for b in range(3):
                        M[a, b] = Jl[a, 0] * R2[b, 0] + Jl[a, 1] * R2[b, 1] + Jl[a, 2] * R2[b, 2]
                for t in range(K.cl_first[c], K.cl_first[c + 1]):
                    col = K.cl_cols[t]
                    d0 = Jf[k2, 3, col] - Jf[k1, 3, col]
                    d1 = Jf[k2, 4, col] - Jf[k1, 4, col]
                    d2 = Jf[k2, 5, col] - Jf[k1, 5, col]
                    for a in range(3):
                        jac[r + a, col] = M[a, 0] * d0 + M[a, 1] * d1 + M[a, 2] * d2
            r += 3
        for i in range(3):
            err[r + i] = pf[k2, i] - pf[k1, i]
            if want_J:
                for t in range(K.cl_first[c], K.cl_first[c + 1]):
                    col = K.cl_cols[t]
                    jac[r + i, col] = Jf[k2, i, col] - Jf[k1, i, col]
        r += 3
    if len(idx):
        task_rows(K, K.task_frame, idx, target, want_J, S, err, jac, r)


@numba.njit(cache=True, inline="always")
def closure_worst(K, oR, op, p2, R2, Rrel, v3):
    """The largest closure row (m | rad; :func:`closure_rows`' without the task's) from the joints' ``oR``, ``op``;
    ``p2`` ``(2, 3)``, ``R2`` ``(2, 3, 3)``, ``Rrel`` ``(3, 3)``, ``v3`` ``(3,)`` scratch."""
    worst = 0.0
    for c in range(K.closures.shape[0]):
        frame_placement(0, K.frames[K.closures[c, 0]], oR, op, K.frame_joint, K.frame_R, K.frame_p, R2, p2)
        frame_placement(1, K.frames[K.closures[c, 1]], oR, op, K.frame_joint, K.frame_R, K.frame_p, R2, p2)
        if K.closures[c, 2]:
            for a in range(3):
                for b in range(3):
                    Rrel[a, b] = R2[0, 0, a] * R2[1, 0, b] + R2[0, 1, a] * R2[1, 1, b] + R2[0, 2, a] * R2[1, 2, b]
            log3(Rrel, v3)
            for i in range(3):
                worst = max(worst, abs(v3[i]))
        for i in range(3):
            worst = max(worst, abs(p2[1, i] - p2[0, i]))
    return worst


@numba.njit(cache=True)
def integrate(q, v, K, out):
    """``pin.integrate`` of one configuration (:func:`pmstiff.core.kinematics.tree.integrate`'s rules) into ``out``."""
    out[:] = q
    for j in range(1, len(K.kind)):
        k, qi, vi = K.kind[j], K.idx_q[j], K.idx_v[j]
        if k == REVOLUTE or k == PRISMATIC:
            out[qi] += v[vi]
        elif k == UNIVERSAL:
            out[qi] += v[vi]
            out[qi + 1] += v[vi + 1]
        elif k == CONTINUOUS:
            c, s, dc, ds = q[qi], q[qi + 1], np.cos(v[vi]), np.sin(v[vi])
            nc, ns = dc * c - ds * s, ds * c + dc * s
            scale = (3.0 - (nc * nc + ns * ns)) / 2.0
            out[qi], out[qi + 1] = nc * scale, ns * scale
        elif k == SPHERICAL:
            vx, vy, vz = v[vi], v[vi + 1], v[vi + 2]
            th = np.sqrt(vx * vx + vy * vy + vz * vz)
            half = th / 2
            f = 0.5 - th**2 / 48 if th < 1e-8 else np.sin(half) / th
            x2, y2, z2, w2 = vx * f, vy * f, vz * f, np.cos(half)
            x1, y1, z1, w1 = q[qi], q[qi + 1], q[qi + 2], q[qi + 3]
            x = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2
            y = w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2
            z = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
            w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
            n = np.sqrt(x * x + y * y + z * z + w * w)
            out[qi], out[qi + 1], out[qi + 2], out[qi + 3] = x / n, y / n, z / n, w / n
