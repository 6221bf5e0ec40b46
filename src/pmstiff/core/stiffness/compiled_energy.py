"""The energy method's K_M at one pose, compiled: :func:`pmstiff.core.stiffness.energy.stiffness_only` for one
configuration, with the rows of :mod:`pmstiff.core.stiffness.energy_rows` and the blocks of
:meth:`pmstiff.core.stiffness.cartesian.StiffnessModel.matrices`.

The passive columns A_p (scaled) get a Householder QR; its trailing columns W span their left null
space, M = Wᵀ·A_e are the independent constraints on the elastic coordinates and
K_M = W_e·(M·C·Mᵀ)⁻¹·W_eᵀ (W_e: the platform rows of W). Where the numpy path would leave the pose
to :func:`pmstiff.core.stiffness.energy.reduce` (passive columns or constraints nearly dependent, by the same
tests: :data:`~pmstiff.core.stiffness.energy.GRAM_RTOL`), this returns False and the caller takes the numpy
path for that pose.
"""

from __future__ import annotations

import numba
import numpy as np

from . import compiled_members as cm
from .compiled_linalg import cholesky, cholesky_solve, ratio_above, triangular_condition
from .energy import GRAM_RTOL


@numba.njit(cache=True, inline="always")
def _joint_column(E, p, Jw, c, A, col):
    """Column ``col`` of ``A``: the closure and platform rows of joint column ``c`` of the world twists."""
    wx, wy, wz = Jw[3, c], Jw[4, c], Jw[5, c]
    for r in range(len(E.f1)):
        i = E.comp[r]
        val = 0.0
        for side in range(2):
            f = E.f1[r] if side == 0 else E.f2[r]
            if f < 0 or not E.fmask[f, c]:
                continue
            if i == 0:
                v = Jw[0, c] + wy * p[f, 2] - wz * p[f, 1]
            elif i == 1:
                v = Jw[1, c] + wz * p[f, 0] - wx * p[f, 2]
            elif i == 2:
                v = Jw[2, c] + wx * p[f, 1] - wy * p[f, 0]
            else:
                v = Jw[i, c]
            val += v if side == 0 else -v
        A[r, col] = val


@numba.njit(cache=True, inline="always")
def _transport_columns(E, p, origin, u, w, carried, A, col):
    """Column ``col`` of ``A``: the twist (u; w) at ``origin`` moved to each carried frame of the rows."""
    for r in range(len(E.f1)):
        i = E.comp[r]
        val = 0.0
        for side in range(2):
            f = E.f1[r] if side == 0 else E.f2[r]
            if f < 0 or not carried[f]:
                continue
            if i < 3:                                   # u + w × (p_f − origin)
                rx, ry, rz = p[f, 0] - origin[0], p[f, 1] - origin[1], p[f, 2] - origin[2]
                v = u[i] + (w[1] * rz - w[2] * ry if i == 0 else w[2] * rx - w[0] * rz if i == 1
                            else w[0] * ry - w[1] * rx)
            else:
                v = w[i - 3]
            val += v if side == 0 else -v
        A[r, col] = val


@numba.njit(cache=True, inline="always")
def _member_columns(E, p, b, carried, A, c0):
    """Columns c0…c0 + 5 of ``A``: a member's six unit deflection twists at its ``to`` origin ``b``
    moved to each carried frame of the rows (:func:`pmstiff.core.stiffness.energy_rows.member_rows`)."""
    for r in range(len(E.f1)):
        i = E.comp[r]
        for k in range(6):
            A[r, c0 + k] = 0.0
        for side in range(2):
            f = E.f1[r] if side == 0 else E.f2[r]
            if f < 0 or not carried[f]:
                continue
            s = 1.0 if side == 0 else -1.0
            A[r, c0 + i] += s                             # the identity blocks
            if i < 3:                                     # −[r]× with r = p_f − b
                rx, ry, rz = p[f, 0] - b[0], p[f, 1] - b[1], p[f, 2] - b[2]
                if i == 0:
                    A[r, c0 + 4] += s * rz
                    A[r, c0 + 5] -= s * ry
                elif i == 1:
                    A[r, c0 + 3] -= s * rz
                    A[r, c0 + 5] += s * rx
                else:
                    A[r, c0 + 3] += s * ry
                    A[r, c0 + 4] -= s * rx


