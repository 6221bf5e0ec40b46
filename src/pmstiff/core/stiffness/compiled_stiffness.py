"""K_M of a batch in one compiled pass: kinematics, the screw view or the energy method, the
singularity test, pose by pose, over blocks of poses on a pool of threads
(:func:`pmstiff.core.kinematics.compiled_newton.over_blocks`).

Per pose: the joints' placements and world twists (:mod:`pmstiff.core.kinematics.tree`), the frames'
placements, then K_M by the screw view where the mechanism's limbs are serial
(:class:`pmstiff.core.stiffness.limbs.LimbLayout`: per limb its passive twists at o, their Householder
complement W, C_L = Wᵀ·C·W, K_M += W·C_L⁻¹·Wᵀ), else or where a limb's twists lose rank by the
energy method (:mod:`pmstiff.core.stiffness.compiled_energy`), and whether K_M is singular by the balanced
condition number (:mod:`pmstiff.core.stiffness.conditioning`). A pose the compiled pass leaves undecided
(what the numpy path hands to its full reduction, or a member it cannot evaluate) is marked, and
:class:`pmstiff.core.stiffness.cartesian.StiffnessModel` computes it on the numpy path, which stays the
reference the tests hold this to. Every pose is computed on its own: the same bits on any number
of threads.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from ..kinematics.compiled_closure import closure_worst
from ..kinematics.compiled_newton import over_blocks
from ..kinematics.configuration import ASSEMBLED_TOL
from ..kinematics.tree import frame_placement, joint_poses
from . import compiled_energy as ce
from . import compiled_members as cm
from .compiled_linalg import cholesky, cholesky_solve, complement, condition_at_most
from .conditioning import SINGULAR_CONDITION, balanced_condition


class Elastic(NamedTuple):
    """The arrays of a :class:`pmstiff.core.stiffness.cartesian.StiffnessModel` (energy rows and blocks) and of its
    limb layout (``lb_*``), laid out once per mechanism (see :func:`elastic`)."""

    frames: np.ndarray
    joints: np.ndarray
    k_platform: int
    f1: np.ndarray
    f2: np.ndarray
    comp: np.ndarray
    fmask: np.ndarray
    p_cols: np.ndarray
    act_cols: np.ndarray
    act_k: np.ndarray
    mem_c0: np.ndarray
    carried: np.ndarray
    cj_joint: np.ndarray
    cj_first: np.ndarray
    cj_axes: np.ndarray
    cj_kfirst: np.ndarray
    cj_Kinv: np.ndarray
    cj_c0: np.ndarray
    cj_mask: np.ndarray
    row_scale: np.ndarray
    p_scale: np.ndarray
    e_scale: np.ndarray
    n_e: int
    v_scale: np.ndarray
    limbs: bool
    lb_round: bool
    lb_first: np.ndarray
    lb_cols: np.ndarray
    lb_point: np.ndarray
    lb_mfirst: np.ndarray
    lb_members: np.ndarray
    lb_jfirst: np.ndarray
    lb_joints: np.ndarray
    lb_afirst: np.ndarray
    lb_act_cols: np.ndarray
    lb_act_k: np.ndarray


def _csr(groups, dtype) -> tuple[np.ndarray, np.ndarray]:
    first = np.r_[0, np.cumsum([len(g) for g in groups])].astype(np.int64)
    flat = np.array([v for g in groups for v in g], dtype)
    return first, flat


def elastic(sm) -> tuple[Elastic, cm.Members]:
    """The arrays of StiffnessModel ``sm`` (and of its limb layout, where the screw view applies)."""
    mech = sm.mech
    pos = {fid: k for k, fid in enumerate(sm.frames)}
    F = sm.n_rows
    i64 = lambda v: np.array(v, np.int64)
    members = cm.members(mech, pos)
    by_name = {m.name: k for k, m in enumerate(mech.members)}
    mem_c0 = np.zeros(len(mech.members), np.int64)
    carried = np.zeros((len(mech.members), F), np.bool_)
    for m, _, _, c0, mask in sm.member_blocks:
        mem_c0[by_name[m.name]], carried[by_name[m.name]] = c0, mask[:F]
    cj = sm.joint_blocks
    cj_first, cj_axes = _csr([axes for _, _, axes, _, _, _ in cj], np.int64)
    cj_kfirst, cj_Kinv = _csr([np.linalg.inv(K).ravel() for _, _, _, K, _, _ in cj], float)
    joint_index = {name: kj for name, kj, *_ in cj}
    limbs = sm.limbs
    use = limbs is not None and all(len(lb.passive_v) + 3 * (lb.closure_point is not None) < 6 for lb in limbs.limbs)
    lbs = limbs.limbs if use else ()
    lpos = {k: pos[fid] for k, fid in enumerate(limbs.frames)} if use else {}
    lb_first, lb_cols = _csr([lb.passive_v for lb in lbs], np.int64)
    lb_mfirst, lb_members = _csr([[by_name[m.name] for m, _, _ in lb.members] for lb in lbs], np.int64)
    lb_jfirst, lb_joints = _csr([[joint_index[name] for name, _, _ in lb.comp_joints] for lb in lbs], np.int64)
    lb_afirst, lb_act_cols = _csr([[c for c, _ in lb.comp_actuators] for lb in lbs], np.int64)
    lb_act_k = np.array([k for lb in lbs for _, k in lb.comp_actuators], float)
    lb_point = i64([-1 if lb.closure_point is None else lpos[lb.closure_point] for lb in lbs])
    E = Elastic(i64(sm.frames), i64(sm.joint_ids), int(sm.k_platform), sm._row_f1, sm._row_f2, sm._row_i,
                np.ascontiguousarray(mech.linkage.support_mask(sm.frames)[:F], np.bool_), sm.p_cols,
                i64([c for _, c, _ in sm.act_k]), np.array([k for _, _, k in sm.act_k], float), mem_c0, carried,
                i64([kj for _, kj, *_ in cj]), cj_first, cj_axes, cj_kfirst, cj_Kinv, i64([c0 for *_, c0, _ in cj]),
                np.array([mask[:F] for *_, mask in cj], np.bool_).reshape(len(cj), F),
                sm.row_scale, np.ascontiguousarray(sm.p_scale, float), np.ascontiguousarray(sm.e_scale, float),
                int(sm.n_e), np.ascontiguousarray(mech.linkage.v_scale, float), bool(use), bool(use and limbs.round),
                lb_first, lb_cols, lb_point, lb_mfirst, lb_members, lb_jfirst, lb_joints, lb_afirst, lb_act_cols,
                lb_act_k)
    return E, members


@numba.njit(cache=True)
def limb_work():
    """Work arrays of :func:`limb_stiffness` (one set per thread)."""
    m6 = np.empty((6, 6))
    return (m6.copy(), m6.copy(), np.empty((3, 3)), m6.copy(), m6.copy(), m6.copy(), m6.copy(), m6.copy(),
            m6.copy(), m6.copy(), np.empty(6), np.empty(6), np.empty(6))


@numba.njit(cache=True, inline="always")
def _at_o(Jw, c, o, out):
    """Joint column ``c``'s twist at o (base axes) into ``out`` (6,)."""
    wx, wy, wz = Jw[3, c], Jw[4, c], Jw[5, c]
    out[0] = Jw[0, c] + wy * o[2] - wz * o[1]
    out[1] = Jw[1, c] + wz * o[0] - wx * o[2]
    out[2] = Jw[2, c] + wx * o[1] - wy * o[0]
    out[3], out[4], out[5] = wx, wy, wz


