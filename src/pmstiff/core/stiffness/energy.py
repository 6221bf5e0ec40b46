"""K_M from the strain energy minimised over every closure-keeping motion, in compliance form.

Unknowns (one pose): passive joint velocities q̇ (no energy) and elastic coordinates θ (compliant
actuators' velocities, members' deflection twists, compliant joints' deflections) with block
compliance C (energy ½·θᵀ·C⁻¹·θ). With A_p, A_e the columns of [closure rows; platform rows]:

    A_p·q̇ + A_e·θ = [0; δ].

Wrenches W (m+6 rows) with Wᵀ·A_p = 0 remove the passive motions: Wᵀ·A_e·θ = W_eᵀ·δ, W_e the
platform rows of W. Redundant rows (combinations with Wᵀ·A_e = 0: the repeated 6D closures of a
lower-mobility machine) are dropped; with V the remaining independent constraints,
min ½·θᵀ·C⁻¹·θ s.t. V·θ = Φ·δ gives

    K_M = Φᵀ·(V·C·Vᵀ)⁻¹·Φ.

This is the KKT Schur complement solved without ever forming H = C⁻¹: a joint stiffness of 1e28
only adds a compliance of 1e-28 (the stiffness form, G = Nᵀ·H·N, loses every digit there).
Passive motions that move nothing (a rod spinning between two spherical joints) are simply
rank deficiency of A_p. A passive motion that moves the platform leaves K_M singular. Ranks are
decided on length-scaled (unit-free) matrices with relative tolerances.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RANK_RTOL = 1e-9          # relative: singular values of scaled Jacobians
RIGID_TOL = 1e-8          # absolute (orthonormal scaled bases): platform part of a redundant constraint


@dataclass(frozen=True)
class Reduced:
    """Per-pose pieces of the solution (``N`` poses).

    ``K_M`` ``(N, 6, 6)``; ``rigid`` ``(N,)`` True where a platform direction deforms nothing (K_M
    infinite there); the remaining fields rebuild the motions under a load (:meth:`motions`).
    """

    K_M: np.ndarray
    rigid: np.ndarray
    theta_map: np.ndarray     # (N, n_e, 6): θ = theta_map·δ
    qdot_map: np.ndarray      # (N, n_p, 6): q̇ = qdot_map·δ

    def motions(self, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q̇ ``(N, n_p)``, θ ``(N, n_e)``) for platform deformations ``D`` ``(N, 6)``."""
        return (np.einsum("nij,nj->ni", self.qdot_map, D), np.einsum("nij,nj->ni", self.theta_map, D))


def _svd_rank(s: np.ndarray, rtol: float) -> np.ndarray:
    top = s[:, :1] if s.shape[1] else np.zeros((len(s), 1))
    return s > rtol * np.where(top > 0, top, 1.0)


def _constraints(A_p, Ae, row_scale, p_scale):
    """The steps of :func:`reduce` up to its constraints: Ap's SVD (U, s, Vᵀ, range), the left null space Wn
    of Ap (range columns zeroed), the SVD U2, s2, V2ᵀ of Wnᵀ·Ae (``keep``: its independent rows), the
    platform rows We of Wn, and the platform parts of the redundant constraints (what the structure holds
    without deforming anything), all scaled."""
    N, rows, n_p = A_p.shape
    Ap = A_p * row_scale[None, :, None] * p_scale[None, None, :]
    if n_p:
        U, s, Vt = np.linalg.svd(Ap, full_matrices=True)
        rng = np.zeros((N, rows), bool)
        rng[:, :s.shape[1]] = _svd_rank(s, RANK_RTOL)
    else:
        U, s, Vt = np.broadcast_to(np.eye(rows), (N, rows, rows)), np.zeros((N, 0)), np.zeros((N, 0, 0))
        rng = np.zeros((N, rows), bool)
    Wn = U * (~rng)[:, None, :]                      # left null space of Ap, range columns zeroed
    Ms = np.swapaxes(Wn, -1, -2) @ Ae                # (N, rows, n_e), zero rows where padded
    # Only V's first min(rows, n_e) rows are used: the full V (n_e × n_e) is wasted work when n_e > rows.
    U2, s2, V2t = np.linalg.svd(Ms, full_matrices=Ms.shape[2] < rows)
    keep = _svd_rank(s2, RANK_RTOL)                  # (N, k2) independent constraints
    keep_u = np.zeros((N, rows), bool)
    keep_u[:, :s2.shape[1]] = keep
    We = Wn[:, -6:, :]                               # platform rows of the wrenches (scaled)
    return (U, s, Vt, rng), (Wn, U2, s2, V2t, keep), We, We @ (U2 * (~keep_u)[:, None, :])


