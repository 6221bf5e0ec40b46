"""The frame-model layout of any described machine at one configuration (no OpenSees here).

From a Pinocchio model of the open tree, the closures, the actuators, the members and the
compliances of a description (docs/format.md), this module decides what the finite-element
models of :mod:`pmstiff.fea.linear` (linear) and :mod:`pmstiff.fea.corotational`
(corotational) are made of:

- **parts**: rigid pieces, each a set of points (joint origins, frames, member ends) at
  their positions at q. A body of the tree is one part, split where a member carries some
  of it (docs/format.md 3.1, :func:`pmstiff.core.kinematics.model.carried_by_member`): a member whose
  ``to`` frame is on another body than its ``from`` frame carries every point of the ``to``
  body; one on a single body carries the points at its ``to`` point and the URDF subtree of
  its ``to`` frame. Locked actuators and 6d closures weld parts together
  (union–find), so they cost no penalty springs.
- **joints**: each passive joint, compliant actuator and 3d closure, as the directions it
  leaves free in a frame whose axes carry them (found from the joint's motion subspace,
  Pinocchio LOCAL Jacobian columns), plus an optional 6×6 bearing stiffness in the joint
  frame (in series with the free motion).
- **beams**: each member from its ``from`` point to its ``to`` point, with its segments
  and the section's y axis in base axes.

A member spanning joints is placed after them in the series (its start point rides on the
``to`` body's part): in a serial chain the transmitted wrench is the same through every
element, so at first order the order of joints and deflections does not change the result
(the engine's rule for deflection twists, :mod:`pmstiff.core.loads.deformed`).

Positions in m, base axes; stiffnesses N/m, N·m/rad.
"""

from __future__ import annotations

import numpy as np

from ..errors import DesignError
from .spec import POINT_TOL, Beam, FrameSpec, Layout, MemberSpec, Part, Release


def _frame_id(model, name: str, what: str) -> int:
    if not model.existFrame(name):
        raise DesignError(f"{what} names frame {name!r}: expected a frame of the model")
    return model.getFrameId(name)


def _joint_id(model, name: str, what: str) -> int:
    if not model.existJointName(name):
        raise DesignError(f"{what} names joint {name!r}: expected a joint of the model "
                          f"({', '.join(list(model.names)[1:])})")
    return model.getJointId(name)


def _frame_axes(free_t: np.ndarray, free_r: np.ndarray, name: str) -> tuple[np.ndarray, tuple]:
    """An orthonormal frame whose axes carry the free translations and rotations."""
    def basis(V):
        if V.shape[1] == 0:
            return np.zeros((3, 0))
        u, s, _ = np.linalg.svd(V, full_matrices=False)
        return u[:, s > 1e-9 * max(s.max(), 1.0)]
    Qt, Qr = basis(free_t), basis(free_r)
    for first, second in ((Qt, Qr), (Qr, Qt)):
        cols = list(first.T)
        for v in second.T:
            w = v - sum((v @ c) * c for c in cols)
            if np.linalg.norm(w) > 1e-9:
                cols.append(w / np.linalg.norm(w))
        for e in np.eye(3):
            if len(cols) == 3:
                break
            w = e - sum((e @ c) * c for c in cols)
            if np.linalg.norm(w) > 1e-6:
                cols.append(w / np.linalg.norm(w))
        E = np.array(cols).T
        if np.linalg.det(E) < 0:
            E[:, 2] *= -1
        pt = np.linalg.norm(Qt.T @ E, axis=0) if Qt.size else np.zeros(3)
        pr = np.linalg.norm(Qr.T @ E, axis=0) if Qr.size else np.zeros(3)
        if np.all((pt < 1e-9) | (pt > 1 - 1e-9)) and np.all((pr < 1e-9) | (pr > 1 - 1e-9)):
            free = tuple(k + 1 for k in range(3) if pt[k] > 0.5) + tuple(
                k + 4 for k in range(3) if pr[k] > 0.5)
            return E, free
    raise DesignError(f"joint {name!r}: its free translations and rotations do not share one "
                      "frame of axes; expected revolute, prismatic, universal, spherical or "
                      "cylindrical joints")


def _descendant(model, child: int, ancestor: int) -> bool:
    while child > ancestor:
        child = model.parents[child]
    return child == ancestor


