"""Deflected shape of a limb link: a Timoshenko cantilever clamped at B, loaded at A.

The strain energy of :mod:`pmstiff.machines.upr_pru.compliance` treats each link as a uniform beam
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

:func:`deformed_shape` puts it together for drawing one pose: each limb's passive joint
motions dq from D_M = J·dq + (its beam's tip deflection twist at o), and every point of the
mechanism at X + scale·u(X), so that the limbs meet the deformed platform exactly.

All arrays are batch-first and broadcast; SI units (m, rad, N, N·m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.elastic import skew
from ...errors import InputError, PmStiffError
from .design import Design
from .kinematics import JOINTS, LIMBS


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


_RESIDUAL_TOL = 1e-9     # relative residual of D_M − t_k = J_k·dq_k accepted (round-off level)


@dataclass(frozen=True)
class DeformedShape:
    """The elastically deformed mechanism at one pose, magnified by ``scale`` for drawing.

    Each limb's platform twist is D_M = J_k·dq_k + t_k (first order): J_k its four joint twists
    at o (Pinocchio), dq_k its joint motions, t_k its beam's tip deflection twist carried to o.
    Every drawn point is X + scale·u(X), u the first-order displacement field, as a finite-element
    post-processor draws a deformed shape: on a rigid body with twist (v, ω) at o,
    u = v + ω × (X − o); on a beam, the motion of its clamp (the body before the joint at A)
    plus the cantilever field of :func:`cantilever`. The joints at A turn about A, so the beam's
    tip and the platform's joint A_i move alike: limbs and platform meet exactly (to round-off)
    at any magnification, and every part is magnified by the same ``scale``. The price of a
    first-order picture: a body turned by scale·|ω| is drawn stretched by √(1 + (scale·|ω|)²).

    Attributes:
        scale: the magnification (dimensionless).
        dq: ``(4, 4)`` joint motions per limb, URDF order (rad | m), not magnified.
        residual: ``(4,)`` relative residual |J·dq − (D_M − t)| / |D_M| (rotations × the
            mechanism's size), round-off level.
        beam_twist: ``(4, 6)`` the beams' tip deflection twists t_k at o, base axes (m, rad).
        body_twist: ``(njoints, 6)`` twist at o of each Pinocchio joint body (m, rad), not
            magnified; the platform's is D_M, the base's 0.
        platform: ``(4, 4)`` affine map of the platform's points, X ↦ X + scale·(δ + δθ × (X − o)).
        B, A: ``(4, 3)`` the moved beam ends (m).
        centre_lines: ``(4, n, 3)`` drawn beam centre lines from the moved B to the moved A (m).
        deflection: ``(4,)`` magnified displacement of each A_i, scale·|δ + δθ × (A_i − o)| (m).
        origin: ``(3,)`` o, where the twists are given (m).
    """

    scale: float
    dq: np.ndarray
    residual: np.ndarray
    beam_twist: np.ndarray
    body_twist: np.ndarray
    platform: np.ndarray
    B: np.ndarray
    A: np.ndarray
    centre_lines: np.ndarray
    deflection: np.ndarray
    origin: np.ndarray

    def moved(self, points, joint: int) -> np.ndarray:
        """Drawn position X + scale·(v + ω × (X − o)) of ``(..., 3)`` points (m) on joint body ``joint``."""
        X = np.asarray(points, float)
        t = self.scale * self.body_twist[joint]
        return X + t[:3] + np.cross(t[3:], X - self.origin)


def deformed_shape(manip, z: float, beta: float, gamma: float, D_M, W_L, C_L, scale: float = 1.0,
                   n: int = 30) -> DeformedShape:
    """Passive joint motions and the drawn (magnified, first-order) deformed mechanism at one pose.

    Args:
        manip: a :class:`~pmstiff.machines.upr_pru.model.Manipulator`.
        z, beta, gamma: the pose (m, rad, rad).
        D_M: ``(6,)`` platform deformation at o, base axes (m, rad), from the stiffness solution.
        W_L, C_L: ``(4, 6, 3)``, ``(4, 3, 3)`` the pose's limb wrench bases and compliances.
        scale: magnification of every displacement (>= 0). n: stations per beam (>= 2).

    Returns:
        the :class:`DeformedShape`.

    Raises:
        InputError: bad shapes, a negative scale, or a scale so large that the drawn
            coordinates are not finite. PmStiffError: the joint motions do not reproduce D_M
            (residual above round-off: W_L, C_L or D_M do not belong to this pose).
    """
    D = np.asarray(D_M, float)
    if D.shape != (6,) or not np.isfinite(D).all():
        raise InputError(f"D_M of shape {D.shape}: expected a finite (6,) deformation (m, rad)")
    if not (isinstance(scale, (int, float, np.floating, np.integer)) and np.isfinite(scale) and scale >= 0):
        raise InputError(f"scale = {scale!r}: expected a finite number >= 0")
    model, scale = manip.model, float(scale)
    J = manip.limb_jacobians(z, beta, gamma)                        # (4, 6, 4) twists at o
    A, B, o = manip.link_endpoints(z, beta, gamma)
    w = limb_wrenches(W_L, C_L, D)
    f, m = wrench_at(w, o, A)
    field = cantilever(manip.design, B, A, f, m, n)
    theta_L = field.theta[:, -1]
    t = np.concatenate([field.u[:, -1] + np.cross(theta_L, o - A), theta_L], axis=-1)
    # Passive motions: W_kᵀ·(D_M − C_beam·W_k·f_k) = W_kᵀ·D_M − C_L·f_k = 0, so D_M − t_k is
    # reciprocal to the limb's wrenches, i.e. a motion of its passive joints (the screw model
    # behind paper Eq. 21); the locked actuator's dq comes out ~0. Rotations weighted by the size.
    size = float(np.ptp(np.vstack([A, B]), axis=0).max())
    S = np.r_[np.ones(3), np.full(3, size)]
    dq, residual = np.empty((4, 4)), np.empty(4)
    for k in range(4):
        rhs = D - t[k]
        dq[k] = np.linalg.lstsq(S[:, None] * J[k], S * rhs, rcond=None)[0]
        residual[k] = np.linalg.norm(S * (J[k] @ dq[k] - rhs)) / max(np.linalg.norm(S * D), 1e-300)
    if not (residual <= _RESIDUAL_TOL).all():
        raise PmStiffError(f"limb joint motions leave a residual {residual.max():.3g} of D_M "
                           f"(expected <= {_RESIDUAL_TOL:g}): W_L, C_L and D_M do not belong to this pose")
    frames = manip.closures["flexible_links"]
    twist = np.zeros((model.njoints, 6))
    lines = np.empty((4, n, 3))
    with np.errstate(all="ignore"):                                 # overflow is checked below
        for k, limb in enumerate(LIMBS):
            ids = [int(model.getJointId(f"{limb}_{j}")) for j in JOINTS[limb]]
            fA = model.frames[int(model.getFrameId(frames[limb]["to"]))]
            first = ids.index(int(fA.parentJoint))                  # the first joint at A
            for i, j in enumerate(ids):                             # the beam sits before A
                twist[j] = J[k][:, :i + 1] @ dq[k, :i + 1] + (t[k] if i >= first else 0.0)
            clamp = scale * twist[ids[first - 1]]
            X = field.points[k]
            lines[k] = X + clamp[:3] + np.cross(clamp[3:], X - o) + scale * field.u[k]
        sD = scale * D
        P = np.eye(4)                                               # X ↦ X + sδ + sδθ × (X − o)
        P[:3, :3] += skew(sD[3:])
        P[:3, 3] = sD[:3] - skew(sD[3:]) @ o
        deflection = np.linalg.norm(sD[:3] + np.cross(sD[3:], A - o), axis=-1)
        drawn = (lines, P, deflection, scale * twist)
    if not all(np.isfinite(v).all() for v in drawn):
        raise InputError(f"scale = {scale:g}: the magnified deformation is not finite; expected a "
                         "smaller magnification")
    return DeformedShape(scale=scale, dq=dq, residual=residual, beam_twist=t, body_twist=twist,
                         platform=P, B=lines[:, 0].copy(), A=lines[:, -1].copy(), centre_lines=lines,
                         deflection=deflection, origin=o)
