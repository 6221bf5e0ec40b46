"""The screw view, for machines whose limbs are serial chains from the base to the platform.

A limb is the chain from the root to the platform frame, or to a closure frame that is not on
the platform's body. Its passive twists at o (the platform frame's origin, base axes) are its
joint columns of the frame Jacobian moved to o, the actuators left out (locked), plus three
rotations about the closure point for a ``3d`` closure. The wrenches it can transmit are those
reciprocal to them, W ``(6, k)``; its compliance in that basis is

    C_L = Wᵀ·(Σ members' compliances at o + Σ compliant joints' + t_a·t_aᵀ/k_a)·W,

and K_M = Σ W·C_L⁻¹·Wᵀ (paper Eqs. 11, 16, 21 in general). Every element of a limb carries the
whole limb wrench (a serial chain), which is why a limb must have its own members.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ..elasticity.elastic import member_compliance, section_axes
from ..kinematics import model as model_mod
from ..spatial.screws import reciprocal_wrenches, twist_transport
from .stacked import complement, spd_solve


@dataclass(frozen=True)
class LimbWrenches:
    """One serial limb at one pose: its wrench basis and compliance.

    ``name``: the limb's end frame; ``joints``: its joints, base first; ``W`` ``(6, k)`` orthonormal
    wrenches at o, base axes; ``C`` ``(k, k)`` its compliance Wᵀ·C_chain·W (m/N, 1/N, rad/(N·m)).
    """

    name: str
    joints: tuple[str, ...]
    W: np.ndarray
    C: np.ndarray


@dataclass(frozen=True)
class _Limb:
    name: str
    joints: tuple[int, ...]
    passive_v: np.ndarray            # velocity columns of its passive joints
    closure_point: int | None        # frame index (in the layout) of a 3d closure point
    members: tuple                   # (member, k_from, k_to)
    comp_joints: tuple               # (joint name, joint id, K)
    comp_actuators: tuple            # (v column, k)


class LimbLayout:
    """The limbs of a mechanism, checked serial; raises InputError when they are not."""

    def __init__(self, mech) -> None:
        model, src = mech.model, mech.description.source
        if mech.platform_frame is None:
            raise InputError(f"{src}: no key `platform`; expected the platform frame for the limb view")
        self.mech = mech
        pj = int(model.frames[mech.frame_id(mech.platform_frame)].parentJoint)
        ends = [(mech.platform_frame, None)]
        for c in mech.closures:
            j1, j2 = (int(model.frames[mech.frame_id(f)].parentJoint) for f in (c.frame1, c.frame2))
            if (j1 == pj) == (j2 == pj):
                raise InputError(f"{src}: closure [{c.frame1}, {c.frame2}] does not join a limb to the platform "
                                 f"body; the limb view needs serial limbs from the base to the platform")
            other = c.frame2 if j1 == pj else c.frame1
            ends.append((other, c.kind))
        frames = []
        chains = []
        for name, _kind in ends:
            fid = mech.frame_id(name)
            chains.append(set(model_mod.chain_of(model, int(model.frames[fid].parentJoint))))
            frames.append(fid)
        for a in range(len(chains)):
            for b in range(a + 1, len(chains)):
                if chains[a] & chains[b]:
                    raise InputError(f"{src}: limbs to {ends[a][0]!r} and {ends[b][0]!r} share joints; the limb "
                                     "view needs serial limbs that meet only at the base and the platform")
        idx = {}
        for m in mech.members:
            for f in (m.from_frame, m.to_frame):
                idx.setdefault(mech.frame_id(f), None)
        for fid in frames:
            idx.setdefault(fid, None)
        idx.setdefault(mech.frame_id(mech.platform_frame), None)
        self.frames = tuple(idx)
        pos = {fid: k for k, fid in enumerate(self.frames)}
        self.k_platform = pos[mech.frame_id(mech.platform_frame)]
        act_v = dict(zip(mech.actuators, mech.linkage.actuator_v))
        owner = lambda j: next((k for k, ch in enumerate(chains) if j in ch), None)
        members = [[] for _ in ends]
        for m in mech.members:
            jf = int(model.frames[mech.frame_id(m.from_frame)].parentJoint)
            jt = int(model.frames[mech.frame_id(m.to_frame)].parentJoint)
            k = owner(jt)
            if k is None or (jf == jt == pj and k == 0 and jf != 0 and len(ends) > 1):
                raise InputError(f"{src}: member {m.name!r} is not inside one limb (a flexible platform or base "
                                 "part), so the screw view cannot take it")
            members[k].append((m, pos[mech.frame_id(m.from_frame)], pos[mech.frame_id(m.to_frame)]))
        comp_j = [[] for _ in ends]
        for name, K in mech.joint_stiffness.items():
            jid = int(model.getJointId(name))
            k = owner(jid)
            if k is None:
                raise InputError(f"{src}: compliant joint {name!r} is in no limb")
            comp_j[k].append((name, jid, K))
        comp_a = [[] for _ in ends]
        for a, k_a in mech.actuator_stiffness.items():
            comp_a[owner(int(model.getJointId(a)))].append((int(act_v[a]), k_a))
        rigid = set(int(v) for v in act_v.values())
        self.limbs = []
        for k, ((name, kind), chain) in enumerate(zip(ends, chains)):
            cols = [c for j in sorted(chain) for c in range(model.joints[j].idx_v,
                                                            model.joints[j].idx_v + model.joints[j].nv)]
            cols = np.array([c for c in cols if c not in rigid], int)
            self.limbs.append(_Limb(name, tuple(sorted(chain)), cols, pos[frames[k]] if kind == "3d" else None,
                                    tuple(members[k]), tuple(comp_j[k]), tuple(comp_a[k])))
            if not (members[k] or comp_j[k] or comp_a[k]):
                raise InputError(f"{src}: the limb to {name!r} has no member or compliance (rigid); the limb "
                                 "view needs every limb elastic")
        self.joint_ids = tuple(sorted({jid for lb in self.limbs for _, jid, _ in lb.comp_joints}))
        self.round = all(sec.round for m in mech.members for _, sec in m.segments)
        self.length = mech.length_scale
        self.v_scale = mech.linkage.v_scale

    def parts(self, qs: np.ndarray):
        """Per limb ``(T (N, 6, k) passive twists at o, C (N, 6, 6) compliance at o)``."""
        mech = self.mech
        fb = mech.linkage.frame_batch(qs, self.frames, True, self.joint_ids, frame_jacobians=False,
                               rotations=not self.round)
        o = fb.p[:, self.k_platform]
        N = len(o)
        J_o = twist_transport(o) @ fb.J_world                    # every joint's twist at o, base axes
        out = []
        for lb in self.limbs:
            T = J_o[:, :, lb.passive_v]
            if lb.closure_point is not None:
                rot = np.zeros((N, 6, 3))
                rot[:, 3:] = np.eye(3)
                T = np.concatenate([T, twist_transport(o - fb.p[:, lb.closure_point]) @ rot], -1)
            C = np.zeros((N, 6, 6))
            for m, ka, kb in lb.members:
                a, b = fb.p[:, ka], fb.p[:, kb]
                axes = section_axes(m, a, b, None if self.round else fb.R[:, ka], self.length,
                                    mech.description.source)
                C += member_compliance(a, b, o, axes, m.segments, m.material,
                                       f"{mech.description.source}: member {m.name!r}")
            for _, jid, K in lb.comp_joints:
                kj = self.joint_ids.index(jid)
                axes = np.flatnonzero(np.isfinite(np.diag(K)))
                R = fb.joint_R[:, kj]
                Rb = np.zeros((N, 6, 6))
                Rb[:, :3, :3] = R
                Rb[:, 3:, 3:] = R
                Rb = Rb[:, :, axes]
                Xj = twist_transport(o - fb.joint_p[:, kj]) @ Rb
                C += Xj @ np.linalg.inv(K[np.ix_(axes, axes)]) @ np.swapaxes(Xj, -1, -2)
            for col, k_a in lb.comp_actuators:
                t = J_o[:, :, col]
                C += t[:, :, None] * t[:, None, :] / k_a
            out.append((T, C))
        return out


    def stiffness(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """K_M = Σ W·(Wᵀ·C·W)⁻¹·Wᵀ ``(N, 6, 6)`` and ``(N,)`` True where every limb's passive twists
        had full rank and its C_L was positive definite (elsewhere K is not valid: the caller uses the energy
        method, which also tells a limb rigid against a wrench)."""
        N = len(qs)
        K = np.zeros((N, 6, 6))
        ok = np.ones(N, bool)
        rows = np.array([1 / self.length] * 3 + [1.0] * 3)
        for lb, (T, C) in zip(self.limbs, self.parts(qs)):
            k = T.shape[-1]
            if k >= 6:              # rank-deficient by construction (idle motions): energy method
                return K, np.zeros(N, bool)
            scale = np.concatenate([self.v_scale[lb.passive_v], np.ones(k - len(lb.passive_v))])
            Ws, good = complement(T * rows[:, None] * scale)
            W = Ws * rows[:, None]                               # reciprocal to T: Wᵀ·T = Wsᵀ·D·T = 0
            CL = np.swapaxes(W, -1, -2) @ C @ W
            CL = np.where(good[:, None, None], CL, np.eye(6 - k))
            X = spd_solve(CL, np.swapaxes(W, -1, -2))
            K += W @ X
            ok &= good & np.isfinite(X).all((1, 2))     # C_L not positive definite: a rigid limb, the energy method
        return K, ok


def limb_layout(mech) -> LimbLayout:
    cached = mech.__dict__.get("_limb_layout")
    if cached is None:
        cached = mech.__dict__["_limb_layout"] = LimbLayout(mech)
    return cached


def limb_wrenches(mech, q: np.ndarray) -> list[LimbWrenches]:
    """Per serial limb, W ``(6, k)`` and C ``(k, k)`` at configuration ``q`` ``(nq,)``.

    Raises:
        InputError: the limbs are not serial chains with their own members.
    """
    lay = limb_layout(mech)
    out = []
    for lb, (T, C) in zip(lay.limbs, lay.parts(q[None])):
        W = reciprocal_wrenches(T[0])
        CL = W.T @ C[0] @ W
        out.append(LimbWrenches(lb.name, tuple(mech.model.names[j] for j in lb.joints), W, (CL + CL.T) / 2))
    return out
