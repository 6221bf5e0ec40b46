"""The elastic mechanism as a rigid Pinocchio tree with its virtual joints made real.

For the geometrically nonlinear problem (docs/loads.md) every member and compliant joint becomes
a chain of one-DoF joints at its deflection point, translations first, then rotations about the
moved axes (PX, PY, PZ, RX, RY, RZ in the frame of that point; the VJM convention): a member's at
its ``to`` frame, carrying exactly what its deflection carries (docs/format.md 3.1); a compliant
joint's on its soft axes at the joint frame, carrying the joint's child body. Each chain's
coordinates θ are a linear spring ½·θᵀ·K·θ with the unloaded stiffness, in the frame of the
point (it turns with the body). At θ = 0 the augmented tree is the rigid tree: same frames (same
indices), same placements.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from . import model as model_mod

_AXES = (pin.JointModelPX, pin.JointModelPY, pin.JointModelPZ, pin.JointModelRX, pin.JointModelRY,
         pin.JointModelRZ)


@dataclass(frozen=True)
class Spring:
    """A virtual joint chain: on body ``body`` (a joint of the rigid tree) at ``placement``.

    ``axes``: which of the six local axes (vx, vy, vz, ωx, ωy, ωz) it has; ``K`` (k, k) its
    stiffness on them (N/m, N, N·m/rad), in the frame of the point; ``joints`` / ``frames``: the
    child joints and the frames of ``body`` that it carries; ``whole``: it carries the whole
    body (its inertia too).
    """

    name: str
    body: int
    placement: pin.SE3
    axes: tuple[int, ...]
    K: np.ndarray
    joints: frozenset
    frames: frozenset
    whole: bool


@dataclass(frozen=True)
class VirtualTree:
    """The augmented model and how its coordinates map onto the rigid tree's.

    ``q_index`` / ``v_index``: ``(nq,)`` / ``(nv,)`` positions of the rigid tree's coordinates
    in the augmented ones; ``springs``: ``[(Spring, (k,) velocity indices)]`` (each virtual
    joint has one coordinate: pin.difference from the neutral configuration is θ).
    """

    model: pin.Model
    q_index: np.ndarray
    v_index: np.ndarray
    springs: tuple

    def lift(self, q: np.ndarray) -> np.ndarray:
        """The augmented configuration of rigid configuration ``q`` with every θ = 0."""
        out = pin.neutral(self.model)
        out[self.q_index] = q
        return out

    def rigid(self, qa: np.ndarray) -> np.ndarray:
        """The rigid tree's coordinates in an augmented configuration."""
        return qa[self.q_index]


def member_springs(mech, q: np.ndarray) -> list[Spring]:
    """The springs of ``mech``'s members and compliant joints, stiffness taken at ``q`` (unloaded)."""
    model = mech.model
    sm = mech._stiffness
    comp = sm._matrices(q[None])[3]
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    tol = 1e-9 * mech.length_scale
    out = []
    for m in mech.members:
        fa, fb = mech.frame_id(m.from_frame), mech.frame_id(m.to_frame)
        joints, frames = model_mod.carried_by_member(model, fa, fb, tol)
        body = int(model.frames[fb].parentJoint)
        whole = int(model.frames[fa].parentJoint) != body
        if whole:
            joints = frozenset(j for j in range(1, model.njoints) if model.parents[j] == body)
            frames = frozenset(k for k, f in enumerate(model.frames) if int(f.parentJoint) == body
                               and not (f.type == pin.FrameType.JOINT and k == _joint_frame(model, body)))
        else:
            joints = frozenset(j for j in joints if model.parents[j] == body)
        R = data.oMf[fb].rotation
        X = np.kron(np.eye(2), R)                   # local twist -> base axes
        K = X.T @ np.linalg.inv(comp[m.name][0]) @ X
        out.append(Spring(f"member {m.name}", body, model.frames[fb].placement, tuple(range(6)),
                          (K + K.T) / 2, joints, frames, whole))
    for name, Kj in mech.joint_compliances.items():
        jid = int(model.getJointId(name))
        axes = tuple(int(a) for a in np.flatnonzero(np.isfinite(np.diag(Kj))))
        joints = frozenset(j for j in range(1, model.njoints) if model.parents[j] == jid)
        frames = frozenset(k for k, f in enumerate(model.frames) if int(f.parentJoint) == jid
                           and k != _joint_frame(model, jid))
        Ks = np.asarray(Kj, float)[np.ix_(axes, axes)]
        out.append(Spring(f"joint {name}", jid, pin.SE3.Identity(), axes, Ks, joints, frames, True))
    return out


def _joint_frame(model: pin.Model, j: int) -> int | None:
    for k, f in enumerate(model.frames):
        if f.type == pin.FrameType.JOINT and int(f.parentJoint) == j:
            return k
    return None


