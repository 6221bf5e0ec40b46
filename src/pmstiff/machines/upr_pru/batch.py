"""Compiled batch evaluation of K_M, D_M and κ on the paper's closed forms.

The same model as :func:`pmstiff.stiffness.evaluate` with ``method="analytic"``,
written per pose in scalar form so numba compiles it to one loop over the
batch: Eq. 4 for the assembly, the paper's unit screws, the closed-form limb
compliances of Eqs. 11 and 16 inverted as 3×3 matrices with one decoupled axial
entry, K_M of Eq. 21 accumulated as rank-one updates, and a 6×6 Cholesky
factorisation K_M = L·Lᵀ, so that κ = 1/|L⁻¹·W_M|² (Eq. 22) needs only the
forward substitution. Tests hold it to the generic path to 1e-10.

Status codes per pose: 0 valid, 1 unreachable, 2 singular (a PRU link parallel
to x, or K_M not positive definite). Values there are NaN.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .design import Design
from .kinematics import SINGULAR_MARGIN, check_pose_arrays
from ...core.screws import check_wrench

VALID, UNREACHABLE, SINGULAR = 0, 1, 2


@njit(cache=True, error_model="numpy")
def _stiffness_one(z, beta, gamma, prm, K):
    """Fill K (6, 6) with K_M at one pose; return the status code."""
    l1, l2, l3, l4, l, EA, GAs, EI, GJ, tol = (prm[0], prm[1], prm[2], prm[3], prm[4],
                                               prm[5], prm[6], prm[7], prm[8], prm[9])
    iGAs, iEI, iGJ, il = 1.0 / GAs, 1.0 / EI, 1.0 / GJ, 1.0 / l   # multiply, not divide
    cb, sb, cg, sg = np.cos(beta), np.sin(beta), np.cos(gamma), np.sin(gamma)
    px = z * sb / cb
    ux, uz = cb, -sb                                   # u = R·e_x, u_y = 0
    vx, vy, vz = sb * sg, cg, cb * sg                  # v = R·e_y
    nx, nz = -sb, -cb                                  # n = y × u, n_y = 0
    for i in range(6):
        for j in range(6):
            K[i, j] = 0.0
    k33_sum = 0.0
    a0 = 0.0; a1 = 0.0; a2 = 0.0; a3 = 0.0; a4 = 0.0; a5 = 0.0   # Σ k23·w2 (couples' partner)
    for limb in range(4):
        if limb < 2:
            sgn = -1.0 if limb == 0 else 1.0
            rax, ray, raz = sgn * l1 * vx, sgn * l1 * vy, sgn * l1 * vz          # A − p
            rbx, rby, rbz = -px, sgn * l2, -z                                    # B − p
            dx, dy, dz = rax - rbx, ray - rby, raz - rbz
            L = np.sqrt(dx * dx + dy * dy + dz * dz)
            iL = 1.0 / L
            sx, sy, sz = dx * iL, dy * iL, dz * iL
            # y1 = z1 × x1 with z1 = s, x1 = u (paper Eq. 7).
            bx, bz = sy * uz, -sy * ux                                          # (y1)_y unused: n_y = 0
            w2 = (ux, 0.0, uz, rby * uz, rbz * ux - rbx * uz, -rby * ux)        # force along u at B
        else:
            sgn = -1.0 if limb == 2 else 1.0
            rax, ray, raz = sgn * l3 * ux, 0.0, sgn * l3 * uz
            span = px + rax - sgn * l4
            margin = l * l - span * span
            if margin < -tol:
                return 1
            if margin <= tol:
                return 2
            root = np.sqrt(margin)
            rbx, rby, rbz = sgn * l4 - px, 0.0, raz - root                      # slider below A
            L, iL = l, il
            sx, sy, sz = span * il, 0.0, root * il
            # x3 = y3 × z3 with y3 = y (paper Eq. 13).
            bx, bz = sz, -sx
            w2 = (0.0, 1.0, 0.0, -raz, 0.0, rax)                                 # force along y at A
        w1 = (sx, sy, sz, rby * sz - rbz * sy, rbz * sx - rbx * sz, rbx * sy - rby * sx)
        nb = nx * bx + nz * bz
        ns = nx * sx + nz * sz
        # Paper Eqs. 11 / 16: C_L = [[c11, 0, 0], [0, c22, c23], [0, c23, c33]].
        c22 = L * iGAs + L * L * L * iEI / 3.0
        c23 = -nb * L * L * iEI / 2.0
        c33 = nb * nb * L * iEI + ns * ns * L * iGJ
        idet = 1.0 / (c22 * c33 - c23 * c23)
        k11, k22, k23, k33 = EA * iL, c33 * idet, -c23 * idet, c22 * idet   # 1/c11 with c11 = L/EA
        for i in range(6):
            f1, f2 = k11 * w1[i], k22 * w2[i]
            for j in range(i, 6):
                K[i, j] += f1 * w1[j] + f2 * w2[j]
        a0 += k23 * w2[0]; a1 += k23 * w2[1]; a2 += k23 * w2[2]
        a3 += k23 * w2[3]; a4 += k23 * w2[4]; a5 += k23 * w2[5]
        k33_sum += k33
    # Couple terms: k23·(w2·w3ᵀ + w3·w2ᵀ) + k33·w3·w3ᵀ with w3 = (0; n).
    a = (a0, a1, a2, a3, a4, a5)
    n6 = (0.0, 0.0, 0.0, nx, 0.0, nz)
    for i in range(6):
        for j in range(i, 6):
            K[i, j] += a[i] * n6[j] + n6[i] * a[j] + k33_sum * n6[i] * n6[j]
    for i in range(6):
        for j in range(i):
            K[i, j] = K[j, i]
    return 0


@njit(cache=True, error_model="numpy")
def _cholesky(K, Lc, idiag):
    """Lower Cholesky factor of the symmetric 6×6 K into Lc, 1/diag(Lc) into idiag;
    False if K is not positive definite."""
    for j in range(6):
        d = K[j, j]
        for k in range(j):
            d -= Lc[j, k] * Lc[j, k]
        if not d > 0.0:
            return False
        Lc[j, j] = np.sqrt(d)
        idiag[j] = 1.0 / Lc[j, j]
        for i in range(j + 1, 6):
            v = K[i, j]
            for k in range(j):
                v -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = v * idiag[j]
        for i in range(j):
            Lc[i, j] = 0.0
    return True


@njit(cache=True, error_model="numpy")
def _kappa_kernel(z, beta, gamma, w, prm, kappa, D, status, want_D):
    K = np.empty((6, 6))
    Lc = np.empty((6, 6))
    y = np.empty(6)
    idiag = np.empty(6)
    n = z.shape[0]
    multi = w.shape[0] > 1
    for k in range(n):
        wk = w[k] if multi else w[0]
        code = _stiffness_one(z[k], beta[k], gamma[k], prm, K)
        if code == 0 and not _cholesky(K, Lc, idiag):
            code = 2
        status[k] = code
        if code != 0:
            kappa[k] = np.nan
            if want_D:
                for i in range(6):
                    D[k, i] = np.nan
            continue
        s = 0.0
        for i in range(6):
            v = wk[i]
            for j in range(i):
                v -= Lc[i, j] * y[j]
            y[i] = v * idiag[i]
            s += y[i] * y[i]
        kappa[k] = 1.0 / s
        if want_D:
            for i in range(5, -1, -1):
                v = y[i]
                for j in range(i + 1, 6):
                    v -= Lc[j, i] * D[k, j]
                D[k, i] = v * idiag[i]


@njit(cache=True, error_model="numpy")
def _stiffness_kernel(z, beta, gamma, prm, out, status):
    for k in range(z.shape[0]):
        status[k] = _stiffness_one(z[k], beta[k], gamma[k], prm, out[k])
        if status[k] != 0:
            for i in range(6):
                for j in range(6):
                    out[k, i, j] = np.nan


def _params(design: Design) -> np.ndarray:
    return np.array([design.l1, design.l2, design.l3, design.l4, design.l,
                     design.E * design.area, design.G * design.k_shear * design.area,
                     design.E * design.inertia, design.G * design.polar_inertia,
                     SINGULAR_MARGIN * design.l**2])


def _flat_poses(z, beta, gamma, extra=()):
    z, beta, gamma = check_pose_arrays(z, beta, gamma)
    shape = np.broadcast_shapes(z.shape, *extra)
    flat = [np.ascontiguousarray(np.broadcast_to(v, shape)).ravel() for v in (z, beta, gamma)]
    return shape, flat


def kappa(design: Design, z, beta, gamma, wrench, with_deformation: bool = False):
    """κ (J⁻¹) over a batch of poses, with a status per pose (0 valid, 1 unreachable, 2 singular).

    Args:
        wrench: W_M at o, base axes (N, N·m), ``(6,)`` or ``(..., 6)`` broadcast with the poses.
        with_deformation: also return D_M ``(..., 6)`` (m, rad).

    Returns:
        ``(kappa, status)`` or ``(kappa, D, status)``; NaN where status ≠ 0.

    Raises:
        InputError: malformed poses or wrench, or a zero wrench.
    """
    w = check_wrench(wrench)
    if not np.any(w, axis=-1).all():
        from ...errors import InputError
        raise InputError("wrench = (0, 0, 0, 0, 0, 0): the stiffness index needs a non-zero load")
    shape, (z, b, g) = _flat_poses(z, beta, gamma, (w.shape[:-1],))
    w = np.ascontiguousarray(np.broadcast_to(w, shape + (6,)).reshape(-1, 6)) if w.ndim > 1 \
        else w.reshape(1, 6)
    n = z.size
    out_k, status = np.empty(n), np.empty(n, np.int8)
    D = np.empty((n, 6)) if with_deformation else np.empty((1, 6))
    _kappa_kernel(z, b, g, w, _params(design), out_k, D, status, with_deformation)
    if with_deformation:
        return out_k.reshape(shape), D.reshape(shape + (6,)), status.reshape(shape)
    return out_k.reshape(shape), status.reshape(shape)


def stiffness(design: Design, z, beta, gamma):
    """K_M ``(..., 6, 6)`` (SI) and status ``(...)`` over a batch of poses; NaN where status ≠ 0."""
    shape, (z, b, g) = _flat_poses(z, beta, gamma)
    out, status = np.empty((z.size, 6, 6)), np.empty(z.size, np.int8)
    _stiffness_kernel(z, b, g, _params(design), out, status)
    return out.reshape(shape + (6, 6)), status.reshape(shape)