def rigid_directions(A_p: np.ndarray, A_e: np.ndarray, row_scale: np.ndarray, p_scale: np.ndarray,
                     e_scale: np.ndarray) -> str:
    """The platform directions of one pose (``A_p``, ``A_e`` of :func:`reduce` for one configuration) that
    deform nothing, in words: the task axes the rigid part holds (``"z, rx, ry"``), or how many directions
    and that they lie along none of the axes."""
    Ae = A_e[None] * row_scale[None, :, None] * e_scale[None, None, :]
    held = _constraints(A_p[None], Ae, row_scale, p_scale)[3][0]
    U, s, _ = np.linalg.svd(held)
    B = U[:, :int((s > RIGID_TOL).sum())]            # the wrenches held rigidly, orthonormal (scaled)
    along = [a for k, a in enumerate(("x", "y", "z", "rx", "ry", "rz"))
             if np.linalg.norm(B.T[:, k]) > 1 - 1e-6]
    n, other = B.shape[1], B.shape[1] - len(along)
    if not other:
        return ", ".join(along)
    if along:
        return f"{', '.join(along)} and {other} other direction{'s' * (other > 1)}"
    return f"{n} direction{'s' * (n > 1)}, none along a base axis"


def reduce(A_p: np.ndarray, A_e: np.ndarray, C: np.ndarray, row_scale: np.ndarray,
           p_scale: np.ndarray, e_scale: np.ndarray) -> Reduced:
    """The compliance-form reduction of a batch.

    Args:
        A_p: ``(N, m + 6, n_p)`` passive columns of the closure rows then the platform rows.
        A_e: ``(N, m + 6, n_e)`` elastic columns.
        C: ``(N, n_e, n_e)`` compliance of the elastic coordinates (block diagonal).
        row_scale: ``(m + 6,)`` 1/length on linear rows, 1 on angular ones (the last 6: platform).
        p_scale, e_scale: ``(n_p,)``, ``(n_e,)`` coordinate scales (length for translations).
    """
    N, rows, n_p = A_p.shape
    Ae = A_e * row_scale[None, :, None] * e_scale[None, None, :]
    Cs = C / (e_scale[:, None] * e_scale[None, :])
    (U, s, Vt, rng), (Wn, U2, s2, V2t, keep), We, held = _constraints(A_p, Ae, row_scale, p_scale)
    k2 = s2.shape[1]
    # A redundant constraint with a platform part: the platform cannot move that way at all.
    rigid = np.abs(held).max((-1, -2)) > RIGID_TOL
    inv_s = np.where(keep, 1.0 / np.where(keep, s2, 1.0), 0.0)
    Phi = (np.swapaxes(U2[:, :, :k2], -1, -2) @ np.swapaxes(We, -1, -2)) * inv_s[:, :, None]   # (N, k2, 6)
    V = V2t[:, :k2, :] * keep[:, :, None]             # (N, k2, n_e) orthonormal rows (padded zeros)
    X = V @ Cs @ np.swapaxes(V, -1, -2)
    X = (X + np.swapaxes(X, -1, -2)) / 2
    r = X.shape[1]
    X[:, np.arange(r), np.arange(r)] += ~keep        # unit padding keeps X invertible
    Y = np.linalg.solve(X, Phi)                       # (N, r, 6)
    Rs = row_scale[-6:]
    K = Rs[:, None] * (np.swapaxes(Phi, -1, -2) @ Y) * Rs[None, :]
    K = (K + np.swapaxes(K, -1, -2)) / 2
    # Motions per unit platform deformation: θ_s = Cs·Vᵀ·X⁻¹·Φ·δ_s, q̇ from the passive rows.
    theta_s = Cs @ np.swapaxes(V, -1, -2) @ Y * Rs[None, None, :]            # (N, n_e, 6) per δ
    rhs = -(Ae @ theta_s)
    rhs[:, -6:, :] += np.diag(Rs)
    if n_p:
        k = s.shape[1]
        inv_p = np.where(rng[:, :k], 1.0 / np.where(rng[:, :k], s, 1.0), 0.0)
        qdot_s = np.swapaxes(Vt[:, :k, :], -1, -2) @ (inv_p[:, :, None] * (np.swapaxes(U[:, :, :k], -1, -2) @ rhs))
    else:
        qdot_s = np.zeros((N, 0, 6))
    return Reduced(K, rigid, theta_s * e_scale[None, :, None], qdot_s * p_scale[None, :, None])