@numba.njit(cache=True)
def work(E, M):
    """Work arrays of :func:`stiffness` (one set per thread)."""
    rows, n_p, n_e = len(E.f1), len(E.p_cols), E.n_e
    r0 = max(rows - n_p, 1)
    return (np.zeros((rows, n_p)), np.zeros((rows, n_e)), np.empty((len(M.a), 6, 6)), np.zeros((n_p, rows)),
            np.empty((rows, r0)), np.empty((r0, n_e)), np.empty((r0, r0)), np.empty((r0, r0)), np.empty((r0, r0)),
            np.empty((r0, 6)), np.empty((r0, 6)), np.zeros((6, 6)), np.zeros(3), np.zeros(3), np.empty((3, 3)))


@numba.njit(cache=True)
def matrices(E, M, p, R, Jw, joint_p, joint_R, length, Ap, Ae, Cm, u, w, ax, mwork):
    """A_p ``(rows, n_p)``, A_e ``(rows, n_e)`` (unscaled) and the members' compliances ``Cm``
    ``(M, 6, 6)`` at their ``to`` origins. False where a member cannot be evaluated."""
    for k in range(len(E.p_cols)):
        _joint_column(E, p, Jw, E.p_cols[k], Ap, k)
    for k in range(len(E.act_cols)):
        _joint_column(E, p, Jw, E.act_cols[k], Ae, k)
    for j in range(len(M.a)):
        pa, pb = p[M.a[j]], p[M.b[j]]
        if not cm.axes(M, j, pa, pb, R[M.a[j]], True, length, ax):
            return False
        if not cm.compliance(M, j, pa, pb, pb, ax, Cm[j], mwork):
            return False
        _member_columns(E, p, pb, E.carried[j], Ae, E.mem_c0[j])
    for b in range(len(E.cj_joint)):
        kj = E.cj_joint[b]
        Rj = joint_R[kj]
        for a in range(E.cj_first[b], E.cj_first[b + 1]):
            ax_i = E.cj_axes[a]
            for i in range(3):                          # the soft axis in base coordinates
                u[i] = Rj[i, ax_i] if ax_i < 3 else 0.0
                w[i] = Rj[i, ax_i - 3] if ax_i >= 3 else 0.0
            _transport_columns(E, p, joint_p[kj], u, w, E.cj_mask[b], Ae, E.cj_c0[b] + a - E.cj_first[b])
    return True


@numba.njit(cache=True, inline="always")
def _block(E, Cm, blk, C):
    """(first column, size) of elastic block ``blk`` (actuators, members, compliant joints), its
    compliance into ``C`` ``(6, 6)``."""
    nA, nM = len(E.act_cols), len(E.mem_c0)
    if blk < nA:
        C[0, 0] = 1.0 / E.act_k[blk]
        return blk, 1
    if blk < nA + nM:
        C[:, :] = Cm[blk - nA]
        return E.mem_c0[blk - nA], 6
    b = blk - nA - nM
    k = E.cj_first[b + 1] - E.cj_first[b]
    f = E.cj_kfirst[b]
    for i in range(k):
        for j in range(k):
            C[i, j] = E.cj_Kinv[f + i * k + j]
    return E.cj_c0[b], k


