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

from ...core.spatial.screws import skew
from .design import Design, as_design
from .kinematics import Assembly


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
    design = as_design(design)
    A, B, origin = (np.asarray(v, float) for v in (A, B, origin))
    axis = A - B
    L = np.linalg.norm(axis, axis=-1)
    s = axis / L[..., None]
    r0 = origin - A
    shape = np.broadcast_shapes(s.shape, r0.shape)
    s, r0 = np.broadcast_to(s, shape), np.broadcast_to(r0, shape)
    L = np.broadcast_to(L, shape[:-1])
    E, G = design.E, design.G
    fa, fs = 1 / (E * design.area), 1 / (G * design.k_shear * design.area)     # axial, shear
    mb, mt = 1 / (E * design.inertia), 1 / (G * design.polar_inertia)          # bending, torsion
    outer = lambda a, b: a[..., :, None] * b[..., None, :]
    eye = np.eye(3)
    ss = outer(s, s)
    Lc = L[..., None, None]
    # Section moment m + r(v) × f with r(v) = (o − A) + v·s; the compliance of the moment is
    # Dm = mb·(I − ssᵀ) + mt·ssᵀ, and skew(r)ᵀ·Dm·skew(r) = mb·(|r|²I − r·rᵀ) + (mt − mb)·c·cᵀ
    # with c = s × r = s × (o − A) constant along the beam: integrate the powers of v.
    c = np.cross(s, r0)
    rs = np.einsum("...i,...i->...", r0, s)[..., None, None]
    int_r2 = Lc * np.einsum("...i,...i->...", r0, r0)[..., None, None] + Lc**2 * rs + Lc**3 / 3
    int_rr = Lc * outer(r0, r0) + Lc**2 / 2 * (outer(r0, s) + outer(s, r0)) + Lc**3 / 3 * ss
    Dm = mb * (eye - ss) + mt * ss
    C = np.empty(shape[:-1] + (6, 6))
    C[..., :3, :3] = (Lc * (fs * (eye - ss) + fa * ss) + mb * (int_r2 * eye - int_rr)
                      + (mt - mb) * Lc * outer(c, c))
    C[..., 3:, :3] = Dm @ skew(Lc[..., 0] * r0 + Lc[..., 0] ** 2 / 2 * s)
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

    In the basis of :func:`pmstiff.machines.upr_pru.screws.analytic_wrenches` (actuation force,
    constraint force, constraint couple). Limb frame: z along B→A; UPR x along
    the R axis u, y = z × x; PRU y along the R axis, x = y × z.
    """
    design = as_design(design)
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
