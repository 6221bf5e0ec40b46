"""Deflected shape of a limb link: a Timoshenko cantilever clamped at B, loaded at A.

The strain energy of :mod:`pmstiff.compliance` treats each link as a uniform beam
from B_i (base side, clamped) to A_i, loaded through A_i by the limb's share of
the platform load. This module gives the displacement field of that beam, for
drawing: with x the distance from B along s = (A − B)/L, a force F and a moment
M at A give the section moment m(x) = M + (L − x)·s × F and

    θ(x) = [x·M⊥ + (L·x − x²/2)·s × F] / EI + x·(M·s)·s / GJ      (rotation)
    u(x) = [x²/2·M⊥ × s + (L·x²/2 − x³/6)·F⊥] / EI                 (bending)
         + x·F⊥ / kGA + x·(F·s)·s / EA                              (shear, axial)

(⊥: the part normal to s). At x = L with M = 0 this is the textbook tip
deflection F·L³/3EI + F·L/kGA and end slope F·L²/2EI. The limb's share of the
load follows from the platform deformation D_M: f_L = C_L⁻¹·W_Lᵀ·D_M (its
magnitudes in the W_L basis) and the wrench at o is W_L·f_L (sum over limbs:
K_M·D_M = W_M, the external wrench).

All arrays are batch-first and broadcast; SI units (m, rad, N, N·m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import Design
from ...errors import InputError


@dataclass(frozen=True)
class BeamDeflection:
    """Displacement field of a cantilever at ``n`` stations from B to A.

    Attributes:
        x: ``(n,)`` fraction of the length from B (0) to A (1), dimensionless.
        points: ``(..., n, 3)`` undeformed centre line in O-xyz (m).
        u: ``(..., n, 3)`` displacement of the centre line, base axes (m).
        theta: ``(..., n, 3)`` small rotation of the sections, base axes (rad).
    """

    x: np.ndarray
    points: np.ndarray
    u: np.ndarray
    theta: np.ndarray

    def deflected(self, scale: float = 1.0) -> np.ndarray:
        """``(..., n, 3)`` centre line with the displacement magnified by ``scale`` (m)."""
        return self.points + scale * self.u


def _vectors(*arrays) -> list[np.ndarray]:
    out = []
    for a in arrays:
        v = np.asarray(a, dtype=float)
        if v.ndim == 0 or v.shape[-1] != 3 or not np.isfinite(v).all():
            raise InputError(f"vector {a!r}: expected finite array(s) of shape (..., 3)")
        out.append(v)
    try:
        return list(np.broadcast_arrays(*out))
    except ValueError:
        raise InputError(f"shapes {[v.shape for v in out]}: expected broadcastable (..., 3)") from None


def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)[..., None]


def cantilever(design: Design, B, A, force, moment, n: int = 30) -> BeamDeflection:
    """Timoshenko cantilever clamped at B, loaded at A (bending, shear, axial, torsion).

    Args:
        design: gives E, G, the shear coefficient and the circular section.
        B, A: ``(..., 3)`` clamped end and loaded end in O-xyz (m).
        force, moment: ``(..., 3)`` load applied at A, base axes (N, N·m).
        n: number of stations from B to A (>= 2).

    Returns:
        the :class:`BeamDeflection` at ``n`` equally spaced stations.

    Raises:
        InputError: malformed vectors, coincident B and A, or n < 2.
    """
    if int(n) != n or n < 2:
        raise InputError(f"n = {n!r}: expected an integer >= 2 stations")
    B, A, F, M = _vectors(B, A, force, moment)
    axis = A - B
    L = np.linalg.norm(axis, axis=-1)[..., None]
    if not (L > 0).all():
        raise InputError("beam end points B and A coincide: expected a link of length > 0")
    s = axis / L
    EI, GJ = design.E * design.inertia, design.G * design.polar_inertia
    EA, kGA = design.E * design.area, design.G * design.k_shear * design.area
    Fa, Ma = _dot(F, s) * s, _dot(M, s) * s
    Fp, Mp = F - Fa, M - Ma
    xi = np.linspace(0.0, 1.0, int(n))
    x = L[..., None, :] * xi[:, None]                                   # (..., n, 1) m
    Fp, Mp, Fa, Ma, s_, L_ = (v[..., None, :] for v in (Fp, Mp, Fa, Ma, s, L))
    sxF = np.cross(s_, Fp)
    theta = (x * Mp + (L_ * x - x**2 / 2) * sxF) / EI + x * Ma / GJ
    u = ((x**2 / 2) * np.cross(Mp, s_) + (L_ * x**2 / 2 - x**3 / 6) * Fp) / EI \
        + x * Fp / kGA + x * Fa / EA
    points = B[..., None, :] + x * s_
    return BeamDeflection(x=xi, points=points, u=u, theta=theta)


def limb_wrenches(W_L, C_L, D_M) -> np.ndarray:
    """Each limb's share of the platform load at o: W_L·C_L⁻¹·W_Lᵀ·D_M, ``(..., 4, 6)``.

    Args:
        W_L: ``(..., 4, 6, 3)`` limb wrench bases; C_L: ``(..., 4, 3, 3)`` their
            compliances; D_M: ``(..., 6)`` platform deformation (m, rad).

    Returns:
        ``(..., 4, 6)`` wrenches (N, N·m) at o, base axes; they sum to K_M·D_M.

    Raises:
        InputError: shapes that do not fit.
    """
    W, C, D = (np.asarray(v, float) for v in (W_L, C_L, D_M))
    if W.shape[-3:] != (4, 6, 3) or C.shape[-3:] != (4, 3, 3) or D.shape[-1:] != (6,):
        raise InputError(f"shapes W_L {W.shape}, C_L {C.shape}, D_M {D.shape}: expected "
                         "(..., 4, 6, 3), (..., 4, 3, 3), (..., 6)")
    f_L = np.linalg.solve(C, np.einsum("...lij,...i->...lj", W, D)[..., None])[..., 0]
    return np.einsum("...lij,...lj->...li", W, f_L)


def wrench_at(wrench, origin, point) -> tuple[np.ndarray, np.ndarray]:
    """Move a wrench (f; m) given at ``origin`` to ``point``: (f, m + (origin − point) × f).

    Args:
        wrench: ``(..., 6)`` (N, N·m); origin, point: ``(..., 3)`` (m).

    Returns:
        (force, moment) at ``point``, each ``(..., 3)`` (N, N·m).
    """
    w = np.asarray(wrench, float)
    f = w[..., :3]
    return f, w[..., 3:] + np.cross(np.asarray(origin, float) - np.asarray(point, float), f)


def limb_centre_lines(design: Design, A, B, o, W_L, C_L, D_M, scale: float = 1.0,
                      n: int = 30) -> tuple[np.ndarray, BeamDeflection]:
    """Deflected centre lines B→A of the four limbs under their own wrench.

    Args:
        A, B: ``(4, 3)`` link ends (m); o: ``(3,)`` platform centre (m).
        W_L, C_L, D_M: as :func:`limb_wrenches`. scale: magnification (1).

    Returns:
        (lines, deflection): ``(4, n, 3)`` points B + x·s + scale·u(x) (m) and the field.

    Raises:
        InputError: as :func:`cantilever` and :func:`limb_wrenches`.
    """
    w = limb_wrenches(W_L, C_L, D_M)
    f, m = wrench_at(w, o, A)
    field = cantilever(design, B, A, f, m, n)
    return field.deflected(scale), field