def build(model: pin.Model, springs: list[Spring]) -> VirtualTree:
    """The augmented tree of ``model`` with ``springs`` inserted (see the module docstring)."""
    on_body: dict[int, list[Spring]] = {}
    for s in springs:
        on_body.setdefault(s.body, []).append(s)
    # On one body, outer springs first: a spring nests in the innermost earlier one carrying its point.
    nest: dict[str, Spring | None] = {}
    for body, group in on_body.items():
        group.sort(key=lambda s: (not s.whole, -len(s.frames) - len(s.joints)))
        for i, s in enumerate(group):
            parent = None
            for t in group[:i]:
                if t.whole or _point_frame(model, s, body) in t.frames:
                    parent = t
            nest[s.name] = parent

    def owner(body: int, frame: int | None = None, joint: int | None = None) -> Spring | None:
        """The innermost spring carrying ``frame`` or child ``joint`` of ``body`` (neither: the whole body)."""
        found = None
        for s in on_body.get(body, ()):
            if (frame is not None and frame in s.frames) or (joint is not None and joint in s.joints) or \
                    (frame is None and joint is None and s.whole):
                if found is None or _depth(nest, s) > _depth(nest, found):
                    found = s
        return found

    new = pin.Model()
    new.name = model.name
    new.inertias[0] = model.inertias[0]
    jmap, last, pose = {0: 0}, {}, {}                  # rigid joint -> new id; spring -> last new id, SE3 on body
    placed = []
    for j in range(1, model.njoints):
        parent = int(model.parents[j])
        s = owner(parent, joint=j)
        new_parent = jmap[parent] if s is None else last[s.name]
        M = model.jointPlacements[j] if s is None else pose[s.name].actInv(model.jointPlacements[j])
        jm = model.joints[j]
        iq, nq, iv, nv = jm.idx_q, jm.nq, jm.idx_v, jm.nv
        jid = new.addJoint(new_parent, jm, M, model.names[j], model.effortLimit[iv:iv + nv],
                           model.velocityLimit[iv:iv + nv], model.lowerPositionLimit[iq:iq + nq],
                           model.upperPositionLimit[iq:iq + nq])
        jmap[j] = jid
        mass = _split_inertia(model, j, owner)
        if None in mass:
            new.appendBodyToJoint(jid, mass.pop(None), pin.SE3.Identity())
        for t in on_body.get(j, ()):
            up = nest[t.name]
            prev = jid if up is None else last[up.name]
            rel = t.placement if up is None else pose[up.name].actInv(t.placement)
            cols = []
            for k, axis in enumerate(t.axes):
                vid = new.addJoint(prev, _AXES[axis](), rel if k == 0 else pin.SE3.Identity(), f"{t.name}:{axis}")
                cols.append(new.joints[vid].idx_v)
                prev = vid
            last[t.name], pose[t.name] = prev, t.placement
            if t.name in mass:
                new.appendBodyToJoint(prev, mass[t.name], t.placement.inverse())
            placed.append((t, np.array(cols)))
    for k, f in enumerate(model.frames):
        if k == 0:
            continue
        s = owner(int(f.parentJoint), frame=k)
        parent = jmap[int(f.parentJoint)] if s is None else last[s.name]
        M = f.placement if s is None else pose[s.name].actInv(f.placement)
        new.addFrame(pin.Frame(f.name, parent, int(f.parentFrame), M, f.type, f.inertia), False)
    return VirtualTree(new, _order(model, jmap, new, "q"), _order(model, jmap, new, "v"), tuple(placed))


def _split_inertia(model: pin.Model, j: int, owner) -> dict:
    """The inertia of body ``j`` (its frame) by who carries it: ``{spring name | None: Inertia}``.

    Pinocchio keeps each fixed-joint link's own inertia on its FIXED_JOINT frame (the parent of
    the link's BODY frame); a link goes with the spring that carries its BODY frame. The rest (the
    joint's own link and what no spring carries) stays on the body, or goes with the innermost
    spring that carries the whole body.
    """
    rest = model.inertias[j].toDynamicParameters()
    out: dict = {}
    whole = owner(j)
    for k, f in enumerate(model.frames):
        if f.type != pin.FrameType.BODY or int(f.parentJoint) != j or not f.parentFrame:
            continue
        up = model.frames[int(f.parentFrame)]
        if up.type != pin.FrameType.FIXED_JOINT or up.inertia.mass == 0:
            continue
        s = owner(j, frame=k)
        if s is not None and s is not whole:
            pi = up.placement.act(up.inertia).toDynamicParameters()
            out[s.name] = out.get(s.name, 0.0) + pi
            rest = rest - pi
    key = None if whole is None else whole.name
    out[key] = out.get(key, 0.0) + rest
    scale = max(model.inertias[j].mass, 1e-300)
    return {k: pin.Inertia.FromDynamicParameters(np.asarray(v, float)) if v[0] > 1e-12 * scale
            else pin.Inertia.Zero() for k, v in out.items()}


def _order(model, jmap, new, kind: str) -> np.ndarray:
    out = np.zeros(model.nq if kind == "q" else model.nv, int)
    for j in range(1, model.njoints):
        a, b = model.joints[j], new.joints[jmap[j]]
        if kind == "q":
            out[a.idx_q:a.idx_q + a.nq] = np.arange(b.idx_q, b.idx_q + a.nq)
        else:
            out[a.idx_v:a.idx_v + a.nv] = np.arange(b.idx_v, b.idx_v + a.nv)
    return out


def _point_frame(model: pin.Model, s: Spring, body: int) -> int:
    """A frame id at the spring's point (for nesting): one of its carried frames at its placement."""
    for k in s.frames:
        if np.allclose(model.frames[k].placement.translation, s.placement.translation, atol=1e-12):
            return k
    return -1


def _depth(nest: dict, s: Spring) -> int:
    d = 0
    while nest.get(s.name) is not None:
        s, d = nest[s.name], d + 1
    return d
