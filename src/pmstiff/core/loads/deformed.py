"""The first-order displacement field of any described mechanism under a wrench, for drawing.

From :meth:`pmstiff.Mechanism.solve` (passive joint motions dq, member deflection twists θ_m at
their ``to`` origins, compliant joints' deflections) every body of the Pinocchio tree gets a
twist T_j = (v, ω) at the world origin, base axes: its supporting joints' motions
(``data.J``·dq) plus the deflections that carry it (docs/format.md 3.1: a member's deflection
moves the body of ``to`` and everything below it; a compliant joint's moves its subtree). A
point X fixed to body j moves by u(X) = v + ω × X; the drawing puts it at X + scale·u(X), as a
finite-element post-processor draws a deformed shape.

A member's centre line from ``a`` (``from``) to ``b`` (``to``) is drawn as the rigid motion of
its clamp (the ``from`` frame's twist, plus the motions of the joints it spans from their
station on) and its own Timoshenko deflection under the wrench it carries
(:func:`pmstiff.core.elasticity.elastic.member_field`). At ``b`` that deflection is θ_m exactly, so the
member's drawn tip is where the ``to`` frame, the joints there and, through the closures, the
platform's points are drawn: limbs meet the platform at any magnification (to round-off).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.spatial import ConvexHull

from ...errors import InputError
from ..elasticity.elastic import member_field, section_axes
from ..kinematics import model as model_mod

_DRAWABLE = 1e30          # m: the largest drawn coordinate (float32 in meshcat, squared in tubes)


@dataclass(frozen=True)
class DeformedMechanism:
    """The drawn geometry of one pose: undeformed (``*0``) and magnified deformed (``*1``), m.

    Attributes:
        scale: the magnification (dimensionless). D: ``(6,)`` platform deformation at o (m, rad).
        origin: ``(3,)`` o, the platform frame's origin. origin1: o drawn (o + scale·(δ)).
        body_twist: ``(njoints, 6)`` each joint body's twist at the world origin, base axes, not
            magnified (m, rad); index 0 is the base (zero).
        joint_names: movable joints (Pinocchio order); joints0/joints1 ``(J, 3)`` their origins.
        frame_names: frames of interest (closures, member ends, platform); frames0/frames1 ``(F, 3)``.
        links0/links1: ``(K, 2, 3)`` rigid link segments (joint origin to joint or frame point).
        members: member names; members0/members1: ``{name: (n, 3)}`` centre lines from ``from`` to ``to``.
        member_wrenches: ``{name: (6,)}`` the wrench each member carries (the load on its ``to`` end
            that deflects it, ``member_wrenches`` of :class:`pmstiff.core.stiffness.cartesian.Solution`) at its ``to``
            origin, base axes (N, N·m), not magnified.
        platform_points: indices into frames/joints of the platform body's points:
            platform0/platform1 ``(P, 3)``, platform_faces ``(T, 3)`` triangles of their hull (may be empty).
        base0: ``(B, 3)`` base joint points (fixed), base_faces ``(T, 3)``.
        size: the mechanism's extent (m), the largest side of its undeformed points' box.
    """

    scale: float
    D: np.ndarray
    origin: np.ndarray
    origin1: np.ndarray
    body_twist: np.ndarray
    joint_names: tuple
    joints0: np.ndarray
    joints1: np.ndarray
    frame_names: tuple
    frames0: np.ndarray
    frames1: np.ndarray
    links0: np.ndarray
    links1: np.ndarray
    members: tuple
    members0: dict
    members1: dict
    member_wrenches: dict
    platform0: np.ndarray
    platform1: np.ndarray
    platform_faces: np.ndarray
    base0: np.ndarray
    base_faces: np.ndarray
    size: float

    def frame(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(undeformed, drawn) ``(3,)`` origin of a frame of interest (m)."""
        k = self.frame_names.index(name)
        return self.frames0[k], self.frames1[k]


