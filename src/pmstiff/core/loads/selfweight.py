"""Weight on the augmented tree (:mod:`pmstiff.core.loads.virtual_tree`): payload, members' own mass.

The bodies' weights are Pinocchio's generalised gravity of the augmented tree (each URDF link's
inertia goes with the spring that carries it). Two more masses are added to that tree:

- the ``payload`` (docs/format.md 3.7), a rigid inertia on its frame;
- each member with a material ``density``: its weight ρ·A·g per unit length bends and stretches
  the member as in matrix structural analysis. The member is a cantilever clamped at ``from`` on
  the body that carries it (the parent of its virtual joints); its deflection θ at ``to`` takes
  the generalised force K·δ_p, δ_p the tip twist of the clamped member under its own weight
  (Maxwell–Betti: the work of the distributed load on the field of a tip load F is F·δ_p), and
  the rest of the weight, the whole of it at the member's centroid, acts on the carrying body.
  For a member pinned at both ends this passes half of its transverse weight to each end and
  shortens it by ρ·g·cosα·L²/(2E) (a uniform bar loaded along its axis).

δ_p is integrated exactly (Gauss–Legendre, two points per uniform segment, on the cubic field
of :func:`pmstiff.core.elasticity.elastic.member_field`) and kept in the member's own frame at the unloaded
configuration.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..elasticity.elastic import member_field, section_axes
from ..stiffness.cartesian import Solution
from .inertia import member_length, payload_inertia
from .virtual_tree import piece_names, piece_segments

_G = np.array([-1.0, 1.0]) / np.sqrt(3.0)


def weight_tip_deflection(segments, material, a, b, frame, gravity) -> np.ndarray:
    """``(6,)`` tip twist at ``b`` (base axes; m, rad) of the beam ``segments`` clamped at ``a`` under its weight.

    ``frame``: the section's principal axes (3, 3), :func:`pmstiff.core.elasticity.elastic.section_axes`.
    """
    L = float(np.linalg.norm(b - a))
    xs, loads = [], []
    for s0, s1, A in member_length(segments, L, "piece"):
        half = (s1 - s0) / 2
        xs += list(s0 + half * (1 + _G))
        loads += [material.density * A * half * np.asarray(gravity)] * 2     # weight × Gauss weight
    xs, loads = np.array(xs), np.array(loads)
    out = np.zeros(6)
    for i, e in enumerate(np.eye(6)):
        u = member_field(a, b, frame, segments, material, e[:3], e[3:], stations=xs)[2]
        out[i] = np.sum(u * loads)
    return out


def centroid(segments, density: float, a, b) -> tuple[float, np.ndarray]:
    """The mass (kg) and centroid (3,) (m, base axes) of the beam ``segments`` from ``a`` to ``b``."""
    L = float(np.linalg.norm(b - a))
    s = (b - a) / L
    mass, moment = 0.0, 0.0
    for s0, s1, A in member_length(segments, L, "piece"):
        dm = density * A * (s1 - s0)
        mass, moment = mass + dm, moment + dm * (s0 + s1) / 2
    return mass, a + (moment / mass) * s


def add_masses(mech, tree, q0: np.ndarray, pieces: int = 1, data=None) -> list[tuple[np.ndarray, np.ndarray]]:
    """Put the payload and the members' own mass on ``tree.model`` (at the unloaded ``q0``, rigid tree);
    ``data``: a ``pin.Data`` of that model to use (creating one costs O(nv³) in Pinocchio 4.1).

    Returns:
        ``[(velocity columns (6,), K·δ_p per unit gravity (6, 3))]`` for each piece of a member with a
        density: the generalised force on its deflection coordinates is that matrix times gravity (m/s²).
    """
    model = tree.model
    data = model.createData() if data is None else data
    qa = tree.lift(q0)
    pin.framesForwardKinematics(model, data, qa)
    p = mech.description.payload
    if p is not None:
        fid = mech.frame_id(p.frame or mech.platform_frame)
        f = model.frames[fid]
        model.appendBodyToJoint(int(f.parentJoint), payload_inertia(p), f.placement)
    springs = {s.name: (s, cols) for s, cols in tree.springs}
    out = []
    for m in mech.members:
        if m.material.density is None:
            continue
        fa, fb = mech.frame_id(m.from_frame), mech.frame_id(m.to_frame)
        a, b = data.oMf[fa].translation.copy(), data.oMf[fb].translation.copy()
        L = float(np.linalg.norm(b - a))
        frame = section_axes(m, a[None], b[None], data.oMf[fa].rotation[None], mech.length_scale,
                             mech.description.source)[0]
        X = np.kron(np.eye(2), data.oMf[fb].rotation)            # local twist -> base axes
        for k, name in enumerate(piece_names(m.name, pieces)):
            x0, x1 = a + (b - a) * k / pieces, a + (b - a) * (k + 1) / pieces
            segs = piece_segments(m.segments, L, L * k / pieces, L * (k + 1) / pieces)
            carrier = int(model.parents[model.getJointId(f"{name}:0")])
            mass, c = centroid(segs, m.material.density, x0, x1)
            model.appendBodyToJoint(carrier, pin.Inertia(mass, data.oMi[carrier].actInv(c), np.zeros((3, 3))),
                                    pin.SE3.Identity())
            spring, cols = springs[name]
            per_g = np.column_stack([spring.K @ (X.T @ weight_tip_deflection(segs, m.material, x0, x1, frame, e))
                                     for e in np.eye(3)])
            out.append((cols, per_g))
    return out


def member_forces(loads, gravity, nv: int) -> np.ndarray:
    """``(nv,)`` generalised force of the members' own weight on their deflection coordinates."""
    out = np.zeros(nv)
    for cols, per_g in loads:
        out[cols] += per_g @ gravity
    return out


def weighted_solution(statics, wrench):
    """:class:`pmstiff.core.stiffness.cartesian.Solution` (one pose) under ``wrench`` and the weight of ``statics``.

    ``actuator_forces`` holds every actuator: the generalised force that the loads put on it along
    its own axis (N | N·m), Q_a − (J_cᵀ·λ)_a, which is k·δ for a compliant one (negative: a
    prismatic actuator in compression).
    """
    mech, tree = statics.mech, statics.tree
    x, lam, Q = statics.linear(wrench)
    _, A, Jo, _ = statics.kinematics(statics.q0)
    data = statics.model.createData()
    pin.framesForwardKinematics(statics.model, data, statics.q0)
    carried = Q - A.T @ lam
    mt, mw, jt, jw = {}, {}, {}, {}
    for s, cols in tree.springs:
        kind, name = s.name.split(" ", 1)
        theta = x[cols]
        load = s.K @ theta - statics.weights[cols]
        local_t, local_w = np.zeros(6), np.zeros(6)
        local_t[list(s.axes)], local_w[list(s.axes)] = theta, load
        R = data.oMi[statics.model.getJointId(f"{s.name}:{s.axes[-1]}")].rotation      # the point's frame

        def base(v):                                                     # local axes to base axes
            return np.r_[R @ v[:3], R @ v[3:]]

        if kind == "member":
            mt[name], mw[name] = base(local_t), base(local_w)
        else:
            jt[name], jw[name] = base(local_t), base(local_w)
    act = tree.v_index[mech.linkage.actuator_v]
    forces = {a: float(carried[act[i]]) for i, a in enumerate(mech.actuators)}
    D = Jo @ x
    return Solution(D, x[tree.v_index], mt, mw, jt, jw, forces, float(0.5 * Q @ x))

