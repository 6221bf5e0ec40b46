"""The frame-model layout of any described machine at one configuration (no OpenSees here).

From a Pinocchio model of the open tree, the closures, the actuators, the members and the
compliances of a description (docs/format.md), this module decides what the finite-element
models of :mod:`pmstiff.fea.linear` (linear) and :mod:`pmstiff.fea.corotational`
(corotational) are made of:

- **parts**: rigid pieces, each a set of points (joint origins, frames, member ends) at
  their positions at q. A body of the tree is one part, split where a member carries some
  of it (docs/format.md 3.1, :func:`pmstiff.core.model.carried_by_member`): a member whose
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
(the engine's rule for deflection twists, :mod:`pmstiff.core.deformed`).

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
    import pinocchio as pin

    from ..core.model import carried_by_member  # deferred: pinocchio
    model = spec.model
    data = model.createData()
    q = np.asarray(q, float)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data, q)
    fid = {}
    for m in spec.members:
        fid[m.frame_from] = _frame_id(model, m.frame_from, f"member {m.name!r}")
        fid[m.frame_to] = _frame_id(model, m.frame_to, f"member {m.name!r}")
    for a, b, _ in spec.closures:
        fid[a] = _frame_id(model, a, "closed_loop")
        fid[b] = _frame_id(model, b, "closed_loop")
    fid[spec.platform] = _frame_id(model, spec.platform, "platform")
    body_of = {n: model.frames[f].parentJoint for n, f in fid.items()}
    pos = {n: data.oMf[f].translation.copy() for n, f in fid.items()}

    # attachments: ('jp', j) joint j's origin on its parent body, ('jc', j) on its own body,
    # ('f', name) a frame, ('ms', k) the start of member k when it spans joints
    where, group = {}, {}
    for j in range(1, model.njoints):
        where[("jp", j)] = where[("jc", j)] = data.oMi[j].translation.copy()
        group[("jp", j)], group[("jc", j)] = ("body", model.parents[j]), ("body", j)
    for n in fid:
        where[("f", n)], group[("f", n)] = pos[n], ("body", body_of[n])
    on_body = {}
    for key, g in group.items():
        on_body.setdefault(g[1], []).append(key)
    spans = [(k, m) for k, m in enumerate(spec.members) if body_of[m.frame_from] != body_of[m.frame_to]]
    same = [(k, m) for k, m in enumerate(spec.members) if body_of[m.frame_from] == body_of[m.frame_to]]
    carried_by, end_of, span_body = {}, {}, {}
    for k, m in spans:
        A, B = body_of[m.frame_from], body_of[m.frame_to]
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
        while j != A and np.linalg.norm(where[("jc", j)] - pos[m.frame_to]) < POINT_TOL:
            top, j = j, model.parents[j]
        if top is not None:
            group[("jp", top)] = ("member", k)
            end_of[k] = ("jp", top)
            continue
        for key in on_body[B]:
            if key != ("jc", B):
                group[key] = ("member", k)
        span_body[B] = k
        where[("ms", k)], group[("ms", k)] = pos[m.frame_from], ("body", B)
    taken, same_frames = {}, []
    for k, m in same:
        X = body_of[m.frame_to]
        joints, frames = carried_by_member(model, fid[m.frame_from], fid[m.frame_to], POINT_TOL)
        same_frames.append((k, frames))
        for key in on_body[X]:
            if key[0] == "jp" and key[1] in joints or key[0] == "f" and fid[key[1]] in frames:
                if key in taken:
                    raise DesignError(f"members {taken[key]!r} and {m.name!r} carry the same "
                                      f"point {m.frame_to!r}: expected distinct end points")
                taken[key] = m.name
                group[key] = ("member", k)

    # union–find of groups: locked actuators and 6d closures weld
    parent = {g: g for g in set(group.values())}

    def find(g):
        while parent[g] != g:
            parent[g] = parent[parent[g]]
            g = parent[g]
        return g

    def union(a, b):
        ra, rb = find(a), find(b)
        if ra != rb:
            if rb == ("body", 0):
                ra, rb = rb, ra
            parent[rb] = ra

    actuated = {_joint_id(model, n, "actuator"): n for n in spec.actuated}
    bearing_ids = {_joint_id(model, n, "joint compliance"): n for n in spec.joint_stiffness}
    for n in spec.actuator_stiffness:
        if n not in spec.actuated:
            raise DesignError(f"actuator compliance for {n!r}: expected an actuated joint "
                              f"({', '.join(spec.actuated)})")
    for j, n in actuated.items():
        if n not in spec.actuator_stiffness and j not in bearing_ids:
            union(group[("jp", j)], group[("jc", j)])
    for a, b, kind in spec.closures:
        gap = float(np.linalg.norm(pos[a] - pos[b]))
        if gap > 1e-6:
            raise DesignError(f"closure [{a}, {b}]: the frames are {gap:.3g} m apart at q; "
                              "expected an assembled configuration")
        if str(kind).lower() == "6d":
            union(group[("f", a)], group[("f", b)])

    parts, index = [], {}

    def part_of(key) -> Part:
        root = find(group[key])
        if root not in index:
            index[root] = len(parts)
            parts.append(Part(len(parts), [], base=root == find(("body", 0))))
        return parts[index[root]]

    def at(key) -> tuple:
        p = part_of(key)
        return p.index, p.point(where[key])

    platform = at(("f", spec.platform))           # o first: the master node of its part
    if parts[platform[0]].base:
        raise DesignError(f"platform frame {spec.platform!r} is welded to the base: "
                          "expected a platform that the machine carries")
    releases = []
    for j in range(1, model.njoints):
        name = model.names[j]
        locked = j in actuated and name not in spec.actuator_stiffness
        if find(group[("jp", j)]) == find(group[("jc", j)]):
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
        releases.append(Release(name, at(("jp", j)), at(("jc", j)), where[("jc", j)], axes, free,
                                spring, bearing, R.copy() if bearing is not None else None,
                                motions))
    for a, b, kind in spec.closures:
        if str(kind).lower() != "6d":
            ka, kb = at(("f", a)), at(("f", b))
            if ka[0] != kb[0]:
                releases.append(Release(f"closure {a}–{b}", ka, kb, pos[a], np.eye(3), (4, 5, 6),
                                        {}, motions=tuple((False, e) for e in np.eye(3))))
    beams = []
    for k, m in enumerate(spec.members):
        start = at(("ms", k)) if ("ms", k) in group else at(("f", m.frame_from))
        end = at(end_of.get(k, ("f", m.frame_to)))
        x = pos[m.frame_to] - pos[m.frame_from]
        L = float(np.linalg.norm(x))
        if L < 1e3 * POINT_TOL:
            raise DesignError(f"member {m.name!r} has length {L:.3g} m at q: expected distinct "
                              "end frames")
        beams.append(Beam(m.name, start, end, _segments(m, L),
                          _y_axis(m, x / L, data.oMf[fid[m.frame_from]].rotation)))
    return Layout(parts, releases, beams, platform, _scale(spec, beams, parts),
                  _frame_parts(model, fid, group, span_body, same_frames, find, index))


def _frame_parts(model, fid, group, span_body, same_frames, find, index) -> dict:
    """``{frame id: part index}`` of every frame of the model on a moving part (its masses' part)."""
    named = {f: n for n, f in fid.items()}
    out = {}
    for f in range(len(model.frames)):
        j = int(model.frames[f].parentJoint)
        if f in named:
            g = group[("f", named[f])]
        elif j in span_body:
            g = ("member", span_body[j])
        else:
            g = next((("member", k) for k, frames in same_frames if f in frames), ("body", j))
        root = find(g) if g in group.values() else None
        if root in index:
            out[f] = index[root]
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