def _at_origin(t, p) -> np.ndarray:
    """A twist given at point ``p`` (base axes) as the twist at the world origin."""
    t = np.asarray(t, float)
    return np.r_[t[:3] - np.cross(t[3:], p), t[3:]]


def _moved(T, X) -> np.ndarray:
    """u(X) = v + ω × X of a world-origin twist ``T`` ``(6,)`` at points ``(..., 3)``."""
    return T[:3] + np.cross(T[3:], X)


def hull_faces(points: np.ndarray, tol: float) -> np.ndarray:
    """Triangles ``(T, 3)`` (indices) of the convex hull of ``(P, 3)`` points: a fan over the
    2-D hull when they are coplanar (within ``tol`` m), the 3-D hull's facets otherwise, none
    when they are collinear or fewer than three."""
    P = np.asarray(points, float)
    if len(P) < 3:
        return np.zeros((0, 3), int)
    c = P - P.mean(0)
    _, s, Vt = np.linalg.svd(c)
    if s[1] <= tol:
        return np.zeros((0, 3), int)
    if len(P) >= 4 and s[2] > tol * np.sqrt(len(P)):
        return np.asarray(ConvexHull(P).simplices, int)
    ring = ConvexHull(c @ Vt[:2].T).vertices                 # counter-clockwise in the plane
    return np.array([[ring[0], ring[k], ring[k + 1]] for k in range(1, len(ring) - 1)], int)


def deformed_mechanism(mech, q, wrench, scale: float = 1.0, n: int = 30, solution=None) -> DeformedMechanism:
    """Everything the generic viewer draws, at configuration ``q`` under ``wrench`` at o.

    Args:
        mech: a :class:`pmstiff.Mechanism` with elastic data and a platform frame.
        q: ``(nq,)`` an assembled configuration.
        wrench: ``(6,)`` (N, N·m) at the platform frame's origin, base axes.
        scale: magnification of every displacement (finite, >= 0).
        n: stations per member (>= 2).
        solution: ``mech.solve(q, wrench)`` when already computed.

    Returns:
        the :class:`DeformedMechanism`.

    Raises:
        InputError: bad scale, or a magnified geometry that is not finite (nothing is drawn).
        SingularPoseError, InputError: from :meth:`pmstiff.Mechanism.solve`.
    """
    scale = check_scale(scale)
    q = mech.check_q(q)
    sol = mech.solve(q, wrench) if solution is None else solution
    sh = _Shape(mech, q, sol, scale)
    model, data, nj = sh.model, sh.data, sh.model.njoints
    names = []
    for c in mech.closures:
        names += [c.frame1, c.frame2]
    for m in mech.members:
        names += [m.from_frame, m.to_frame]
    names = tuple(dict.fromkeys(names + [mech.platform_frame]))
    fids = [mech.frame_id(f) for f in names]
    frames0 = np.array([data.oMf[f].translation for f in fids])
    frames1 = np.array([frames0[k] + scale * _moved(sh.frame_twist(f), frames0[k]) for k, f in enumerate(fids)])
    joints0 = np.array([data.oMi[j].translation for j in range(1, nj)]).reshape(-1, 3)
    joints1 = joints0 + scale * np.array([_moved(sh.body[j], joints0[j - 1]) for j in range(1, nj)]).reshape(-1, 3)
    members0, members1, spans, spanned = sh.members(n)
    for k, u_k in spanned.items():
        joints1[k - 1] = joints0[k - 1] + scale * u_k
    welded = sh.welded_to_platform()
    platform0, platform1 = sh.platform_points(welded, joints0, joints1, fids, frames0, frames1)
    base0 = _unique(*[np.array([data.oMi[c].translation for c in range(1, nj) if model.parents[c] == 0])] * 2,
                    sh.tol)[0]
    o = frames0[names.index(mech.platform_frame)]
    every = np.vstack([joints0, frames0, *members0.values()])
    size = float(np.ptp(every, axis=0).max()) or mech.length_scale
    platform_faces = hull_faces(platform0, 1e-6 * size)
    links0, links1 = sh.links(welded if len(platform_faces) else set(), joints1, fids, frames0, spans)
    out = DeformedMechanism(
        scale=scale, D=np.array(sol.D), origin=o, origin1=frames1[names.index(mech.platform_frame)],
        body_twist=sh.body, joint_names=tuple(model.names[j] for j in range(1, nj)), joints0=joints0,
        joints1=joints1, frame_names=names, frames0=frames0, frames1=frames1, links0=links0, links1=links1,
        members=tuple(members0), members0=members0, members1=members1,
        member_wrenches={m.name: np.array(sol.member_wrenches[m.name], float).reshape(6) for m in mech.members},
        platform0=platform0,
        platform1=platform1, platform_faces=platform_faces, base0=base0,
        base_faces=hull_faces(base0, 1e-6 * size), size=size)
    _check_drawable(out, scale)
    return out


