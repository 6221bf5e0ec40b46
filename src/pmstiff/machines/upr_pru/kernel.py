"""The compiled per-pose closed forms behind :mod:`pmstiff.machines.upr_pru.batch`.

One pose in scalar form, so that numba compiles a batch to one loop: Eq. 4 for
the assembly, the paper's unit screws, the closed-form limb compliances of
Eqs. 11 and 16 inverted as 3×3 matrices with one decoupled axial entry, K_M of
Eq. 21 accumulated as rank-one updates, a 6×6 Cholesky factorisation
K_M = L·Lᵀ and the inverse factor L⁻¹, from which κ = 1/|L⁻¹·W_M|² (Eq. 22),
D_M = L⁻ᵀ·L⁻¹·W_M and the compliance C_M = L⁻ᵀ·L⁻¹ follow.

Singularity is decided as :func:`pmstiff.core.stiffness.conditioning.is_singular` does:
cond₂(S·K·S) > SINGULAR_CONDITION with S = diag(1, 1, 1, 1/ℓ, 1/ℓ, 1/ℓ) and
ℓ² = tr K_rr / tr K_tt. The Cholesky factor of S·K·S is S·L, so with
K̃ = S·K·S the cheap bounds tr K̃ · tr K̃⁻¹ / 36 ≤ cond₂(K̃) ≤ tr K̃ · tr K̃⁻¹
(tr K̃⁻¹ = |L̃⁻¹|_F²) settle almost every pose; only poses whose bounds
straddle the threshold pay for the eigenvalues.

Everything is inlined into the block functions of :mod:`.batch` (``inline="always"``),
with K_M and L⁻¹ as tuples of their 21 triangle entries, so that they stay in
registers: three times faster than passing them between compiled functions, at the
price of a longer first compilation (cached afterwards). numba's cache keys on the
calling file only: after editing this file, touch ``batch.py``.

The per-pose code is branch-free apart from selects and calls nothing but sqrt, cos,
sin and arccos, so that LLVM vectorises the loops over poses (several poses per SIMD
register; about twice as fast as one at a time). Python's ``max``/``min`` are kept out:
numba compiles them as functions of their own, and one call in the loop body stops the
vectoriser. The rare branchy work (the exact condition test, NaN filling) runs in a
second pass over the block.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Relative guard on the bounds: a pose within rounding of the threshold goes to the exact test.
_GUARD = 1e-12
# Strict IEEE arithmetic, without fused multiply-adds: with them (10-20 % faster) a pose's bits
# depended on how LLVM chose to fuse, which differed between a vectorised loop body and its scalar
# remainder, and between a fresh compile and numba's cached one (a Dask worker loads the cache),
# while sweeps must give the same bits on every scheduler. Without them every operation rounds
# once, in any lane and any process.
FASTMATH = False
_FM = FASTMATH


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def _limb_stiffness(L, iL, nb, ns, EA, iGAs, iEI, iGJ):
    """(k11, k22, k23, k33): the inverse of the limb compliance of paper Eqs. 11 / 16,
    C_L = [[L/EA, 0, 0], [0, c22, c23], [0, c23, c33]] (actuation, force, couple)."""
    c22 = L * iGAs + L * L * L * iEI * (1.0 / 3.0)
    c23 = -nb * L * L * iEI * 0.5
    c33 = nb * nb * L * iEI + ns * ns * L * iGJ
    idet = 1.0 / (c22 * c33 - c23 * c23)
    return EA * iL, c33 * idet, -c23 * idet, c22 * idet


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def _upr(sgn, z, px, ux, uz, vx, vy, vz, nx, nz, c, prm):
    """Add UPR limb 1 (sgn = −1) or 2 (+1) to c; return c, k23·w2, k33 and whether the stroke is
    shorter than the link diameter d (out of reach, as in :func:`~.kinematics.assemble`)."""
    l1, l2 = prm[0], prm[1]
    rax, ray, raz = sgn * l1 * vx, sgn * l1 * vy, sgn * l1 * vz          # A − p
    rbx, rby, rbz = -px, sgn * l2, -z                                    # B − p
    dx, dy, dz = rax - rbx, ray - rby, raz - rbz
    L = np.sqrt(dx * dx + dy * dy + dz * dz)
    iL = 1.0 / L
    sx, sy, sz = dx * iL, dy * iL, dz * iL
    # y1 = z1 × x1 with z1 = s, x1 = u (paper Eq. 7); only its x, z parts meet n.
    nb = nx * sy * uz - nz * sy * ux
    ns = nx * sx + nz * sz
    k11, k22, k23, k33 = _limb_stiffness(L, iL, nb, ns, prm[5], prm[10], prm[11], prm[12])
    # w1: actuation force along s through B; w2: constraint force along u through B.
    w23, w24, w25 = rby * uz, rbz * ux - rbx * uz, -rby * ux
    c = _acc(c, k11, k22, sx, sy, sz, rby * sz - rbz * sy, rbz * sx - rbx * sz, rbx * sy - rby * sx,
             ux, 0.0, uz, w23, w24, w25)
    return c, k23 * ux, 0.0, k23 * uz, k23 * w23, k23 * w24, k23 * w25, k33, L < prm[14]


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def _pru(sgn, px, ux, uz, nx, nz, c, prm):
    """Add PRU limb 3 (sgn = −1) or 4 (+1) to c; status 0/1/2, c, k23·w2, k33."""
    l3, l4, l, tol, il = prm[2], prm[3], prm[4], prm[9], prm[13]
    rax, raz = sgn * l3 * ux, sgn * l3 * uz
    span = px + rax - sgn * l4
    margin = l * l - span * span                                         # paper Eq. 4 radicand
    code = 0
    if margin < -tol:
        code = 1
    elif margin <= tol:
        code = 2
    root = np.sqrt(margin if margin > 0.0 else 0.0)                      # a select, not max(): see the module docstring
    rbx, rbz = sgn * l4 - px, raz - root                                 # slider below A
    sx, sz = span * il, root * il
    # x3 = y3 × z3 with y3 = y (paper Eq. 13): (sz, 0, −sx).
    nb = nx * sz - nz * sx
    ns = nx * sx + nz * sz
    k11, k22, k23, k33 = _limb_stiffness(l, il, nb, ns, prm[5], prm[10], prm[11], prm[12])
    # w1: actuation force along s through B; w2: constraint force along y through A.
    c = _acc(c, k11, k22, sx, 0.0, sz, 0.0, rbz * sx - rbx * sz, 0.0,
             0.0, 1.0, 0.0, -raz, 0.0, rax)
    return code, c, 0.0, k23, 0.0, -k23 * raz, 0.0, k23 * rax, k33


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def assemble(z, cb, sb, cg, sg, prm):
    """(status 0/1/2, K_M as its 21 upper entries row by row) at one pose, cos/sin of β, γ given.

    K_M = Σ k11·w1·w1ᵀ + k22·w2·w2ᵀ + k23·(w2·w3ᵀ + w3·w2ᵀ) + k33·w3·w3ᵀ over the
    limbs (paper Eq. 21), with the limbs' unit screws w1 (actuation), w2 (constraint
    force) and w3 = (0; n) (constraint couple, the same n = y × u for all four).
    Branch-free: an unreachable pose still yields numbers, flagged by the status.
    """
    px = z * sb / cb
    ux, uz = cb, -sb                                   # u = R·e_x, u_y = 0
    vx, vy, vz = sb * sg, cg, cb * sg                  # v = R·e_y
    nx, nz = -sb, -cb                                  # n = y × u, n_y = 0
    c = (0.0,) * 21
    s3, c, a0, a1, a2, a3, a4, a5, k33 = _pru(-1.0, px, ux, uz, nx, nz, c, prm)
    s4, c, b0, b1, b2, b3, b4, b5, k = _pru(1.0, px, ux, uz, nx, nz, c, prm)
    a0 += b0; a1 += b1; a2 += b2; a3 += b3; a4 += b4; a5 += b5; k33 += k
    c, b0, b1, b2, b3, b4, b5, k, short1 = _upr(-1.0, z, px, ux, uz, vx, vy, vz, nx, nz, c, prm)
    a0 += b0; a1 += b1; a2 += b2; a3 += b3; a4 += b4; a5 += b5; k33 += k
    c, b0, b1, b2, b3, b4, b5, k, short2 = _upr(1.0, z, px, ux, uz, vx, vy, vz, nx, nz, c, prm)
    a0 += b0; a1 += b1; a2 += b2; a3 += b3; a4 += b4; a5 += b5; k33 += k
    code = 1 if (s3 == 1) | (s4 == 1) | short1 | short2 else (2 if (s3 == 2) | (s4 == 2) else 0)
    # The couple terms, with a = Σ k23·w2 and n = (nx, 0, nz) at entries 3 and 5.
    return code, (c[0], c[1], c[2], c[3] + a0 * nx, c[4], c[5] + a0 * nz, c[6], c[7], c[8] + a1 * nx, c[9],
                  c[10] + a1 * nz, c[11], c[12] + a2 * nx, c[13], c[14] + a2 * nz,
                  c[15] + a3 * nx + nx * a3 + k33 * nx * nx, c[16] + nx * a4,
                  c[17] + a3 * nz + nx * a5 + k33 * nx * nz, c[18], c[19] + a4 * nz,
                  c[20] + a5 * nz + nz * a5 + k33 * nz * nz)


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def _acc(c, k1, k2, a0, a1, a2, a3, a4, a5, b0, b1, b2, b3, b4, b5):
    """c + k1·a·aᵀ + k2·b·bᵀ on the 21 upper-triangle entries (kept in registers)."""
    f0, f1, f2, f3, f4, f5 = k1 * a0, k1 * a1, k1 * a2, k1 * a3, k1 * a4, k1 * a5
    g0, g1, g2, g3, g4, g5 = k2 * b0, k2 * b1, k2 * b2, k2 * b3, k2 * b4, k2 * b5
    return (c[0] + f0 * a0 + g0 * b0, c[1] + f0 * a1 + g0 * b1, c[2] + f0 * a2 + g0 * b2,
            c[3] + f0 * a3 + g0 * b3, c[4] + f0 * a4 + g0 * b4, c[5] + f0 * a5 + g0 * b5,
            c[6] + f1 * a1 + g1 * b1, c[7] + f1 * a2 + g1 * b2, c[8] + f1 * a3 + g1 * b3,
            c[9] + f1 * a4 + g1 * b4, c[10] + f1 * a5 + g1 * b5, c[11] + f2 * a2 + g2 * b2,
            c[12] + f2 * a3 + g2 * b3, c[13] + f2 * a4 + g2 * b4, c[14] + f2 * a5 + g2 * b5,
            c[15] + f3 * a3 + g3 * b3, c[16] + f3 * a4 + g3 * b4, c[17] + f3 * a5 + g3 * b5,
            c[18] + f4 * a4 + g4 * b4, c[19] + f4 * a5 + g4 * b5, c[20] + f5 * a5 + g5 * b5)


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def balanced_condition_one(K, Kb):
    """cond₂(S·K·S) of a symmetric positive definite K (6, 6) by its eigenvalues; Kb is scratch."""
    tt = K[0, 0] + K[1, 1] + K[2, 2]
    rr = K[3, 3] + K[4, 4] + K[5, 5]
    if not (tt > 0.0 and rr > 0.0):
        return np.inf
    inv_ell = np.sqrt(tt / rr)
    for i in range(6):
        si = inv_ell if i >= 3 else 1.0
        for j in range(6):
            sj = inv_ell if j >= 3 else 1.0
            Kb[i, j] = K[i, j] * si * sj
    lam = np.linalg.eigvalsh(Kb)
    if not lam[0] > 0.0:
        return np.inf
    return lam[5] / lam[0]


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def chol_inv(c):
    """(ok, L⁻¹): the inverse Cholesky factor of K (21 upper entries, row by row) as 21
    lower entries, row by row; ok is False if K is not positive definite (then L⁻¹ is junk).
    Written out so that the compiler keeps it in registers."""
    ok = True
    d = c[0]
    ok = ok & (d > 0.0)
    i0 = 1.0 / np.sqrt(d if d > 0.0 else 1.0)
    L10 = (c[1]) * i0
    L20 = (c[2]) * i0
    L30 = (c[3]) * i0
    L40 = (c[4]) * i0
    L50 = (c[5]) * i0
    d = c[6] - L10 * L10
    ok = ok & (d > 0.0)
    i1 = 1.0 / np.sqrt(d if d > 0.0 else 1.0)
    L21 = (c[7] - L20 * L10) * i1
    L31 = (c[8] - L30 * L10) * i1
    L41 = (c[9] - L40 * L10) * i1
    L51 = (c[10] - L50 * L10) * i1
    d = c[11] - L20 * L20 - L21 * L21
    ok = ok & (d > 0.0)
    i2 = 1.0 / np.sqrt(d if d > 0.0 else 1.0)
    L32 = (c[12] - L30 * L20 - L31 * L21) * i2
    L42 = (c[13] - L40 * L20 - L41 * L21) * i2
    L52 = (c[14] - L50 * L20 - L51 * L21) * i2
    d = c[15] - L30 * L30 - L31 * L31 - L32 * L32
    ok = ok & (d > 0.0)
    i3 = 1.0 / np.sqrt(d if d > 0.0 else 1.0)
    L43 = (c[16] - L40 * L30 - L41 * L31 - L42 * L32) * i3
    L53 = (c[17] - L50 * L30 - L51 * L31 - L52 * L32) * i3
    d = c[18] - L40 * L40 - L41 * L41 - L42 * L42 - L43 * L43
    ok = ok & (d > 0.0)
    i4 = 1.0 / np.sqrt(d if d > 0.0 else 1.0)
    L54 = (c[19] - L50 * L40 - L51 * L41 - L52 * L42 - L53 * L43) * i4
    d = c[20] - L50 * L50 - L51 * L51 - L52 * L52 - L53 * L53 - L54 * L54
    ok = ok & (d > 0.0)
    i5 = 1.0 / np.sqrt(d if d > 0.0 else 1.0)
    M00 = i0
    M10 = -(L10 * M00) * i1
    M20 = -(L20 * M00 + L21 * M10) * i2
    M30 = -(L30 * M00 + L31 * M10 + L32 * M20) * i3
    M40 = -(L40 * M00 + L41 * M10 + L42 * M20 + L43 * M30) * i4
    M50 = -(L50 * M00 + L51 * M10 + L52 * M20 + L53 * M30 + L54 * M40) * i5
    M11 = i1
    M21 = -(L21 * M11) * i2
    M31 = -(L31 * M11 + L32 * M21) * i3
    M41 = -(L41 * M11 + L42 * M21 + L43 * M31) * i4
    M51 = -(L51 * M11 + L52 * M21 + L53 * M31 + L54 * M41) * i5
    M22 = i2
    M32 = -(L32 * M22) * i3
    M42 = -(L42 * M22 + L43 * M32) * i4
    M52 = -(L52 * M22 + L53 * M32 + L54 * M42) * i5
    M33 = i3
    M43 = -(L43 * M33) * i4
    M53 = -(L53 * M33 + L54 * M43) * i5
    M44 = i4
    M54 = -(L54 * M44) * i5
    M55 = i5
    return ok, (M00, M10, M11, M20, M21, M22, M30, M31,
                M32, M33, M40, M41, M42, M43, M44, M50,
                M51, M52, M53, M54, M55)


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def trace_bound(c, m):
    """tr K̃ · tr K̃⁻¹ ≥ cond₂(K̃) for K̃ = S·K·S (see the module docstring)."""
    tt = c[0] + c[6] + c[11]
    rr = c[15] + c[18] + c[20]
    ft = m[0] * m[0] + m[1] * m[1] + m[2] * m[2] + m[3] * m[3] + m[4] * m[4] + m[5] * m[5] + m[6] * m[6] + m[7] * m[7] + m[8] * m[8] + m[10] * m[10] + m[11] * m[11] + m[12] * m[12] + m[15] * m[15] + m[16] * m[16] + m[17] * m[17]
    fr = m[9] * m[9] + m[13] * m[13] + m[14] * m[14] + m[18] * m[18] + m[19] * m[19] + m[20] * m[20]
    # tr K̃ = tt + rr/ℓ² = 2·tt; tr K̃⁻¹ = |L⁻¹·S⁻¹|_F² = ft + ℓ²·fr, ℓ² = rr/tt.
    return 2.0 * tt * ft + 2.0 * rr * fr


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def solve_half(m, w):
    """(|y|², y) with y = L⁻¹·w: κ = 1/|y|² (paper Eq. 22)."""
    y0 = m[0] * w[0]
    y1 = m[1] * w[0] + m[2] * w[1]
    y2 = m[3] * w[0] + m[4] * w[1] + m[5] * w[2]
    y3 = m[6] * w[0] + m[7] * w[1] + m[8] * w[2] + m[9] * w[3]
    y4 = m[10] * w[0] + m[11] * w[1] + m[12] * w[2] + m[13] * w[3] + m[14] * w[4]
    y5 = m[15] * w[0] + m[16] * w[1] + m[17] * w[2] + m[18] * w[3] + m[19] * w[4] + m[20] * w[5]
    return (y0 * y0 + y1 * y1 + y2 * y2 + y3 * y3 + y4 * y4 + y5 * y5), (y0, y1, y2, y3, y4, y5)


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def back(m, y):
    """L⁻ᵀ·y: D_M = K⁻¹·w = L⁻ᵀ·(L⁻¹·w)."""
    return (m[0] * y[0] + m[1] * y[1] + m[3] * y[2] + m[6] * y[3] + m[10] * y[4] + m[15] * y[5],
            m[2] * y[1] + m[4] * y[2] + m[7] * y[3] + m[11] * y[4] + m[16] * y[5],
            m[5] * y[2] + m[8] * y[3] + m[12] * y[4] + m[17] * y[5],
            m[9] * y[3] + m[13] * y[4] + m[18] * y[5],
            m[14] * y[4] + m[19] * y[5],
            m[20] * y[5])


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def compliance_t(m):
    """Largest eigenvalue of the translational block of C_M = L⁻ᵀ·L⁻¹."""
    return eigmax3(m[0] * m[0] + m[1] * m[1] + m[3] * m[3] + m[6] * m[6] + m[10] * m[10] + m[15] * m[15],
                   m[2] * m[2] + m[4] * m[4] + m[7] * m[7] + m[11] * m[11] + m[16] * m[16],
                   m[5] * m[5] + m[8] * m[8] + m[12] * m[12] + m[17] * m[17],
                   m[1] * m[2] + m[3] * m[4] + m[6] * m[7] + m[10] * m[11] + m[15] * m[16],
                   m[4] * m[5] + m[7] * m[8] + m[11] * m[12] + m[16] * m[17],
                   m[3] * m[5] + m[6] * m[8] + m[10] * m[12] + m[15] * m[17])


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def compliance_r(m):
    """Largest eigenvalue of the rotational block of C_M = L⁻ᵀ·L⁻¹."""
    return eigmax3(m[9] * m[9] + m[13] * m[13] + m[18] * m[18],
                   m[14] * m[14] + m[19] * m[19],
                   m[20] * m[20],
                   m[13] * m[14] + m[18] * m[19],
                   m[19] * m[20],
                   m[18] * m[20])


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def fill(c, K):
    """Write the 21 upper entries c into the symmetric K (6, 6)."""
    K[0, 0] = c[0]
    K[0, 1] = K[1, 0] = c[1]
    K[0, 2] = K[2, 0] = c[2]
    K[0, 3] = K[3, 0] = c[3]
    K[0, 4] = K[4, 0] = c[4]
    K[0, 5] = K[5, 0] = c[5]
    K[1, 1] = c[6]
    K[1, 2] = K[2, 1] = c[7]
    K[1, 3] = K[3, 1] = c[8]
    K[1, 4] = K[4, 1] = c[9]
    K[1, 5] = K[5, 1] = c[10]
    K[2, 2] = c[11]
    K[2, 3] = K[3, 2] = c[12]
    K[2, 4] = K[4, 2] = c[13]
    K[2, 5] = K[5, 2] = c[14]
    K[3, 3] = c[15]
    K[3, 4] = K[4, 3] = c[16]
    K[3, 5] = K[5, 3] = c[17]
    K[4, 4] = c[18]
    K[4, 5] = K[5, 4] = c[19]
    K[5, 5] = c[20]


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def pose(z, cb, sb, cg, sg, prm, limit):
    """(status, K as 21 entries, L⁻¹ as 21 entries) at one pose. Status 3: the trace bounds
    straddle ``limit``, the caller decides with :func:`exact_status`."""
    code, c = assemble(z, cb, sb, cg, sg, prm)
    ok, m = chol_inv(c)
    if code == 0:
        if not ok:
            code = 2
        else:
            upper = trace_bound(c, m)
            if upper > 36.0 * limit * (1.0 + _GUARD):
                code = 2
            elif upper > limit * (1.0 - _GUARD):
                code = 3
    return code, c, m


@njit(cache=True, error_model="numpy", fastmath=_FM)
def exact_status(c, K, Kb, limit):
    """0 or 2 from the eigenvalues of S·K·S (the rare poses near the threshold)."""
    fill(c, K)
    return 0 if balanced_condition_one(K, Kb) <= limit else 2


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def eigmax3(a, b, c, d, e, f):
    """Largest eigenvalue of [[a, d, f], [d, b, e], [f, e, c]] (trigonometric closed form),
    branch-free (selects), so that the loops around it vectorise."""
    p1 = d * d + e * e + f * f
    q = (a + b + c) / 3.0
    aa, bb, cc = a - q, b - q, c - q
    p = np.sqrt((aa * aa + bb * bb + cc * cc + 2.0 * p1) / 6.0)
    ip = 1.0 / (p if p > 0.0 else 1.0)
    aa, bb, cc, dd, ee, ff = aa * ip, bb * ip, cc * ip, d * ip, e * ip, f * ip
    r = 0.5 * (aa * (bb * cc - ee * ee) - dd * (dd * cc - ee * ff) + ff * (dd * ee - bb * ff))
    r = 1.0 if r > 1.0 else (-1.0 if r < -1.0 else r)
    diagonal = a if (a >= b and a >= c) else (b if b >= c else c)
    return diagonal if p1 == 0.0 else q + 2.0 * p * np.cos(np.arccos(r) / 3.0)
