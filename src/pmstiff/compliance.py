"""Limb compliance from beam strain energy (paper Sections 3.1–3.2).

Each limb link is one uniform Timoshenko beam from B (base side, clamped for
the energy) to A (platform side), loaded through A by a wrench given at o.
Its 6×6 compliance ``C_beam`` is the Hessian of the strain energy (axial, two
shears, two bendings, torsion); the limb compliance in any basis W of the limb's
wrench space is C_L = Wᵀ·C_beam·W. Eqs. 11 and 16 are the paper's closed forms
of the same matrix for its own basis; both are here and are tested equal.
"""

from __future__ import annotations

import numpy as np

from .design import Design
from .kinematics import Assembly


def _skew(v: np.ndarray) -> np.ndarray:
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def beam_compliance(design: Design, A, B, origin) -> np.ndarray:
    """6×6 compliance of a uniform beam B→A for a wrench at ``origin`` (base axes).

    The section at distance v from A carries the wrench moved from ``origin`` to
    A − v·s (internal forces from the A-end side); integrating the energy density
    f_a²/2EA + |f_⊥|²/2GkA + |m_⊥|²/2EI + m_t²/2GJ over v ∈ [0, |AB|] gives
    U = ½ wᵀ·C_beam·w in closed form (the integrand is quadratic in v).

    Args:
        A, B, origin: ``(..., 3)`` points (m), broadcastable.

    Returns:
        ``(..., 6, 6)`` symmetric, in m/N, 1/N, rad/(N·m) blocks.
    """
    A, B, origin = (np.asarray(v, float) for v in (A, B, origin))
    axis = A - B
    L = np.linalg.norm(axis, axis=-1)
    s = axis / L[..., None]
    ss = s[..., :, None] * s[..., None, :]
    eye = np.eye(3)
    E, G = design.E, design.G
    Df = (eye - ss) / (G * design.k_shear * design.area) + ss / (E * design.area)
    Dm = (eye - ss) / (E * design.inertia) + ss / (G * design.polar_inertia)
    # Moment at A − v·s of the wrench at o: m + S(v)·f, S(v) = skew(o − A) + v·skew(s).
    S0, S1 = _skew(origin - A), _skew(s)
    Lc = L[..., None, None]
    S0t, S1t = np.swapaxes(S0, -1, -2), np.swapaxes(S1, -1, -2)
    int_S = Lc * S0 + Lc**2 / 2 * S1
    int_StDmS = (Lc * S0t @ Dm @ S0 + Lc**2 / 2 * (S0t @ Dm @ S1 + S1t @ Dm @ S0)
                 + Lc**3 / 3 * S1t @ Dm @ S1)
    C = np.empty(L.shape + (6, 6))
    top = Lc * Df + int_StDmS
    C[..., :3, :3] = (top + np.swapaxes(top, -1, -2)) / 2
    C[..., 3:, :3] = Dm @ int_S
    C[..., :3, 3:] = np.swapaxes(C[..., 3:, :3], -1, -2)
    C[..., 3:, 3:] = Lc * Dm
    return C


def limb_beam_compliance(design: Design, asm: Assembly) -> np.ndarray:
    """``C_beam`` of the four limb links at o, shape ``(..., 4, 6, 6)``."""
    return beam_compliance(design, asm.A, asm.B, asm.p[..., None, :])


def limb_compliance(C_beam, W) -> np.ndarray:
    """C_L = Wᵀ·C_beam·W for any basis W of a limb's wrench space, ``(..., 3, 3)``."""
    W = np.asarray(W, float)
    return np.swapaxes(W, -1, -2) @ C_beam @ W


def paper_limb_compliance(design: Design, asm: Assembly) -> np.ndarray:
    """Closed forms of paper Eq. 11 (UPR) and Eq. 16 (PRU), shape ``(..., 4, 3, 3)``.

    In the basis of :func:`pmstiff.screws.analytic_wrenches` (actuation force,
    constraint force, constraint couple). Limb frame: z along B→A; UPR x along
    the R axis u, y = z × x; PRU y along the R axis, x = y × z.
    """
    E, G = design.E, design.G
    EA, GAs = E * design.area, G * design.k_shear * design.area
    EI, GJ = E * design.inertia, G * design.polar_inertia
    L = asm.link_length
    zl = (asm.A - asm.B) / L[..., None]
    u = asm.R[..., None, :, 0]
    n = np.cross(np.array([0.0, 1.0, 0.0]), u)
    y_axis = np.broadcast_to(np.array([0.0, 1.0, 0.0]), zl.shape)
    # The beam's bending axis that carries the constraint force's moment.
    bend = np.concatenate([np.cross(zl[..., :2, :], u[..., :2, :] * np.ones_like(zl[..., :2, :])),
                           np.cross(y_axis[..., 2:, :], zl[..., 2:, :])], -2)
    n_b = np.einsum("...i,...i->...", n * np.ones_like(zl), bend)
    n_z = np.einsum("...i,...i->...", n * np.ones_like(zl), zl)
    C = np.zeros(L.shape + (3, 3))
    C[..., 0, 0] = L / EA
    C[..., 1, 1] = L / GAs + L**3 / (3 * EI)
    C[..., 1, 2] = C[..., 2, 1] = -n_b * L**2 / (2 * EI)
    C[..., 2, 2] = n_b**2 * L / EI + n_z**2 * L / GJ
    return C