class _Shape:
    """The steps of :func:`deformed_mechanism`: every body's first-order twist (its joints'
    motions, the deflections that carry it), then members, platform and rigid links."""

    def __init__(self, mech, q, sol, scale: float) -> None:
        self.mech, self.sol, self.scale = mech, sol, scale
        model, data = self.model, self.data = mech.model, mech.model.createData()
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        Jw, nj, tol = np.array(data.J), model.njoints, 1e-9 * mech.length_scale
        self.tol = tol
        body = self.body = np.zeros((nj, 6))
        for j in range(1, nj):
            cols = np.zeros(model.nv, bool)
            for k in model.supports[j]:
                if k > 0:
                    jm = model.joints[k]
                    cols[jm.idx_v:jm.idx_v + jm.nv] = True
            body[j] = Jw[:, cols] @ sol.dq[cols]
        self.extra: dict[int, np.ndarray] = {}              # frames carried by a same-body member
        self.own = {}                                        # each member's θ at the world origin
        for m in mech.members:
            fa, fb = mech.frame_id(m.from_frame), mech.frame_id(m.to_frame)
            joints, frames = model_mod.carried_by_member(model, fa, fb, tol)
            T0 = self.own[m.name] = _at_origin(sol.member_twists[m.name], data.oMf[fb].translation)
            for j in joints:
                body[j] += T0
            for f in frames:
                self.extra[f] = self.extra.get(f, 0.0) + T0
        for name in mech.joint_stiffness:
            jid = int(model.getJointId(name))
            T0 = _at_origin(sol.joint_twists[name], data.oMi[jid].translation)
            for j in model_mod.subtree(model, jid):
                body[j] += T0

    def frame_twist(self, fid: int) -> np.ndarray:
        return self.body[int(self.model.frames[fid].parentJoint)] + self.extra.get(fid, 0.0)

    def members(self, n: int):
        """(members0, members1, spans, spanned joints' motions): each member clamped at ``from``, the
        spanned joints' motions from their stations on, plus its own deflection."""
        mech, model, data, body, sol = self.mech, self.model, self.data, self.body, self.sol
        members0, members1, spans, spanned = {}, {}, [], {}
        for m in mech.members:
            fa, fb = mech.frame_id(m.from_frame), mech.frame_id(m.to_frame)
            a, b = data.oMf[fa].translation.copy(), data.oMf[fb].translation.copy()
            R = section_axes(m, a[None], b[None], data.oMf[fa].rotation[None], mech.length_scale,
                             mech.description.source)[0]
            w = sol.member_wrenches[m.name]
            x, X, u_own, _ = member_field(a, b, R, m.segments, m.material, w[:3], w[3:], n)
            L, e = x[-1], (b - a) / x[-1]
            ja, jb = int(model.frames[fa].parentJoint), int(model.frames[fb].parentJoint)
            between = [int(k) for k in model.supports[jb] if k > 0 and k not in set(model.supports[ja])]
            T_a, own_m = self.frame_twist(fa), self.own[m.name]
            steps, prev = [], body[ja]
            for k in between:
                Bk = body[k] - (own_m if k == jb and ja != jb else 0.0)
                steps.append((float(np.clip((data.oMi[k].translation - a) @ e, 0.0, L)), Bk - prev))
                prev = Bk
            # What the spanned joints do not explain (frames carried by same-body members): spread along x.
            gap = (self.frame_twist(fb) - own_m) - (T_a + prev - body[ja])

            def rigid(xs, T_a=T_a, gap=gap, steps=steps, L=L):
                out = np.tile(T_a, (len(xs), 1)) + (xs / L)[:, None] * gap
                for s_k, dT in steps:
                    out[xs >= s_k - 1e-12 * L] += dT
                return out

            u = np.array([_moved(T, p) for T, p in zip(rigid(x), X)]) + u_own
            # A spanned joint's origin moves with the member's section at its station, not with the
            # deflection twist that moves its body as a whole (that is the motion at `to`).
            for k, (s_k, _) in zip(between, steps):
                if k not in spanned:
                    X_k = data.oMi[k].translation
                    _, c_k, u_k, th_k = member_field(a, b, R, m.segments, m.material, w[:3], w[3:], stations=[s_k])
                    spanned[k] = _moved(rigid(np.array([s_k]))[0], X_k) + u_k[0] + np.cross(th_k[0], X_k - c_k[0])
            members0[m.name], members1[m.name] = X, X + self.scale * u
            spans.append((a, b))
        return members0, members1, spans, spanned

    def welded_to_platform(self) -> set:
        """The platform's body and the bodies welded to it by 6d closures."""
        mech, model = self.mech, self.model
        welded = {int(model.frames[mech.frame_id(mech.platform_frame)].parentJoint)}
        pairs = [(int(model.frames[mech.frame_id(c.frame1)].parentJoint),
                  int(model.frames[mech.frame_id(c.frame2)].parentJoint)) for c in mech.closures if c.kind == "6d"]
        for _ in pairs:
            welded |= {j2 for j1, j2 in pairs if j1 in welded} | {j1 for j1, j2 in pairs if j2 in welded}
        return welded

    def platform_points(self, welded, joints0, joints1, fids, frames0, frames1):
        """The platform's points (joint origins, joints on it, frames of interest), before and after."""
        model, nj = self.model, self.model.njoints
        pts0 = [joints0[j - 1] for j in sorted(welded) if j > 0]
        pts1 = [joints1[j - 1] for j in sorted(welded) if j > 0]
        for c in range(1, nj):
            if model.parents[c] in welded:
                pts0.append(joints0[c - 1])
                pts1.append(joints0[c - 1] + self.scale * _moved(self.body[model.parents[c]], joints0[c - 1]))
        for k, f in enumerate(fids):
            if int(model.frames[f].parentJoint) in welded:
                pts0.append(frames0[k])
                pts1.append(frames1[k])
        return _unique(np.array(pts0), np.array(pts1), self.tol)

    def links(self, skip, joints1, fids, frames0, spans):
        """Rigid links: per body (not those in ``skip``, drawn as a hull), its joint origin to its
        children's joint origins and frame points, before and after."""
        model, data, nj, tol = self.model, self.data, self.model.njoints, self.tol
        links0, links1 = [], []
        for j in range(1, nj):
            if j in skip:
                continue
            p = data.oMi[j].translation
            ends = [(data.oMi[c].translation, self.body[j]) for c in range(1, nj) if model.parents[c] == j]
            ends += [(frames0[k], self.frame_twist(f)) for k, f in enumerate(fids)
                     if int(model.frames[f].parentJoint) == j]
            for X, T in ends:
                if np.linalg.norm(X - p) <= tol or any(_on_segment(p, a, b, tol) and _on_segment(X, a, b, tol)
                                                        for a, b in spans):
                    continue
                links0.append([p, X])
                links1.append([joints1[j - 1], X + self.scale * _moved(T, X)])
        return np.array(links0).reshape(-1, 2, 3), np.array(links1).reshape(-1, 2, 3)