@numba.njit(cache=True)
def limb_stiffness(E, M, p, R, Jw, joint_p, joint_R, length, K, work, mwork):
    """K_M = Σ W·C_L⁻¹·Wᵀ ``(6, 6)`` into ``K`` (:meth:`pmstiff.core.stiffness.limbs.LimbLayout.stiffness`
    for one pose; ``work`` from :func:`limb_work`, ``mwork`` from :func:`compiled_members.scratch`).
    Returns 1 where every limb's passive twists had full rank, 0 where the energy method must take the
    pose (a limb's passive twists rank-deficient, or its compliance C_L not positive definite: the limb is
    rigid against a wrench), −1 where a member cannot be evaluated (the numpy path decides)."""
    C, Cj, ax, Tb, Ab, Vb, Wb, CLb, Lb, Yb, rows, tw, u = work
    o = p[E.k_platform]
    rows[0] = rows[1] = rows[2] = 1 / length
    rows[3] = rows[4] = rows[5] = 1.0
    K[:, :] = 0.0
    ok = 1
    for lb in range(len(E.lb_first) - 1):
        c0, c1 = E.lb_first[lb], E.lb_first[lb + 1]
        k = c1 - c0 + (3 if E.lb_point[lb] >= 0 else 0)
        n = 6 - k
        T, A, V, W = Tb[:, :k], Ab[:, :k], Vb[:k, :], Wb[:, :n]
        for a in range(c1 - c0):                        # passive twists at o, scaled
            c = E.lb_cols[c0 + a]
            _at_o(Jw, c, o, tw)
            for r in range(6):
                T[r, a] = tw[r] * rows[r] * E.v_scale[c]
        if k > c1 - c0:                                 # rotations about the 3d closure point
            pc = p[E.lb_point[lb]]
            rx, ry, rz = o[0] - pc[0], o[1] - pc[1], o[2] - pc[2]
            for i in range(3):
                a = c1 - c0 + i
                w0, w1, w2 = (1.0 if i == 0 else 0.0), (1.0 if i == 1 else 0.0), (1.0 if i == 2 else 0.0)
                T[0, a] = (w1 * rz - w2 * ry) * rows[0]
                T[1, a] = (w2 * rx - w0 * rz) * rows[1]
                T[2, a] = (w0 * ry - w1 * rx) * rows[2]
                T[3, a], T[4, a], T[5, a] = w0, w1, w2
        C[:, :] = 0.0
        for t in range(E.lb_mfirst[lb], E.lb_mfirst[lb + 1]):
            j = E.lb_members[t]
            pa, pb = p[M.a[j]], p[M.b[j]]
            if not cm.axes(M, j, pa, pb, R[M.a[j]], not E.lb_round, length, ax):
                return -1
            if not cm.compliance(M, j, pa, pb, o, ax, Cj, mwork):
                return -1
            for r in range(6):
                for q in range(6):
                    C[r, q] += Cj[r, q]
        for t in range(E.lb_jfirst[lb], E.lb_jfirst[lb + 1]):
            _joint_compliance(E, E.lb_joints[t], joint_p, joint_R, o, C, Cj)
        for t in range(E.lb_afirst[lb], E.lb_afirst[lb + 1]):
            _at_o(Jw, E.lb_act_cols[t], o, tw)
            for r in range(6):
                for q in range(6):
                    C[r, q] += tw[r] * tw[q] / E.lb_act_k[t]
        good = complement(T, 1e-9, W, A, V)
        for r in range(6):
            for a in range(n):
                W[r, a] *= rows[r]                     # reciprocal to T: Wᵀ·T = Wsᵀ·D·T = 0
        CL, Lc, Y = CLb[:n, :n], Lb[:n, :n], Yb[:n, :]
        for a in range(n):
            for r in range(6):                          # Y = Wᵀ·C (rows of Y), then C_L = Y·W
                acc = 0.0
                for q in range(6):
                    acc += W[q, a] * C[q, r]
                Y[a, r] = acc
        for a in range(n):
            for b in range(n):
                acc = 0.0
                for r in range(6):
                    acc += Y[a, r] * W[r, b]
                CL[a, b] = acc if good else (1.0 if a == b else 0.0)
        if not cholesky(CL, Lc):                        # the limb rigid against a wrench: the energy method says so
            return 0
        for a in range(n):
            for r in range(6):
                Y[a, r] = W[r, a]
        cholesky_solve(Lc, Y)                           # C_L⁻¹·Wᵀ
        for r in range(6):
            for q in range(6):
                acc = 0.0
                for a in range(n):
                    acc += W[r, a] * Y[a, q]
                K[r, q] += acc
        if not good:
            ok = 0
    return ok