def layout(spec: FrameSpec, q) -> Layout:
    """The parts, joints and beams of ``spec`` at the assembled configuration ``q`` (nq,).

    Raises:
        DesignError: a name that the model does not have, a member whose ends are not on one
            chain, two members carrying the same point, a closure whose frames do not meet
            at q, or a joint this model cannot represent.
    """
    b = _Builder(spec, q)
    b.carry_spans()
    b.carry_same_body()
    b.weld()
    platform = b.at(("f", spec.platform))           # o first: the master node of its part
    if b.parts[platform[0]].base:
        raise DesignError(f"platform frame {spec.platform!r} is welded to the base: "
                          "expected a platform that the machine carries")
    releases, beams = b.releases(), b.beams()
    return Layout(b.parts, releases, beams, platform, _scale(spec, beams, b.parts), b.frame_parts())


class _Builder:
    """The steps of :func:`layout` on one configuration: attachments, what members carry, welds,
    parts, releases, beams.

    Attachments: ``('jp', j)`` joint j's origin on its parent body, ``('jc', j)`` on its own body,
    ``('f', name)`` a frame, ``('ms', k)`` the start of member k when it spans joints; each is in a
    group (``('body', j)`` or ``('member', k)``), and welded groups are one part (union–find).
    """

    def __init__(self, spec: FrameSpec, q) -> None:
        import pinocchio as pin  # deferred: pinocchio
        self.pin, self.spec = pin, spec
        model = self.model = spec.model
        data = self.data = model.createData()
        q = np.asarray(q, float)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, q)
        fid = self.fid = {}
        for m in spec.members:
            fid[m.frame_from] = _frame_id(model, m.frame_from, f"member {m.name!r}")
            fid[m.frame_to] = _frame_id(model, m.frame_to, f"member {m.name!r}")
        for a, b, _ in spec.closures:
            fid[a] = _frame_id(model, a, "closed_loop")
            fid[b] = _frame_id(model, b, "closed_loop")
        fid[spec.platform] = _frame_id(model, spec.platform, "platform")
        self.body_of = {n: model.frames[f].parentJoint for n, f in fid.items()}
        self.pos = {n: data.oMf[f].translation.copy() for n, f in fid.items()}
        where, group = self.where, self.group = {}, {}
        for j in range(1, model.njoints):
            where[("jp", j)] = where[("jc", j)] = data.oMi[j].translation.copy()
            group[("jp", j)], group[("jc", j)] = ("body", model.parents[j]), ("body", j)
        for n in fid:
            where[("f", n)], group[("f", n)] = self.pos[n], ("body", self.body_of[n])
        self.on_body = {}
        for key, g in group.items():
            self.on_body.setdefault(g[1], []).append(key)
        self.end_of, self.span_body, self.same_frames = {}, {}, []
        self.parts, self.index, self.parent = [], {}, {}

    def carry_spans(self) -> None:
        """Members that span joints carry the body of their ``to`` frame (docs/format.md 3.1)."""
        model, body_of, group, carried_by = self.model, self.body_of, self.group, {}
        for k, m in enumerate(self.spec.members):
            A, B = body_of[m.frame_from], body_of[m.frame_to]
            if A == B:
                continue
            if not _descendant(model, B, A):
                raise DesignError(f"member {m.name!r}: frame {m.frame_to!r} is not below "
                                  f"{m.frame_from!r} on one chain; expected 'from' on the base side")
            if B in carried_by:
                raise DesignError(f"members {carried_by[B]!r} and {m.name!r} both end on the body "
                                  f"of {m.frame_to!r}: expected one member per body end")
            carried_by[B] = m.name
            # joints of the span that sit at the `to` point come after the beam, as built: the
            # beam's end carries the top one (the corotational model needs the physical order)
            top, j = None, B
            while j != A and np.linalg.norm(self.where[("jc", j)] - self.pos[m.frame_to]) < POINT_TOL:
                top, j = j, model.parents[j]
            if top is not None:
                group[("jp", top)] = ("member", k)
                self.end_of[k] = ("jp", top)
                continue
            for key in self.on_body[B]:
                if key != ("jc", B):
                    group[key] = ("member", k)
            self.span_body[B] = k
            self.where[("ms", k)], group[("ms", k)] = self.pos[m.frame_from], ("body", B)

    def carry_same_body(self) -> None:
        """Members on one body carry what :func:`pmstiff.core.kinematics.model.carried_by_member` says."""
        from ..core.kinematics.model import carried_by_member  # deferred: pinocchio
        taken, fid = {}, self.fid
        for k, m in enumerate(self.spec.members):
            X = self.body_of[m.frame_to]
            if self.body_of[m.frame_from] != X:
                continue
            joints, frames = carried_by_member(self.model, fid[m.frame_from], fid[m.frame_to], POINT_TOL)
            self.same_frames.append((k, frames))
            for key in self.on_body[X]:
                if key[0] == "jp" and key[1] in joints or key[0] == "f" and fid[key[1]] in frames:
                    if key in taken:
                        raise DesignError(f"members {taken[key]!r} and {m.name!r} carry the same "
                                          f"point {m.frame_to!r}: expected distinct end points")
                    taken[key] = m.name
                    self.group[key] = ("member", k)

    def find(self, g):
        parent = self.parent
        while parent[g] != g:
            parent[g] = parent[parent[g]]
            g = parent[g]
        return g

    def _union(self, a, b) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            if rb == ("body", 0):
                ra, rb = rb, ra
            self.parent[rb] = ra

    def weld(self) -> None:
        """Locked actuators and 6d closures weld their two sides into one part."""
        spec, model, group = self.spec, self.model, self.group
        self.parent = {g: g for g in set(group.values())}
        self.actuated = {_joint_id(model, n, "actuator"): n for n in spec.actuated}
        bearing_ids = {_joint_id(model, n, "joint compliance"): n for n in spec.joint_stiffness}
        for n in spec.actuator_stiffness:
            if n not in spec.actuated:
                raise DesignError(f"actuator compliance for {n!r}: expected an actuated joint "
                                  f"({', '.join(spec.actuated)})")
        for j, n in self.actuated.items():
            if n not in spec.actuator_stiffness and j not in bearing_ids:
                self._union(group[("jp", j)], group[("jc", j)])
        for a, b, kind in spec.closures:
            gap = float(np.linalg.norm(self.pos[a] - self.pos[b]))
            if gap > 1e-6:
                raise DesignError(f"closure [{a}, {b}]: the frames are {gap:.3g} m apart at q; "
                                  "expected an assembled configuration")
            if str(kind).lower() == "6d":
                self._union(group[("f", a)], group[("f", b)])

    def part_of(self, key) -> Part:
        root = self.find(self.group[key])
        if root not in self.index:
            self.index[root] = len(self.parts)
            self.parts.append(Part(len(self.parts), [], base=root == self.find(("body", 0))))
        return self.parts[self.index[root]]

    def at(self, key) -> tuple:
        p = self.part_of(key)
        return p.index, p.point(self.where[key])

    def releases(self) -> list:
        """Each passive joint, compliant actuator and 3d closure between two parts."""
        pin, spec, model, data = self.pin, self.spec, self.model, self.data
        out = []
        for j in range(1, model.njoints):
            name = model.names[j]
            locked = j in self.actuated and name not in spec.actuator_stiffness
            if self.find(self.group[("jp", j)]) == self.find(self.group[("jc", j)]):
                continue
            R = data.oMi[j].rotation
            iv, nv = model.joints[j].idx_v, model.joints[j].nv
            S = np.asarray(pin.getJointJacobian(model, data, j, pin.LOCAL)).reshape(6, -1)[:, iv:iv + nv]
            if np.any(np.linalg.norm(S[:3], axis=0) * np.linalg.norm(S[3:], axis=0) > 1e-9):
                raise DesignError(f"joint {name!r}: a motion that both turns and slides (helical); "
                                  "expected revolute, prismatic, universal or spherical joints")
            tr = np.linalg.norm(S[:3], axis=0) > 1e-9
            axes, free = _frame_axes(R @ S[:3, tr], R @ S[3:, ~tr], name)
            motions = tuple((bool(tr[i]), R @ (S[:3, i] if tr[i] else S[3:, i])
                             / np.linalg.norm(S[:, i])) for i in range(nv))
            spring = {}
            if name in spec.actuator_stiffness:
                if len(free) != 1:
                    raise DesignError(f"actuator {name!r} with a compliance: expected a joint of "
                                      f"one motion, got {len(free)}")
                spring = {free[0]: float(spec.actuator_stiffness[name])}
            elif locked:
                free, motions = (), ()
            bearing = None
            if name in spec.joint_stiffness:
                bearing = np.asarray(spec.joint_stiffness[name], float)
            out.append(Release(name, self.at(("jp", j)), self.at(("jc", j)), self.where[("jc", j)], axes, free,
                               spring, bearing, R.copy() if bearing is not None else None, motions))
        for a, b, kind in spec.closures:
            if str(kind).lower() != "6d":
                ka, kb = self.at(("f", a)), self.at(("f", b))
                if ka[0] != kb[0]:
                    out.append(Release(f"closure {a}–{b}", ka, kb, self.pos[a], np.eye(3), (4, 5, 6),
                                       {}, motions=tuple((False, e) for e in np.eye(3))))
        return out

    def beams(self) -> list:
        """Each member from its start point to its end point, with its segments and section axes."""
        out = []
        for k, m in enumerate(self.spec.members):
            start = self.at(("ms", k)) if ("ms", k) in self.group else self.at(("f", m.frame_from))
            end = self.at(self.end_of.get(k, ("f", m.frame_to)))
            x = self.pos[m.frame_to] - self.pos[m.frame_from]
            L = float(np.linalg.norm(x))
            if L < 1e3 * POINT_TOL:
                raise DesignError(f"member {m.name!r} has length {L:.3g} m at q: expected distinct "
                                  "end frames")
            out.append(Beam(m.name, start, end, _segments(m, L),
                            _y_axis(m, x / L, self.data.oMf[self.fid[m.frame_from]].rotation)))
        return out

    def frame_parts(self) -> dict:
        """``{frame id: part index}`` of every frame of the model on a part (where its mass goes)."""
        named = {f: n for n, f in self.fid.items()}
        groups = set(self.group.values())
        out = {}
        for f in range(len(self.model.frames)):
            j = int(self.model.frames[f].parentJoint)
            if f in named:
                g = self.group[("f", named[f])]
            elif j in self.span_body:
                g = ("member", self.span_body[j])
            else:
                g = next((("member", k) for k, frames in self.same_frames if f in frames), ("body", j))
            root = self.find(g) if g in groups else None
            if root in self.index:
                out[f] = self.index[root]
        return out


