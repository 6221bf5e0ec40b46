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

from ..elasticity.elastic import member_compliance, section_axes
from ..kinematics import model as model_mod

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
    point: int = -1                  # a frame at the spring's point, for nesting (the member's `to`)
    parent: str | None = None        # an explicit outer spring (the previous piece of a split member)
    euler: tuple | None = None       # a member's (axis (3,) in the spring's frame, π²·E·I_min/L² in N)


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


def member_springs(mech, q: np.ndarray, pieces: int = 1) -> list[Spring]:
    """The springs of ``mech``'s members and compliant joints, stiffness taken at ``q`` (unloaded).

    ``pieces``: each member split into that many equal pieces, a spring at the end of each (the
    member's own geometric nonlinearity, its P–δ effect, converges with the number of pieces).
    """
    model = mech.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    tol = 1e-9 * mech.length_scale
    out = []
    for m in mech.members:
        fa, fb = mech.frame_id(m.from_frame), mech.frame_id(m.to_frame)
        joints, frames = model_mod.carried_by_member(model, fa, fb, tol)
        ja, body = int(model.frames[fa].parentJoint), int(model.frames[fb].parentJoint)
        whole = False
        if ja == body:
            on, joints = body, frozenset(j for j in joints if model.parents[j] == body)
        else:
            # A member that spans joints ends before the joints that sit at its `to` point (the beam
            # carries them, as built, and its springs turn with the body it lies on); otherwise it
            # carries the whole body of `to`.
            top, j = None, body
            while j != ja and np.linalg.norm(data.oMi[j].translation - data.oMf[fb].translation) <= tol:
                top, j = j, int(model.parents[j])
            if top is not None:
                on, joints = int(model.parents[top]), frozenset({top})
                frames = frozenset(k for k, f in enumerate(model.frames) if int(f.parentJoint) == on and k in
                                   model_mod.frames_below(model, _joint_frame(model, top)))
            else:
                on, whole = body, True
                joints = frozenset(j for j in range(1, model.njoints) if model.parents[j] == body)
                frames = frozenset(k for k, f in enumerate(model.frames) if int(f.parentJoint) == body
                                   and not (f.type == pin.FrameType.JOINT and k == _joint_frame(model, body)))
        out += _pieces(mech, m, data, fa, fb, on, pieces, joints, frames, whole)
    for name, Kj in mech.joint_stiffness.items():
        jid = int(model.getJointId(name))
        axes = tuple(int(a) for a in np.flatnonzero(np.isfinite(np.diag(Kj))))
        joints = frozenset(j for j in range(1, model.njoints) if model.parents[j] == jid)
        frames = frozenset(k for k, f in enumerate(model.frames) if int(f.parentJoint) == jid
                           and k != _joint_frame(model, jid))
        Ks = np.asarray(Kj, float)[np.ix_(axes, axes)]
        out.append(Spring(f"joint {name}", jid, pin.SE3.Identity(), axes, Ks, joints, frames, True))
    return out


def piece_names(member: str, pieces: int) -> list[str]:
    """The springs' names of a member split in ``pieces`` (``"member NAME"`` when whole)."""
    return [f"member {member}"] if pieces == 1 else [f"member {member}#{k + 1}" for k in range(pieces)]


def piece_segments(segments, L: float, s0: float, s1: float) -> tuple:
    """The part ``[s0, s1]`` (m from ``from``) of a member's ``segments`` as segments of its own."""
    out, start = [], 0.0
    for k, (length, sec) in enumerate(segments):
        end = L if (length is None or k == len(segments) - 1) else start + length
        lo, hi = max(start, s0), min(end, s1)
        if hi > lo + 1e-15 * L:
            out.append((hi - lo, sec))
        start = end
    out[-1] = (None, out[-1][1])
    return tuple(out)


def _pieces(mech, m, data, fa, fb, on, n, joints, frames, whole) -> list[Spring]:
    """The ``n`` springs of member ``m`` (module docstring), each at the end of its piece."""
    a, b = data.oMf[fa].translation, data.oMf[fb].translation
    R = data.oMf[fb].rotation
    L = float(np.linalg.norm(b - a))
    axes = section_axes(m, a[None], b[None], data.oMf[fa].rotation[None], mech.length_scale,
                        mech.description.source)
    X = np.kron(np.eye(2), R)                                    # local twist -> base axes
    I_min = min(min(sec.Iy, sec.Iz) for _, sec in m.segments)
    euler = (R.T @ (b - a) / L, float(np.pi**2 * m.material.E * I_min / L**2))
    names, out = piece_names(m.name, n), []
    for k in range(n):
        x0, x1 = a + (b - a) * k / n, a + (b - a) * (k + 1) / n
        C = member_compliance(x0[None], x1[None], x1[None], axes, piece_segments(m.segments, L, L * k / n,
                                                                                 L * (k + 1) / n), m.material)[0]
        K = X.T @ np.linalg.inv(C) @ X
        last = k == n - 1
        out.append(Spring(names[k], on, data.oMi[on].actInv(pin.SE3(R, x1)), tuple(range(6)), (K + K.T) / 2,
                          joints if last else frozenset(), frames if last else frozenset(), whole and last,
                          fb, None if k == 0 else names[k - 1], euler))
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
    # On one body, outer springs first: a spring nests in the innermost earlier one carrying its
    # point (or in its explicit parent, the previous piece of its member); parents come first.
    nest: dict[str, Spring | None] = {}
    named = {s.name: s for s in springs}
    for group in on_body.values():
        heads = sorted((s for s in group if s.parent is None), key=lambda s: (not _carries_all(group, s),
                                                                             -_reach(group, s)))
        for i, s in enumerate(heads):
            parent = None
            for t in heads[:i]:
                if _carries_all(group, t) or s.point in _chain_frames(group, t):
                    parent = _chain_end(group, t)
            nest[s.name] = parent
        for s in group:
            if s.parent is not None:
                nest[s.name] = named[s.parent]
        group.sort(key=lambda s: _depth(nest, s))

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


def _chain(group: list[Spring], head: Spring) -> list[Spring]:
    """``head`` and the pieces that follow it (a split member's springs), in order."""
    out = [head]
    while True:
        nxt = [s for s in group if s.parent == out[-1].name]
        if not nxt:
            return out
        out.append(nxt[0])


def _chain_end(group, head) -> Spring:
    return _chain(group, head)[-1]


def _chain_frames(group, head) -> frozenset:
    return _chain_end(group, head).frames


def _carries_all(group, head) -> bool:
    return _chain_end(group, head).whole


def _reach(group, head) -> int:
    end = _chain_end(group, head)
    return len(end.frames) + len(end.joints)


def _depth(nest: dict, s: Spring) -> int:
    d = 0
    while nest.get(s.name) is not None:
        s, d = nest[s.name], d + 1
    return d
