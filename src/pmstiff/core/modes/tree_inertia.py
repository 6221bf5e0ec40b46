"""The augmented tree's kinematics and masses at θ = 0, for :mod:`pmstiff.core.modes.member_modes`.

:class:`TreeKinematics` gives every joint's world placement and motion columns, the joint-space
inertia (composite rigid bodies, as Pinocchio's ``crba``: a test holds them equal) and frame
Jacobians of :mod:`pmstiff.core.loads.virtual_tree`'s augmented tree without a Pinocchio ``Data`` of it
(that one holds nv³ tensors: 2 GB at nv = 300). :func:`add_member_inertias` puts each member's mass
on the rigid bodies between its springs: the body at a spring carries the half pieces on either
side of it (the rigid-finite-element lumping), each a rigid rod with its rotary inertia.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..elasticity.elastic import section_axes
from ..loads.inertia import payload_inertia
from ..loads.virtual_tree import piece_names, piece_segments


def rod_inertia(segments, rho: float, a, axes) -> pin.Inertia:
    """The inertia (base axes, about the base origin) of the straight rod ``segments`` starting at ``a``.

    ``segments``: ``[(length, Section)]`` (m) in order along the rod; ``axes``: ``(3, 3)`` the section's
    principal axes (columns: the rod's axis, y, z). Each uniform segment of length ℓ: mass m = ρ·A·ℓ at
    its middle, ρ·(I_y + I_z)·ℓ about the axis, ρ·I_y·ℓ + m·ℓ²/12 and ρ·I_z·ℓ + m·ℓ²/12 about the
    section's y and z axes (kg, m, kg·m²).
    """
    out, s = pin.Inertia.Zero(), 0.0
    for ell, sec in segments:
        m = rho * sec.A * ell
        diag = rho * ell * np.array([sec.Iy + sec.Iz, sec.Iy, sec.Iz]) + np.array([0.0, 1.0, 1.0]) * m * ell**2 / 12
        out += pin.Inertia(m, np.asarray(a, float) + (s + ell / 2) * axes[:, 0], axes @ np.diag(diag) @ axes.T)
        s += ell
    return out


def _lengths(segments, length: float) -> tuple:
    """``segments`` with the last ``None`` length filled in (their total is ``length``)."""
    known = sum(ell for ell, _ in segments[:-1])
    return tuple(segments[:-1]) + ((length - known, segments[-1][1]),)


class TreeKinematics:
    """Placements and motion columns of every joint of an augmented tree at ``tree.lift(q)`` (θ = 0).

    Pinocchio's ``Data`` of the augmented tree holds nv³ tensors (2 GB at nv = 300), so the tree is
    not given one: at θ = 0 its rigid joints sit where the rigid tree's do (its ``Data`` gives their
    world placements and Jacobian columns) and every virtual joint at its spring's point, axes of the
    point's frame. ``cols`` ``(6, nv)``: each velocity's spatial velocity in the world frame at the base
    origin, linear first (Pinocchio's WORLD convention); ``support[j]``: the velocity indices of joint
    ``j`` and all its ancestors.
    """

    def __init__(self, mech, tree, q: np.ndarray) -> None:
        rigid, model = mech.model, tree.model
        rdata = rigid.createData()
        pin.computeJointJacobians(rigid, rdata, q)
        pin.updateFramePlacements(rigid, rdata)
        Jr = np.asarray(rdata.J).reshape(6, rigid.nv)
        self.model = model
        axis_of = {}
        for s, _ in tree.springs:
            for axis in s.axes:
                axis_of[f"{s.name}:{axis}"] = (s, axis)
        cols = np.zeros((6, model.nv))
        oMi = [pin.SE3.Identity()] * model.njoints
        support = [np.zeros(0, int)] * model.njoints
        points: dict = {}
        for j in range(1, model.njoints):
            jm, name = model.joints[j], model.names[j]
            idx = np.arange(jm.idx_v, jm.idx_v + jm.nv)
            if name in axis_of:
                s, axis = axis_of[name]
                if s.name not in points:
                    M = rdata.oMi[s.body] * s.placement
                    R, p = M.rotation, M.translation
                    points[s.name] = (M, np.vstack([np.hstack([R, _skew(p) @ R]), np.hstack([np.zeros((3, 3)), R])]))
                M, cols6 = points[s.name]
                cols[:, idx[0]] = cols6[:, axis]
            else:
                r = rigid.joints[rigid.getJointId(name)]
                M = rdata.oMi[rigid.getJointId(name)]
                cols[:, idx] = Jr[:, r.idx_v:r.idx_v + r.nv]
            oMi[j] = M.copy()
            support[j] = np.concatenate([support[int(model.parents[j])], idx])
        self.cols, self.oMi, self.support = cols, oMi, support
        self.points = {name: M for name, (M, _) in points.items()}      # each spring's point and axes (world)

    def mass(self) -> np.ndarray:
        """``(nv, nv)`` the joint-space inertia of ``model`` (composite rigid bodies: Pinocchio's ``crba``)."""
        model, cols = self.model, self.cols
        Ic = [self.oMi[j].act(model.inertias[j]).matrix() for j in range(model.njoints)]
        for j in range(model.njoints - 1, 0, -1):
            Ic[int(model.parents[j])] = Ic[int(model.parents[j])] + Ic[j]
        M = np.zeros((model.nv, model.nv))
        for j in range(1, model.njoints):
            jm = model.joints[j]
            sup = self.support[j]
            if jm.nv == 1:
                c = jm.idx_v
                M[sup, c] = M[c, sup] = cols[:, sup].T @ (Ic[j] @ cols[:, c])
            else:
                own = np.arange(jm.idx_v, jm.idx_v + jm.nv)
                block = cols[:, sup].T @ (Ic[j] @ cols[:, own])
                M[np.ix_(sup, own)] = block
                M[np.ix_(own, sup)] = block.T
        return M

    def frame_jacobian(self, frame: int) -> np.ndarray:
        """``(6, nv)`` the twist of ``frame`` at its origin, base axes (Pinocchio's LOCAL_WORLD_ALIGNED)."""
        f = self.model.frames[frame]
        j = int(f.parentJoint)
        p = (self.oMi[j] * f.placement).translation
        sup = self.support[j]
        J = np.zeros((6, self.model.nv))
        J[:, sup] = self.cols[:, sup]
        J[:3] -= _skew(p) @ J[3:]
        return J

    def velocities(self, j: int, X: np.ndarray) -> np.ndarray:
        """``(6, k)`` the world-frame spatial velocity (at the base origin) of body ``j`` for motions X ``(nv, k)``."""
        sup = self.support[j]
        return self.cols[:, sup] @ X[sup]


def add_member_inertias(mech, tree, kin: TreeKinematics, pieces: int) -> dict[str, list[tuple[int, pin.Inertia]]]:
    """Put the payload and each member's half pieces (module docstring) on ``tree.model``.

    Returns:
        ``{member name: [(joint of the augmented model, inertia in that joint's frame)]}`` for the
        members with a density (what was added for each, to split the kinetic energy by member).
    """
    model = tree.model
    p = mech.description.payload
    if p is not None:
        f = model.frames[mech.frame_id(p.frame or mech.platform_frame)]
        model.appendBodyToJoint(int(f.parentJoint), payload_inertia(p), f.placement)
    out: dict = {}
    for m in mech.members:
        rho = m.material.density
        if rho is None:
            continue
        fa, fb = (model.frames[mech.frame_id(n)] for n in (m.from_frame, m.to_frame))
        Ma, Mb = kin.oMi[int(fa.parentJoint)] * fa.placement, kin.oMi[int(fb.parentJoint)] * fb.placement
        a, b = Ma.translation, Mb.translation
        L = float(np.linalg.norm(b - a))
        axes = section_axes(m, a[None], b[None], Ma.rotation[None], mech.length_scale, mech.description.source)[0]
        h = L / pieces
        added = out[m.name] = []
        for k, name in enumerate(piece_names(m.name, pieces)):
            first = model.getJointId(f"{name}:0")
            halves = ((int(model.parents[first]), k * h), (int(model.getJointId(f"{name}:5")), (k + 0.5) * h))
            for joint, s0 in halves:
                segs = _lengths(piece_segments(m.segments, L, s0, s0 + h / 2), h / 2)
                inertia = kin.oMi[joint].actInv(rod_inertia(segs, rho, a + (b - a) * s0 / L, axes))
                model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
                added.append((joint, inertia))
    return out


def _skew(p) -> np.ndarray:
    """``(3, 3)`` [p]×: [p]×·v = p × v."""
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])