@numba.njit(cache=True)
def stiffness(E, M, p, R, Jw, joint_p, joint_R, length, K, work, mwork):
    """K_M ``(6, 6)`` at o (base axes) by the energy method, into ``K`` (``work`` from :func:`work`,
    ``mwork`` from :func:`pmstiff.core.stiffness.compiled_members.scratch`). False where the numpy path
    must decide (a member it cannot evaluate, nearly dependent columns or constraints)."""
    rows, n_p, n_e = len(E.f1), len(E.p_cols), E.n_e
    r0 = rows - n_p
    if n_p == 0 or r0 < 1 or n_e < r0:
        return False
    Ap, Ae, Cm, V, W, Ms, G, L, X, MC, Y, C, u, w, ax = work
    Ae[:, :] = 0.0
    if not matrices(E, M, p, R, Jw, joint_p, joint_R, length, Ap, Ae, Cm, u, w, ax, mwork):
        return False
    for r in range(rows):
        for c in range(n_p):
            Ap[r, c] *= E.row_scale[r] * E.p_scale[c]
        for c in range(n_e):
            Ae[r, c] *= E.row_scale[r] * E.e_scale[c]
    # Householder QR of Ap: reflectors v_j (unit), R in the upper triangle of Ap.
    for j in range(n_p):
        nx = 0.0
        for i in range(j, rows):
            nx += Ap[i, j] * Ap[i, j]
        nx = np.sqrt(nx)
        alpha = -nx if Ap[j, j] >= 0 else nx
        nv = 0.0
        for i in range(j, rows):
            V[j, i] = Ap[i, j] - alpha if i == j else Ap[i, j]
            nv += V[j, i] * V[j, i]
        nv = np.sqrt(nv)
        if nv > 0:
            for i in range(j, rows):
                V[j, i] /= nv
        for c in range(j, n_p):
            d = 0.0
            for i in range(j, rows):
                d += V[j, i] * Ap[i, c]
            for i in range(j, rows):
                Ap[i, c] -= 2 * V[j, i] * d
    if not triangular_condition(Ap[:n_p, :n_p]) < GRAM_RTOL ** -0.5:
        return False
    # W = Q[:, n_p:]: the reflectors applied, last first, to the trailing columns of the identity.
    W[:, :] = 0.0
    for c in range(r0):
        W[n_p + c, c] = 1.0
    for j in range(n_p - 1, -1, -1):
        for c in range(r0):
            d = 0.0
            for i in range(j, rows):
                d += V[j, i] * W[i, c]
            for i in range(j, rows):
                W[i, c] -= 2 * V[j, i] * d
    Ms[:, :] = 0.0                                      # Wᵀ·Ae, skipping Ae's zeros
    for i in range(rows):
        for c in range(n_e):
            a = Ae[i, c]
            if a != 0.0:
                for k in range(r0):
                    Ms[k, c] += W[i, k] * a
    for i in range(r0):
        for j in range(i + 1):
            acc = 0.0
            for c in range(n_e):
                acc += Ms[i, c] * Ms[j, c]
            G[i, j] = G[j, i] = acc
    if not ratio_above(G, L, GRAM_RTOL):
        return False
    for c in range(n_e):                                # Ms·S⁻¹: the blocks' compliances unscaled
        inv = 1.0 / E.e_scale[c]
        for i in range(r0):
            Ms[i, c] *= inv
    X[:, :] = 0.0                                       # X = Σ Ms_b·C_b·Ms_bᵀ, lower triangle
    nA, nM = len(E.act_cols), len(E.mem_c0)
    for a in range(nA):
        ca = 1.0 / E.act_k[a]
        for i in range(r0):
            for j in range(i + 1):
                X[i, j] += Ms[i, a] * ca * Ms[j, a]
    for blk in range(nA, nA + nM + len(E.cj_joint)):
        if blk < nA + nM:
            c0, k, Cb = E.mem_c0[blk - nA], 6, Cm[blk - nA]
        else:
            c0, k = _block(E, Cm, blk, C)
            Cb = C
        for i in range(r0):
            for b in range(k):
                acc = 0.0
                for a in range(k):
                    acc += Ms[i, c0 + a] * Cb[a, b]
                MC[i, b] = acc
        for i in range(r0):
            for j in range(i + 1):
                acc = 0.0
                for b in range(k):
                    acc += MC[i, b] * Ms[j, c0 + b]
                X[i, j] += acc
    for i in range(r0):
        for j in range(i):
            X[j, i] = X[i, j]
    if not cholesky(X, L):
        return False
    for i in range(r0):                                 # Y = W_eᵀ
        for a in range(6):
            Y[i, a] = W[rows - 6 + a, i]
    cholesky_solve(L, Y)
    for a in range(6):
        for b in range(6):
            acc = 0.0
            for i in range(r0):
                acc += W[rows - 6 + a, i] * Y[i, b]
            K[a, b] = E.row_scale[rows - 6 + a] * acc * E.row_scale[rows - 6 + b]
    for a in range(6):
        for b in range(a + 1, 6):
            K[a, b] = K[b, a] = (K[a, b] + K[b, a]) / 2
    return True