@numba.njit(cache=True, inline="always")
def _joint_compliance(E, b, joint_p, joint_R, o, C, X):
    """C += Xj·K⁻¹·Xjᵀ of compliant joint ``b`` (its soft axes moved to o); ``X`` (6, 6) work."""
    kj = E.cj_joint[b]
    Rj, pj = joint_R[kj], joint_p[kj]
    n = E.cj_first[b + 1] - E.cj_first[b]
    rx, ry, rz = o[0] - pj[0], o[1] - pj[1], o[2] - pj[2]
    for a in range(n):
        axis = E.cj_axes[E.cj_first[b] + a]
        for i in range(3):
            X[i, a] = Rj[i, axis] if axis < 3 else 0.0
            X[3 + i, a] = Rj[i, axis - 3] if axis >= 3 else 0.0
        w0, w1, w2 = X[3, a], X[4, a], X[5, a]
        X[0, a] += w1 * rz - w2 * ry
        X[1, a] += w2 * rx - w0 * rz
        X[2, a] += w0 * ry - w1 * rx
    f = E.cj_kfirst[b]
    for r in range(6):
        for s in range(6):
            acc = 0.0
            for a in range(n):
                for d in range(n):
                    acc += X[r, a] * E.cj_Kinv[f + a * n + d] * X[s, d]
            C[r, s] += acc


