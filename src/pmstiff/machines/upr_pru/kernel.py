"""The compiled per-pose closed forms behind :mod:`pmstiff.machines.upr_pru.batch`.

One pose in scalar form, so that numba compiles a batch to one loop: Eq. 4 for
the assembly, the paper's unit screws, the closed-form limb compliances of
Eqs. 11 and 16 inverted as 3×3 matrices with one decoupled axial entry, K_M of
Eq. 21 accumulated as rank-one updates, a 6×6 Cholesky factorisation
K_M = L·Lᵀ and the inverse factor L⁻¹, from which κ = 1/|L⁻¹·W_M|² (Eq. 22),
D_M = L⁻ᵀ·L⁻¹·W_M and the compliance C_M = L⁻ᵀ·L⁻¹ follow.

Singularity is decided as :func:`pmstiff.core.conditioning.is_singular` does:
cond₂(S·K·S) > SINGULAR_CONDITION with S = diag(1, 1, 1, 1/ℓ, 1/ℓ, 1/ℓ) and
ℓ² = tr K_rr / tr K_tt. The Cholesky factor of S·K·S is S·L, so with
K̃ = S·K·S the cheap bounds tr K̃ · tr K̃⁻¹ / 36 ≤ cond₂(K̃) ≤ tr K̃ · tr K̃⁻¹
(tr K̃⁻¹ = |L̃⁻¹|_F²) settle almost every pose; only poses whose bounds
straddle the threshold pay for the eigenvalues.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Relative guard on the bounds: a pose within rounding of the threshold goes to the exact test.
_GUARD = 1e-12
# Fused multiply-adds only: IEEE semantics otherwise (NaN and inf tests stay meaningful).
FASTMATH = {"contract"}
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
    """Add UPR limb 1 (sgn = −1) or 2 (+1) to c; return c and k23·w2, k33."""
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
    return c, k23 * ux, 0.0, k23 * uz, k23 * w23, k23 * w24, k23 * w25, k33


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
    root = np.sqrt(max(margin, 0.0))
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
def assemble_one(z, cb, sb, cg, sg, prm, K):
    """Fill K (6, 6) with K_M at one pose (cos/sin of β and γ given); status 0, 1 or 2.

    K_M = Σ k11·w1·w1ᵀ + k22·w2·w2ᵀ + k23·(w2·w3ᵀ + w3·w2ᵀ) + k33·w3·w3ᵀ over the
    limbs (paper Eq. 21), with the limbs' unit screws w1 (actuation), w2 (constraint
    force) and w3 = (0; n) (constraint couple, the same n = y × u for all four).
    """
    px = z * sb / cb
    ux, uz = cb, -sb                                   # u = R·e_x, u_y = 0
    vx, vy, vz = sb * sg, cg, cb * sg                  # v = R·e_y
    nx, nz = -sb, -cb                                  # n = y × u, n_y = 0
    c = (0.0,) * 21                                    # upper triangle of K, row by row
    s3, c, a0, a1, a2, a3, a4, a5, k33_sum = _pru(-1.0, px, ux, uz, nx, nz, c, prm)
    s4, c, b0, b1, b2, b3, b4, b5, k33 = _pru(1.0, px, ux, uz, nx, nz, c, prm)
    if s3 == 1 or s4 == 1:
        return 1
    if s3 == 2 or s4 == 2:
        return 2
    a0 += b0; a1 += b1; a2 += b2; a3 += b3; a4 += b4; a5 += b5; k33_sum += k33
    for sgn in (-1.0, 1.0):
        c, b0, b1, b2, b3, b4, b5, k33 = _upr(sgn, z, px, ux, uz, vx, vy, vz, nx, nz, c, prm)
        a0 += b0; a1 += b1; a2 += b2; a3 += b3; a4 += b4; a5 += b5; k33_sum += k33
    # Couple terms: k23·(w2·w3ᵀ + w3·w2ᵀ) + k33·w3·w3ᵀ with w3 = (0; n), n = (nx, 0, nz).
    K[0, 0] = c[0]
    K[0, 1] = K[1, 0] = c[1]
    K[0, 2] = K[2, 0] = c[2]
    K[0, 3] = K[3, 0] = c[3] + a0 * nx
    K[0, 4] = K[4, 0] = c[4]
    K[0, 5] = K[5, 0] = c[5] + a0 * nz
    K[1, 1] = c[6]
    K[1, 2] = K[2, 1] = c[7]
    K[1, 3] = K[3, 1] = c[8] + a1 * nx
    K[1, 4] = K[4, 1] = c[9]
    K[1, 5] = K[5, 1] = c[10] + a1 * nz
    K[2, 2] = c[11]
    K[2, 3] = K[3, 2] = c[12] + a2 * nx
    K[2, 4] = K[4, 2] = c[13]
    K[2, 5] = K[5, 2] = c[14] + a2 * nz
    K[3, 3] = c[15] + a3 * nx + nx * a3 + k33_sum * nx * nx
    K[3, 4] = K[4, 3] = c[16] + nx * a4
    K[3, 5] = K[5, 3] = c[17] + a3 * nz + nx * a5 + k33_sum * nx * nz
    K[4, 4] = c[18]
    K[4, 5] = K[5, 4] = c[19] + a4 * nz
    K[5, 5] = c[20] + a5 * nz + nz * a5 + k33_sum * nz * nz
    return 0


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
def factor_one(K, Lc, Li, Kb, limit):
    """Cholesky factor Lc and its inverse Li of K; status 0, or 2 if K is not positive
    definite or its balanced condition number exceeds ``limit``."""
    for j in range(6):
        d = K[j, j]
        for k in range(j):
            d -= Lc[j, k] * Lc[j, k]
        if not d > 0.0:
            return 2
        r = np.sqrt(d)
        Lc[j, j] = r
        ir = 1.0 / r
        Li[j, j] = ir
        for i in range(j + 1, 6):
            v = K[i, j]
            for k in range(j):
                v -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = v * ir
    # L⁻¹ by forward substitution, column by column (lower triangular).
    for j in range(6):
        for i in range(j + 1, 6):
            v = 0.0
            for k in range(j, i):
                v -= Lc[i, k] * Li[k, j]
            Li[i, j] = v * Li[i, i]
        for i in range(j):
            Li[i, j] = 0.0
    tt = K[0, 0] + K[1, 1] + K[2, 2]
    rr = K[3, 3] + K[4, 4] + K[5, 5]
    ft = 0.0
    fr = 0.0
    for i in range(6):
        for j in range(min(i + 1, 3)):
            ft += Li[i, j] * Li[i, j]
        for j in range(3, i + 1):
            fr += Li[i, j] * Li[i, j]
    # tr K̃ = tt + rr/ℓ² = 2·tt; tr K̃⁻¹ = |L⁻¹·S⁻¹|_F² = ft + ℓ²·fr.
    upper = 2.0 * tt * (ft + fr * rr / tt)
    if upper <= limit * (1.0 - _GUARD):
        return 0
    if upper > 36.0 * limit * (1.0 + _GUARD):
        return 2
    if balanced_condition_one(K, Kb) <= limit:
        return 0
    return 2


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def kappa_one(Li, w, y):
    """|L⁻¹·w|² with y = L⁻¹·w written out (κ = 1/that, paper Eq. 22)."""
    s = 0.0
    for i in range(6):
        v = 0.0
        for j in range(i + 1):
            v += Li[i, j] * w[j]
        y[i] = v
        s += v * v
    return s


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def block_eigmax(Li, o):
    """Largest eigenvalue of the 3×3 diagonal block ``o`` (0 or 3) of C = L⁻ᵀ·L⁻¹."""
    c = np.empty((3, 3))
    for a in range(3):
        for b in range(a, 3):
            v = 0.0
            for k in range(o + b, 6):
                v += Li[k, o + a] * Li[k, o + b]
            c[a, b] = v
            c[b, a] = v
    return eigmax3(c[0, 0], c[1, 1], c[2, 2], c[0, 1], c[1, 2], c[0, 2])


@njit(cache=True, error_model="numpy", fastmath=_FM, inline="always")
def eigmax3(a, b, c, d, e, f):
    """Largest eigenvalue of [[a, d, f], [d, b, e], [f, e, c]] (trigonometric closed form)."""
    p1 = d * d + e * e + f * f
    q = (a + b + c) / 3.0
    if p1 == 0.0:
        return max(a, max(b, c))
    aa, bb, cc = a - q, b - q, c - q
    p = np.sqrt((aa * aa + bb * bb + cc * cc + 2.0 * p1) / 6.0)
    ip = 1.0 / p
    aa, bb, cc, dd, ee, ff = aa * ip, bb * ip, cc * ip, d * ip, e * ip, f * ip
    r = 0.5 * (aa * (bb * cc - ee * ee) - dd * (dd * cc - ee * ff) + ff * (dd * ee - bb * ff))
    r = min(1.0, max(-1.0, r))
    return q + 2.0 * p * np.cos(np.arccos(r) / 3.0)