def _segments(m: MemberSpec, L: float) -> tuple:
    """(length, Segment) pairs from ``from``; the last runs to ``to`` (docs/format.md 3.1)."""
    out, start = [], 0.0
    for k, s in enumerate(m.segments):
        last = k == len(m.segments) - 1
        if s.length is None and not last:
            raise DesignError(f"member {m.name!r}: only the last segment may omit its length")
        if s.length is not None and start + float(s.length) > L * (1 + 1e-12):
            raise DesignError(f"member {m.name!r}: segment lengths add up to "
                              f"{start + float(s.length):.4g} m, more than the member's "
                              f"{L:.4g} m at q")
        end = L if last else start + float(s.length)
        if end <= start:
            raise DesignError(f"member {m.name!r}: segment {k} has no length left at q")
        out.append((end - start, s))
        start = end
    return tuple(out)


def _y_axis(m: MemberSpec, axis: np.ndarray, oRf: np.ndarray) -> np.ndarray:
    """The section's y axis in base axes, normal to the member (docs/format.md 3.1)."""
    if m.section_y_world is not None:
        y = np.asarray(m.section_y_world, float)
    elif m.section_y is not None:
        y = oRf @ np.asarray(m.section_y, float)
    else:
        y = oRf[:, 0] if abs(oRf[:, 0] @ axis) < 0.99 else oRf[:, 1]
    y = y - (y @ axis) * axis
    if np.linalg.norm(y) < 1e-6:
        raise DesignError(f"member {m.name!r}: section_y is along the member's axis; "
                          "expected a direction across it")
    return y / np.linalg.norm(y)