@numba.njit(cache=True)
def regular(K, work):
    """Whether K_M ``(6, 6)`` passes :data:`SINGULAR_CONDITION` on its balanced matrix
    (:func:`pmstiff.core.stiffness.conditioning.balanced_condition`); ``work`` from :func:`limb_work`."""
    for i in range(6):
        for j in range(6):
            if not np.isfinite(K[i, j]):
                return False
    tt, rr = K[0, 0] + K[1, 1] + K[2, 2], K[3, 3] + K[4, 4] + K[5, 5]
    if not (tt != 0 and rr / tt > 0 and np.isfinite(rr / tt)):
        return False
    ell = np.sqrt(rr / tt)
    Kb, L = work[0], work[1]
    for i in range(6):
        si = 1.0 if i < 3 else 1 / ell
        for j in range(6):
            sj = 1.0 if j < 3 else 1 / ell
            Kb[i, j] = (K[i, j] * si * sj + K[j, i] * sj * si) / 2
    return condition_at_most(Kb, L, SINGULAR_CONDITION)


@numba.njit(cache=True, nogil=True)
def stiffness_poses(Q, K, E, M, length, use_limbs, K_out, bad, todo, closure, lo, hi):
    """K_M ``K_out`` ``(n, 6, 6)``, ``bad`` ``(n,)`` (singular), ``todo`` ``(n,)`` (left to the numpy
    path) and ``closure`` ``(n,)`` (the largest closure residual, m | rad: the assembly check, from the
    placements computed here anyway) at rows ``lo``…``hi − 1`` of ``Q`` ``(n, nq)``; ``K`` the tree's arrays
    (:class:`pmstiff.core.kinematics.compiled_closure.Kinematics`)."""
    nj, nv, F, nJ = len(K.kind), K.mask.shape[1], len(E.frames), len(E.joints)
    oR, op, Jw = np.empty((nj, 3, 3)), np.zeros((nj, 3)), np.zeros((6, nv))
    oR[0] = np.eye(3)
    base, Rj, Rk, w = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty(3)
    p, R = np.empty((F, 3)), np.empty((F, 3, 3))
    jp, jR = np.empty((nJ, 3)), np.empty((nJ, 3, 3))
    lw, mw, ew = limb_work(), cm.scratch(), ce.work(E, M)
    p2, R2, Rrel, v3 = np.empty((2, 3)), np.empty((2, 3, 3)), np.empty((3, 3)), np.empty(3)
    for t in range(lo, hi):
        q = Q[t]
        todo[t] = False
        if not np.isfinite(q).all():
            K_out[t] = np.nan
            bad[t] = True
            closure[t] = np.nan
            continue
        joint_poses(q, K.kind, K.parent, K.M_R, K.M_p, K.axis1, K.axis2, K.idx_q, K.idx_v, oR, op, Jw, True,
                    base, Rj, Rk, w)
        closure[t] = closure_worst(K, oR, op, p2, R2, Rrel, v3)
        for f in range(F):
            frame_placement(f, E.frames[f], oR, op, K.frame_joint, K.frame_R, K.frame_p, R, p)
        for k in range(nJ):
            jp[k] = op[E.joints[k]]
            jR[k] = oR[E.joints[k]]
        got = limb_stiffness(E, M, p, R, Jw, jp, jR, length, K_out[t], lw, mw) if use_limbs else 0
        if got == 0:
            got = 1 if ce.stiffness(E, M, p, R, Jw, jp, jR, length, K_out[t], ew, mw) else -1
        if got < 0:
            todo[t] = True
            continue
        bad[t] = not regular(K_out[t], lw)