def dense_blocks(blocks, N: int, n: int) -> np.ndarray:
    """``(N, n, n)`` block-diagonal matrix of ``[(first column, (N, k, k)), ...]``."""
    C = np.zeros((N, n, n))
    for c0, Cb in blocks:
        k = Cb.shape[-1]
        C[:, c0:c0 + k, c0:c0 + k] = Cb
    return C


GRAM_RTOL = 1e-6          # eigenvalue ratio of M·Mᵀ under which :func:`stiffness_only` leaves a pose to reduce


def stiffness_only(A_p: np.ndarray, A_e: np.ndarray, blocks, row_scale: np.ndarray,
                   p_scale: np.ndarray, e_scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """K_M of :func:`reduce` without the motions, by smaller factorisations where they apply.

    ``blocks``: the compliance's diagonal blocks ``[(first column, (N, k, k)), ...]``. Where the
    passive columns are well conditioned (a bound on their condition number below GRAM_RTOL^-½),
    the left null space W is the tail of a complete QR; where the constraints M = Wᵀ·A_e it leaves are
    well conditioned too (eigenvalues of M·Mᵀ within :data:`GRAM_RTOL`), K_M = W_e·(M·C·Mᵀ)⁻¹·W_eᵀ,
    the matrix :func:`reduce` gives in another basis (W_e: the platform rows of W).

    Returns:
        (K ``(N, 6, 6)``, done ``(N,)``): ``done`` False where :func:`reduce` must decide (idle
        motions, redundant or nearly dependent constraints); K is unset there.
    """
    N, rows, n_p = A_p.shape
    n_e = A_e.shape[2]
    K = np.empty((N, 6, 6))
    r0 = rows - n_p
    if n_p == 0 or r0 < 1 or n_e < r0:
        return K, np.zeros(N, bool)
    Ap = A_p * row_scale[None, :, None] * p_scale[None, None, :]
    Ae = A_e * row_scale[None, :, None] * e_scale[None, None, :]
    Q, Rq = np.linalg.qr(Ap, mode="complete")
    Wn = Q[:, :, n_p:]                                           # (N, rows, r0) left null space of Ap
    # Full column rank, conservatively (‖R‖_F·‖R⁻¹‖_F bounds cond₂(Ap) from above): a pose near
    # the rank tolerance of reduce is left to reduce, which decides it exactly.
    from .energy_rows import triangular_condition  # deferred: numba
    full = triangular_condition(np.ascontiguousarray(Rq[:, :n_p])) < GRAM_RTOL ** -0.5
    Ms = np.swapaxes(Wn, -1, -2) @ Ae
    ev = np.linalg.eigvalsh(Ms @ np.swapaxes(Ms, -1, -2))
    done = full & (ev[:, 0] > GRAM_RTOL * ev[:, -1])
    X = np.zeros((N, r0, r0))
    for c0, Cb in blocks:
        k = Cb.shape[-1]
        es = e_scale[c0:c0 + k]
        Mb = Ms[:, :, c0:c0 + k]
        X += Mb @ (Cb / (es[:, None] * es[None, :])) @ np.swapaxes(Mb, -1, -2)
    X = (X + np.swapaxes(X, -1, -2)) / 2
    X[~done] = np.eye(r0)
    We = Wn[:, -6:, :]
    Rs = row_scale[-6:]
    K = Rs[:, None] * (We @ np.linalg.solve(X, np.swapaxes(We, -1, -2))) * Rs[None, :]
    return (K + np.swapaxes(K, -1, -2)) / 2, done
