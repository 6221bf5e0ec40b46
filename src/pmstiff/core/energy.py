"""K_M from the strain energy, minimised over every closure-keeping motion (null-space form).

Unknowns x (one pose): joint velocities of the passive joints and of compliant actuators, and
the virtual deflections of members and compliant joints. Closure J_c·x = 0, platform twist
δ = J_e·x, energy ½·xᵀ·H·x with H zero on the passive joints. The platform compliance is

    C_M = B·G⁻¹·Bᵀ,   G = Nᵀ·H·N,   B = J_e·N,   N a basis of ker J_c,

the Schur complement of the KKT system of min ½xᵀHx s.t. J_c·x = 0, J_e·x = δ, without ever
inverting H (SPEC.md: the direct KKT inverse loses four digits because H spans 1e-9…1e9).

Zero-energy motions are the closure-keeping motions with no elastic component. Those that do not
move the platform (a rod spinning between two spherical joints) are removed; one that moves the
platform is a mobility of the locked machine: singular. Ranks are decided on a length-scaled,
hence unit-free, matrix. Poses are solved as batched stacks; a pose whose ranks differ from the
others simply has zero (padded) columns in its bases, with unit diagonal entries in G.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RANK_RTOL = 1e-9          # relative: singular values of the scaled closure Jacobian
ZERO_ENERGY_TOL = 1e-9    # absolute: on orthonormal bases, elastic part of a closure-keeping motion
MOVES_TOL = 1e-8          # absolute: scaled platform twist of a zero-energy motion


@dataclass(frozen=True)
class Reduced:
    """Per-pose pieces of the null-space solution (``N`` poses, ``n`` unknowns).

    ``C_M`` ``(N, 6, 6)``; ``basis`` ``(N, n, n)`` closure-keeping, energy-carrying motions in
    physical units (zero padded columns); ``G`` ``(N, n, n)`` their energy Hessian (unit padding);
    ``B`` ``(N, 6, n)`` their platform twists; ``mobile`` ``(N,)`` True where a zero-energy
    motion moves the platform.
    """

    C_M: np.ndarray
    basis: np.ndarray
    G: np.ndarray
    B: np.ndarray
    mobile: np.ndarray

    def motions(self, wrench: np.ndarray) -> np.ndarray:
        """``(N, n)`` unknowns x under wrenches ``(N, 6)`` at o: x = N·G⁻¹·Bᵀ·w."""
        y = np.linalg.solve(self.G, np.einsum("nki,nk->ni", self.B, wrench)[..., None])[..., 0]
        return np.einsum("nij,nj->ni", self.basis, y)


def _kernel(A: np.ndarray, rtol: float) -> np.ndarray:
    """``(N, n, n)`` orthonormal kernel bases of ``A`` ``(N, m, n)``, range columns zeroed."""
    N, m, n = A.shape
    if m == 0:
        return np.broadcast_to(np.eye(n), (N, n, n)).copy()
    _, s, Vt = np.linalg.svd(A, full_matrices=True)
    top = s[:, :1]
    keep = np.zeros((N, n), bool)
    keep[:, :s.shape[1]] = s > rtol * np.where(top > 0, top, 1.0)
    return np.swapaxes(Vt, -1, -2) * (~keep)[:, None, :]


def reduce(Jc: np.ndarray, Je: np.ndarray, H: np.ndarray, elastic: np.ndarray,
           col_scale: np.ndarray, row_scale: np.ndarray, length: float) -> Reduced:
    """The null-space reduction of a batch.

    Args:
        Jc: ``(N, m, n)`` closure rows (linear rows in m per unit of x, angular in rad).
        Je: ``(N, 6, n)`` platform twist at o, base axes.
        H: ``(N, n, n)`` energy Hessian (zero on passive joint velocities).
        elastic: ``(n,)`` True on the unknowns that carry energy.
        col_scale: ``(n,)`` unknowns' scale (length for translations, 1 for rotations).
        row_scale: ``(m,)`` 1/length on linear closure rows, 1 on angular ones.
        length: the machine's size (m).
    """
    N, m, n = Jc.shape
    Js = Jc * row_scale[None, :, None] * col_scale[None, None, :]
    K0 = _kernel(Js, RANK_RTOL)                              # closure-keeping motions, scaled units
    # Energy-free motions: no elastic component. Split them off the kernel.
    _, s2, Vt2 = np.linalg.svd(K0[:, elastic, :], full_matrices=True)
    carries = np.zeros((N, n), bool)
    carries[:, :s2.shape[1]] = s2 > ZERO_ENERGY_TOL
    V2 = np.swapaxes(Vt2, -1, -2)
    Z = K0 @ (V2 * (~carries)[:, None, :])                   # zero-energy motions (padded)
    Je_s = Je * np.array([1 / length] * 3 + [1.0] * 3)[None, :, None] * col_scale[None, None, :]
    mobile = np.abs(Je_s @ Z).max((-1, -2)) > MOVES_TOL if n else np.zeros(N, bool)
    basis = (K0 @ (V2 * carries[:, None, :])) * col_scale[None, :, None]   # physical units
    G = np.swapaxes(basis, -1, -2) @ H @ basis
    G = (G + np.swapaxes(G, -1, -2)) / 2
    pad = ~carries
    G[:, np.arange(n), np.arange(n)] += pad
    # Jacobi scaling: G spans the members' stiffness range; its unit-diagonal form solves better.
    d = np.sqrt(np.clip(np.einsum("nii->ni", G), 1e-300, None))
    Gs = G / (d[:, :, None] * d[:, None, :])
    B = Je @ basis
    Bs = B / d[:, None, :]
    X = np.linalg.solve(Gs, np.swapaxes(Bs, -1, -2))        # (N, n, 6)
    C = Bs @ X
    C = (C + np.swapaxes(C, -1, -2)) / 2
    return Reduced(C, basis, G, B, mobile)