def _scale(spec: FrameSpec, beams, parts) -> tuple:
    """Reference stiffnesses (k_t, k_r) of the machine's elastic parts and a length, for the
    joint penalties: the stiffest member's E·A/L and E·I/L, or the compliances' values."""
    kt, kr, lengths = [], [], []
    for b in beams:
        L = sum(length for length, _ in b.segments)
        lengths.append(L)
        for _, s in b.segments:
            kt.append(s.E * s.A / L)
            kr.append(s.E * max(s.Iy, s.Iz, s.J) / L)
    for K in spec.joint_stiffness.values():
        d = np.diag(np.asarray(K, float))
        kt += [v for v in d[:3] if np.isfinite(v)]
        kr += [v for v in d[3:] if np.isfinite(v)]
    for name, k in spec.actuator_stiffness.items():
        (kt if _is_prismatic(spec.model, name) else kr).append(float(k))
    pts = np.array([p for part in parts for p in part.points])
    span = float(np.ptp(pts, axis=0).max()) if len(pts) > 1 else 1.0
    length = max(lengths) if lengths else max(span, 1e-3)
    if not kt and not kr:
        raise DesignError(f"{spec.name}: no member and no compliance; expected elastic data "
                          "(docs/format.md section 3)")
    kt_ = max(kt) if kt else max(kr) / length**2
    kr_ = max(kr) if kr else max(kt) * length**2
    return kt_, kr_, length


def _is_prismatic(model, name: str) -> bool:
    j = model.getJointId(name)
    return "P" in model.joints[j].shortname().replace("JointModel", "")[:1]
