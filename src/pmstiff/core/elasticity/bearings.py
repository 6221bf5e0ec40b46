"""6×6 joint stiffness from the stiffness of the bearings that carry the joint.

A joint's child body is held on its parent by rolling elements: a revolute joint by two
(angular-contact) bearings on its axis, a universal joint by the four needle bearings of its
cross, a prismatic joint by the carriages of a linear guide. Each bearing is a point spring
(radial k_r, axial k_a; no moment stiffness of its own); the joint's stiffness is their sum
for a small rigid twist (v; ω) of the child at the joint origin, the point at p moving
u = v + ω × p:

    K = Σ_i [[K_i, −K_i·[p_i]×], [[p_i]×ᵀ·K_i, [p_i]×ᵀ·K_i·[p_i]×]]

For a revolute joint with bearings at c₁, c₂ along its unit axis n (spacing s = c₂ − c₁):
axial Σk_a (2k_a for a preloaded pair, k_a when one bearing takes each direction), radial
2k_r, tilting k_r·(c₁² + c₂²) about every radial axis (k_r·s²/2 when the origin is midway),
and the coupling −k_r·(c₁ + c₂)·[n]× (zero when it is midway).

Results are in the joint's frame, linear part first: N/m, N/rad, N·m/rad. The joint's own
motion is free: its stiffness is zero there. docs/format.md 3.4 writes such a joint as its
constrained values with the free axis ``.inf`` (rigid virtual axis: the joint's own motion
takes it); :meth:`JointStiffness.yaml_value` does that, or writes a 6×6 matrix with a finite
stand-in on the free twists when the axes are not the frame's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ..spatial.screws import skew

ARRANGEMENTS = ("preloaded", "single")


@dataclass(frozen=True)
class BearingPair:
    """Two bearings on one axis carrying a revolute joint (or one arm pair of a U cross).

    Attributes:
        k_radial: radial stiffness of one bearing (N/m).
        k_axial: axial stiffness of one bearing (N/m).
        spacing: distance s between the two bearings' load centres along the axis (m).
        arrangement: ``"preloaded"`` (a preloaded pair: both bearings carry axial load, 2k_a)
            or ``"single"`` (one bearing per direction, as a non-preloaded pair or a cross's
            thrust faces: k_a).
        offset: position of the pair's midpoint along the axis from the joint origin (m).

    Raises:
        InputError: a stiffness or the spacing is not positive, or the arrangement is unknown.
    """

    k_radial: float
    k_axial: float
    spacing: float
    arrangement: str = "preloaded"
    offset: float = 0.0

    def __post_init__(self) -> None:
        for name in ("k_radial", "k_axial", "spacing"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                unit = "m" if name == "spacing" else "N/m"
                raise InputError(f"BearingPair {name} = {v!r}: expected a finite number > 0 ({unit})")
        if self.arrangement not in ARRANGEMENTS:
            raise InputError(f"BearingPair arrangement = {self.arrangement!r}: expected one of "
                             f"{ARRANGEMENTS}")
        if not isinstance(self.offset, (int, float)) or not math.isfinite(self.offset):
            raise InputError(f"BearingPair offset = {self.offset!r}: expected a finite number (m)")

    @property
    def positions(self) -> tuple[float, float]:
        """Bearing positions c₁, c₂ along the axis from the joint origin (m)."""
        return (self.offset - self.spacing / 2, self.offset + self.spacing / 2)

    @property
    def axial(self) -> float:
        """Axial stiffness of the pair (N/m): 2k_a preloaded, k_a single."""
        return 2 * self.k_axial if self.arrangement == "preloaded" else self.k_axial


@dataclass(frozen=True)
class JointStiffness:
    """A joint's 6×6 bearing stiffness in its frame, linear part first.

    Attributes:
        K: ``(6, 6)`` symmetric positive semi-definite, zero on the free twists (N/m, N/rad,
            N·m/rad).
        free: ``(6, k)`` orthonormal unit twists of the joint's own motion in that frame.
    """

    K: np.ndarray
    free: np.ndarray

    def matrix(self, stand_in: float | None = None) -> np.ndarray:
        """``(6, 6)`` positive definite: K plus ``stand_in``·t·tᵀ on each free twist t.

        The stand-in does not change K_M (the joint's own motion takes that deflection at no
        energy); default: the largest rotational diagonal term of K.
        """
        if stand_in is None:
            stand_in = float(np.max(np.diag(self.K)[3:]))
        return self.K + stand_in * self.free @ self.free.T

    def yaml_value(self) -> list:
        """The value of ``stiffness:`` in a description (docs/format.md 3.4).

        A list of 6 (``inf`` on the free axes) when K is diagonal and the free twists are
        frame axes; otherwise the 6×6 :meth:`matrix` as nested lists.
        """
        diag = np.diag(self.K)
        off = self.K - np.diag(diag)
        axes = [int(np.argmax(np.abs(t))) for t in self.free.T]
        aligned = all(abs(abs(t[a]) - 1) < 1e-12 for t, a in zip(self.free.T, axes))
        if aligned and np.max(np.abs(off)) <= 1e-12 * np.max(diag):
            out = [float(v) for v in diag]
            for a in axes:
                out[a] = math.inf
            return out
        return [[float(v) for v in row] for row in self.matrix()]


def _unit(name: str, v) -> np.ndarray:
    a = np.asarray(v, float)
    if a.shape != (3,) or not np.isfinite(a).all() or np.linalg.norm(a) < 1e-12:
        raise InputError(f"{name} = {v!r}: expected a non-zero 3-vector")
    return a / np.linalg.norm(a)


def point_spring_stiffness(points, stiffness) -> np.ndarray:
    """Stiffness of a rigid body on translational point springs, at the origin (6, 6).

    Args:
        points: ``(n, 3)`` spring attachment points (m) in the frame of the result.
        stiffness: ``(n, 3, 3)`` symmetric positive semi-definite spring matrices (N/m).

    Returns:
        ``(6, 6)`` for twists (v; ω) at the origin, linear part first.

    Raises:
        InputError: shapes do not match or values are not finite.
    """
    P = np.asarray(points, float)
    S = np.asarray(stiffness, float)
    if P.ndim != 2 or P.shape[1] != 3 or S.shape != (P.shape[0], 3, 3) \
            or not (np.isfinite(P).all() and np.isfinite(S).all()):
        raise InputError(f"points {P.shape} and stiffness {S.shape}: expected finite (n, 3) "
                         "and (n, 3, 3)")
    K = np.zeros((6, 6))
    for p, k in zip(P, S):
        # u = v + ω × p = [I, −[p]×]·(v; ω): K += Aᵀ·k·A.
        A = np.hstack([np.eye(3), -skew(p)])
        K += A.T @ k @ A
    return (K + K.T) / 2


def revolute_joint_stiffness(pair: BearingPair, axis=(0.0, 0.0, 1.0)) -> JointStiffness:
    """A revolute joint on two bearings: the closed form of the module docstring.

    Args:
        pair: the two bearings.
        axis: the joint axis in the joint frame (normalised).

    Returns:
        :class:`JointStiffness` with one free twist, the rotation about ``axis``.

    Raises:
        InputError: the axis is not a non-zero 3-vector.
    """
    n = _unit("axis", axis)
    c1, c2 = pair.positions
    radial = np.eye(3) - np.outer(n, n)
    K = np.zeros((6, 6))
    K[:3, :3] = 2 * pair.k_radial * radial + pair.axial * np.outer(n, n)
    K[:3, 3:] = -pair.k_radial * (c1 + c2) * skew(n)
    K[3:, :3] = K[:3, 3:].T
    K[3:, 3:] = pair.k_radial * (c1**2 + c2**2) * radial
    return JointStiffness(K=K, free=np.concatenate([np.zeros(3), n])[:, None])


def universal_joint_stiffness(first: BearingPair, second: BearingPair,
                              axis1=(1.0, 0.0, 0.0), axis2=(0.0, 1.0, 0.0)) -> JointStiffness:
    """A universal joint: the cross on ``first`` (parent side), the child on ``second``.

    The two bearing sets are springs in series through the cross. Their sum of compliances
    is taken on the wrenches the joint transmits (reciprocal to its two free rotations: the
    three forces and the couple about n = a₁ × a₂), where each set's compliance is its
    stiffness' pseudo-inverse: K = W·(Wᵀ·(K₁⁺ + K₂⁺)·W)⁻¹·Wᵀ.

    Args:
        first, second: the bearing pairs of the cross's two arms.
        axis1, axis2: the two axes in the frame of the result (orthogonal). For a joint frame
            that turns with the second revolute, axis1 moves with that angle: give it at the
            configuration of interest.

    Returns:
        :class:`JointStiffness` with two free twists, the rotations about the two axes.

    Raises:
        InputError: an axis is zero or the axes are not orthogonal.
    """
    a1, a2 = _unit("axis1", axis1), _unit("axis2", axis2)
    if abs(a1 @ a2) > 1e-9:
        raise InputError(f"axis1 = {axis1!r}, axis2 = {axis2!r}: expected orthogonal cross axes "
                         f"(cos = {float(a1 @ a2):.3g})")
    K1 = revolute_joint_stiffness(first, a1).K
    K2 = revolute_joint_stiffness(second, a2).K
    free = np.zeros((6, 2))
    free[3:, 0], free[3:, 1] = a1, a2
    n = np.cross(a1, a2)
    W = np.zeros((6, 4))
    W[:3, :3] = np.eye(3)
    W[3:, 3] = n
    C = W.T @ (np.linalg.pinv(K1, hermitian=True) + np.linalg.pinv(K2, hermitian=True)) @ W
    K = W @ np.linalg.solve(C, W.T)
    return JointStiffness(K=(K + K.T) / 2, free=free)


def linear_guide_stiffness(carriages, axis=(0.0, 0.0, 1.0), normal=(1.0, 0.0, 0.0),
                           k_normal: float = 5e8, k_lateral: float | None = None) -> JointStiffness:
    """A prismatic joint on the carriages of a linear guide (rails along ``axis``).

    Each carriage is a point spring: ``k_normal`` along ``normal`` (the catalogue's radial,
    or down/up, stiffness), ``k_lateral`` along axis × normal, free along the rail. A
    carriage's own moment stiffness is ignored: with two or more carriages the moments come
    from their spacing.

    Args:
        carriages: ``(n, 3)`` carriage centres in the joint frame (m), n ≥ 2 and not all on
            one line parallel to the rail.
        axis: the rail direction. normal: the carriages' normal direction (made orthogonal).
        k_normal, k_lateral: per carriage (N/m); ``k_lateral`` defaults to ``k_normal``.

    Returns:
        :class:`JointStiffness` with one free twist, the translation along ``axis``.

    Raises:
        InputError: bad vectors, fewer than two carriages, or a stiffness not positive.
    """
    t = _unit("axis", axis)
    nrm = _unit("normal", normal)
    nrm = nrm - (nrm @ t) * t
    if np.linalg.norm(nrm) < 1e-9:
        raise InputError(f"normal = {normal!r}: expected a direction not along axis = {axis!r}")
    nrm /= np.linalg.norm(nrm)
    lat = np.cross(t, nrm)
    kl = k_normal if k_lateral is None else k_lateral
    for name, v in (("k_normal", k_normal), ("k_lateral", kl)):
        if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise InputError(f"{name} = {v!r}: expected a finite number > 0 (N/m)")
    P = np.asarray(carriages, float)
    if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 2 or not np.isfinite(P).all():
        raise InputError(f"carriages of shape {P.shape}: expected (n, 3) with n >= 2")
    k3 = k_normal * np.outer(nrm, nrm) + kl * np.outer(lat, lat)
    K = point_spring_stiffness(P, np.broadcast_to(k3, (len(P), 3, 3)))
    free = np.concatenate([t, np.zeros(3)])[:, None]
    # Every twist but the rail translation must be resisted.
    if np.linalg.matrix_rank(K, tol=1e-9 * np.max(np.abs(K))) < 5:
        raise InputError("carriages on one line along the rail cannot resist rotation about it: "
                         f"got {P.tolist()}")
    return JointStiffness(K=K, free=free)