def _check_drawable(out: DeformedMechanism, scale: float) -> None:
    """meshcat draws float32 vertices and the tubes square lengths: beyond 1e30 m is not drawable."""
    drawn = [out.joints1, out.frames1, out.links1, out.platform1, out.origin1, *out.members1.values()]
    with np.errstate(all="ignore"):
        ok = all(np.isfinite(v).all() and (np.abs(v) <= _DRAWABLE).all() for v in drawn) \
            and np.isfinite(scale * out.body_twist).all() and (np.abs(scale * out.body_twist) <= _DRAWABLE).all()
    if not ok:
        raise InputError(f"scale = {scale:g}: the magnified deformation is not finite (drawn coordinates "
                         f"beyond {_DRAWABLE:g} m); expected a smaller magnification")


def _on_segment(X, a, b, tol: float) -> bool:
    """Whether X lies on the segment a–b (within ``tol`` m)."""
    e = b - a
    t = np.clip((X - a) @ e / (e @ e), 0.0, 1.0)
    return float(np.linalg.norm(a + t * e - X)) <= tol


def _unique(P0: np.ndarray, P1: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Drop points of ``P0`` that repeat an earlier one (within ``tol``), with their ``P1``."""
    keep = [k for k in range(len(P0)) if all(np.linalg.norm(P0[k] - P0[i]) > tol for i in range(k))]
    return P0[keep].reshape(-1, 3), P1[keep].reshape(-1, 3)


def auto_scale(mech, q, wrench, fraction: float = 0.1, max_turn: float = 0.2, solution=None) -> float:
    """A magnification drawing the largest displacement as ``fraction`` of the mechanism's size and
    no body turned by more than ``max_turn`` (rad), rounded down to 1, 2 or 5 × 10ᵏ (1 when
    nothing moves)."""
    sol = mech.solve(q, wrench) if solution is None else solution
    # The field is linear in the load: measure it for the wrench scaled to max |component| = 1, so
    # that a huge load still gets a (tiny) drawable magnification.
    c = float(np.abs(np.asarray(wrench, float)).max())
    if not c > 0:
        return 1.0
    per = lambda d: {k: v / c for k, v in d.items()}
    sol = dataclasses.replace(sol, D=sol.D / c, dq=sol.dq / c, member_twists=per(sol.member_twists),
                              member_wrenches=per(sol.member_wrenches), joint_twists=per(sol.joint_twists),
                              joint_wrenches=per(sol.joint_wrenches), actuator_forces=per(sol.actuator_forces),
                              energy=sol.energy / c**2)
    unit = deformed_mechanism(mech, q, np.asarray(wrench, float) / c, 1.0, 2, sol)
    moved = max(float(np.abs(unit.joints1 - unit.joints0).max(initial=0.0)),
                float(np.abs(unit.frames1 - unit.frames0).max(initial=0.0)))
    if not moved > 0:
        return 1.0
    turn = float(np.linalg.norm(unit.body_twist[:, 3:], axis=-1).max())
    # X + scale·u stretches a body turned by scale·|ω| by √(1 + (scale·|ω|)²): keep turns ≤ max_turn.
    raw = min(fraction * unit.size / moved, max_turn / turn if turn > 0 else np.inf) / c
    k = 10.0 ** np.floor(np.log10(raw))
    return float(max([m * k for m in (1.0, 2.0, 5.0) if m * k <= raw] or [raw]))


def check_scale(scale) -> float:
    """A drawing magnification: a finite number >= 0. Raises: InputError."""
    try:
        value = float(scale)
    except (TypeError, ValueError):
        raise InputError(f"scale = {scale!r}: expected a finite number >= 0") from None
    if not (np.isfinite(value) and value >= 0):
        raise InputError(f"scale = {scale!r}: expected a finite number >= 0")
    return value