@numba.njit(cache=True, nogil=True)
def deformation_poses(K, W, bad, D, lo, hi):
    """D ``(n, 6)`` with K_M·D = W by Cholesky at rows ``lo``…``hi − 1`` of ``K`` ``(n, 6, 6)``, ``W`` ``(n, 6)``;
    NaN where ``bad`` or K_M is not positive definite (as :func:`pmstiff.core.stiffness.stacked.spd_solve`)."""
    L, B = np.zeros((6, 6)), np.empty((6, 1))
    for t in range(lo, hi):
        if bad[t] or not cholesky(K[t], L):
            D[t] = np.nan
            continue
        B[:, 0] = W[t]
        cholesky_solve(L, B)
        D[t] = B[:, 0]


def deformations(K: np.ndarray, W: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """``(n, 6)`` :func:`deformation_poses` of a batch, over blocks of poses on the pool of threads."""
    D = np.empty((len(K), 6))
    over_blocks(deformation_poses, len(K), np.ascontiguousarray(K, float), np.ascontiguousarray(W, float),
                np.ascontiguousarray(bad, np.bool_), D)
    return D


def evaluate(sm, K, qs: np.ndarray, method: str):
    """(K ``(N, 6, 6)``, bad ``(N,)``, todo ``(N,)``, closure ``(N,)``) of :func:`stiffness_poses` for ``qs`` ``(N, nq)``
    (:func:`~pmstiff.core.kinematics.compiled_newton.over_blocks`); ``sm`` the StiffnessModel (its arrays laid
    out once, :func:`elastic`), ``K`` the tree's arrays."""
    if "_compiled_arrays" not in sm.__dict__:
        sm.__dict__["_compiled_arrays"] = elastic(sm)
    E, M = sm.__dict__["_compiled_arrays"]
    n = len(qs)
    K_out, bad, todo = np.empty((n, 6, 6)), np.zeros(n, np.bool_), np.zeros(n, np.bool_)
    closure = np.empty(n)
    args = (np.ascontiguousarray(qs, float), K, E, M, float(sm.length), bool(E.limbs and method != "energy"), K_out,
            bad, todo, closure)
    over_blocks(stiffness_poses, n, *args)
    return K_out, bad, todo, closure


def stiffness_of(sm, K, qs: np.ndarray, method: str, on_invalid: str):
    """(K_M ``(N, 6, 6)``, singular ``(N,)``, rigid ``(N,)``) of StiffnessModel ``sm`` at ``qs``: the kernel,
    and the numpy path (``sm._chunk``, its full reduction) for the poses the kernel leaves undecided.

    The kernel also checks that each configuration is assembled (the rule of ``check_q(..., assembled=True)``,
    which the caller left to it); where one is not, ``check_q`` on the batch raises its error (``on_invalid=
    "raise"``) or names the rows, which come out singular (NaN)."""
    K_M, bad, todo, closure = evaluate(sm, K, qs, method)
    finite = np.isfinite(qs).all(1)
    if not (closure[finite] <= ASSEMBLED_TOL * max(1.0, sm.mech.length_scale)).all():
        open_ = ~np.isfinite(sm.mech.check_q(qs, batch=True, assembled=True, on_invalid=on_invalid)).all(1) & finite
        K_M[open_], bad[open_], todo[open_] = np.nan, True, False
    rigid = np.zeros(len(qs), bool)
    todo = np.flatnonzero(todo)
    if todo.size:
        K_M[todo], rigid[todo] = sm._chunk(qs[todo], method)
        bad[todo] = rigid[todo] | ~(balanced_condition(K_M[todo]) <= SINGULAR_CONDITION)
    return K_M, bad, rigid
