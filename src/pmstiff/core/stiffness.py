"""The stiffness of any described mechanism: virtual joints, frame Jacobians, energy reduction.

Every member is a virtual 6-D joint at its ``to`` frame (twist at that origin, base axes), with
the stiffness K = C⁻¹ of its Timoshenko compliance clamped at ``from``; every compliant joint a
6-D virtual joint at the joint origin in the joint frame (its rigid axes left out); a compliant
actuator keeps its joint velocity with energy ½·k·δq². A deflection moves the frames it carries
(docs/format.md 3.1) by the twist moved to each frame's origin. K_M then follows from
:func:`pmstiff.core.energy.reduce`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, SingularPoseError
from .conditioning import SINGULAR_CONDITION, balanced_condition
from .elastic import member_compliance, section_axes, twist_transport
from .energy import reduce
from . import model as model_mod
from .screws import check_wrench


@dataclass(frozen=True)
class Solution:
    """The linear solution under a wrench at o (batch-first; ``N`` poses).

    Attributes:
        D: ``(N, 6)`` platform deformation at o, base axes (m, rad).
        dq: ``(N, nv)`` joint motions (passive joints and compliant actuators; rigid actuators 0).
        member_twists: ``{name: (N, 6)}`` each member's deflection twist at its ``to`` origin.
        member_wrenches: ``{name: (N, 6)}`` the wrench each member carries, at its ``to`` origin
            (N, N·m), K·θ.
        joint_twists, joint_wrenches: ``{joint: (N, 6)}`` compliant joints' deflection and load at
            the joint origin, base axes.
        actuator_forces: ``{actuator: (N,)}`` force | torque in each compliant actuator.
        energy: ``(N,)`` strain energy ½·Wᵀ·D (J).
    """

    D: np.ndarray
    dq: np.ndarray
    member_twists: dict
    member_wrenches: dict
    joint_twists: dict
    joint_wrenches: dict
    actuator_forces: dict
    energy: np.ndarray


class StiffnessModel:
    """The configuration-independent layout of a mechanism's elastic problem."""

    def __init__(self, mech) -> None:
        self.mech = mech
        model = mech.model
        if not mech.has_elastic:
            raise InputError(mech.describe_missing_elastic())
        if mech.platform_frame is None:
            raise InputError(f"{mech.description.source}: no key `platform`; expected the platform frame "
                             "(K_M is given at its origin)")
        L = self.length = mech.length_scale
        self.platform = mech.frame_id(mech.platform_frame)
        frames = list(mech._kin_frames)
        for m in mech.members:
            for name in (m.from_frame, m.to_frame):
                frames.append(mech.frame_id(name))
        self.frames = tuple(dict.fromkeys(frames + [self.platform]))
        idx = {fid: k for k, fid in enumerate(self.frames)}
        self.k_platform = idx[self.platform]
        self.closure_rows = [(idx[mech.frame_id(c.frame1)], idx[mech.frame_id(c.frame2)], c.kind)
                             for c in mech.closures]
        # Joint velocity unknowns: every velocity but the rigid actuators'.
        act_v = dict(zip(mech.actuators, mech.actuator_v))
        rigid = [act_v[a] for a in mech.actuators if a not in mech.actuator_stiffness]
        self.joint_cols = np.setdiff1d(np.arange(model.nv), rigid)
        col_scale = [mech._v_scale[self.joint_cols]]
        elastic = [np.isin(self.joint_cols, [act_v[a] for a in mech.actuator_stiffness])]
        self.act_k = [(a, int(np.searchsorted(self.joint_cols, act_v[a])), k)
                      for a, k in mech.actuator_stiffness.items()]
        n = len(self.joint_cols)
        tol = 1e-9 * L
        self.member_blocks = []          # (member, k_from, k_to, first column, carried (F,) mask)
        for m in mech.members:
            fa, fb = mech.frame_id(m.from_frame), mech.frame_id(m.to_frame)
            carried = model_mod.carried_by_member(model, fa, fb, tol)
            mask = np.array([model_mod.is_carried(model, carried, f) for f in self.frames])
            self.member_blocks.append((m, idx[fa], idx[fb], n, mask))
            n += 6
            col_scale.append(np.array([L, L, L, 1.0, 1.0, 1.0]))
            elastic.append(np.ones(6, bool))
        self.joint_blocks = []           # (joint name, joint id, axes kept, K local, first column, mask)
        self.joint_ids = []
        for name, K in mech.joint_compliances.items():
            jid = int(model.getJointId(name))
            axes = np.flatnonzero(np.isfinite(np.diag(K)))
            subtree = model_mod.subtree(model, jid)
            mask = np.array([int(model.frames[f].parentJoint) in subtree for f in self.frames])
            self.joint_blocks.append((name, len(self.joint_ids), axes, K[np.ix_(axes, axes)], n, mask))
            self.joint_ids.append(jid)
            n += len(axes)
            col_scale.append(np.where(axes < 3, L, 1.0))
            elastic.append(np.ones(len(axes), bool))
        self.n = n
        self.col_scale = np.concatenate(col_scale)
        self.elastic = np.concatenate(elastic)
        # Closure rows: 6d = (linear, angular), 3d = linear only; linear rows per unit length.
        self.row_scale = np.array([r for _, _, kind in self.closure_rows
                                   for r in ([1 / L] * 3 + ([1.0] * 3 if kind == "6d" else []))])

    # -- assembly of the matrices -------------------------------------------------------------------
    def _matrices(self, qs: np.ndarray):
        mech = self.mech
        fb = mech._frame_batch(qs, self.frames, True, tuple(self.joint_ids))
        N, F = fb.p.shape[:2]
        J = np.zeros((N, F, 6, self.n))
        J[..., :len(self.joint_cols)] = fb.J[..., self.joint_cols]
        H = np.zeros((N, self.n, self.n))
        for _, col, k in self.act_k:
            H[:, col, col] = k
        comp = {}
        for m, ka, kb, c0, mask in self.member_blocks:
            a, b = fb.p[:, ka], fb.p[:, kb]
            C = member_compliance(a, b, b, self._section_axes(m, a, b, fb.R[:, ka]), m.segments, m.material)
            comp[m.name] = C
            H[:, c0:c0 + 6, c0:c0 + 6] = np.linalg.inv(C)
            J[:, mask, :, c0:c0 + 6] = twist_transport(fb.p[:, mask] - b[:, None])
        for name, kj, axes, K, c0, mask in self.joint_blocks:
            R = fb.joint_R[:, kj]
            X = np.zeros((N, 6, 6))
            X[:, :3, :3] = R
            X[:, 3:, 3:] = R
            basis = X[:, :, axes]                        # local axes in base coordinates
            k = len(axes)
            H[:, c0:c0 + k, c0:c0 + k] = K
            J[:, mask, :, c0:c0 + k] = twist_transport(fb.p[:, mask] - fb.joint_p[:, kj, None]) @ basis[:, None]
        rows = []
        for k1, k2, kind in self.closure_rows:
            D = J[:, k1] - J[:, k2]
            rows.append(D if kind == "6d" else D[:, :3])
        Jc = np.concatenate(rows, 1) if rows else np.zeros((N, 0, self.n))
        return Jc, J[:, self.k_platform], H, fb, comp

    def _section_axes(self, m, a, b, R_from) -> np.ndarray:
        return section_axes(m, a, b, R_from, self.length, self.mech.description.source)

    # -- public computations --------------------------------------------------------------------------
    def _batch(self, q):
        q = np.asarray(self.mech._check_q(q, batch=True), float)
        return q.reshape(-1, self.mech.model.nq), q.ndim == 1

    def _reduce(self, qs, on_invalid: str = "raise"):
        """The energy method: (Reduced, K, bad, member compliances)."""
        if len(qs) == 0:
            return reduce(*(np.zeros((0,) + s) for s in ((0, self.n), (6, self.n), (self.n, self.n))),
                          self.elastic, self.col_scale, self.row_scale, self.length), \
                np.zeros((0, 6, 6)), np.zeros(0, bool), {}
        Jc, Je, H, fb, comp = self._matrices(qs)
        red = reduce(Jc, Je, H, self.elastic, self.col_scale, self.row_scale, self.length)
        C = red.C_M
        cond_c = balanced_condition(C)
        bad = red.mobile | ~(cond_c <= SINGULAR_CONDITION)
        K = np.linalg.inv(np.where(bad[:, None, None], np.eye(6), C))
        cond = balanced_condition(K)
        bad |= ~(cond <= SINGULAR_CONDITION)
        if bad.any() and on_invalid == "raise":
            i = int(np.flatnonzero(bad)[0])
            if red.mobile[i]:
                why = ("the locked mechanism keeps a mobility: a motion of its passive joints moves the "
                       "platform without deflecting any member or compliant joint")
            else:
                why = (f"K_M is singular: balanced condition number {max(cond[i], cond_c[i]):.3g} > "
                       f"{SINGULAR_CONDITION:g} (a singular pose, or a platform direction in which no "
                       "member or compliance deforms)")
            raise SingularPoseError(f"{self.mech.name}: configuration {i} of the batch: {why}")
        return red, K, bad, comp

    @functools.cached_property
    def limbs(self):
        """The serial-limb layout (fast screw view), or ``None`` when the limbs are not serial."""
        from .limbs import LimbLayout
        try:
            return LimbLayout(self.mech)
        except InputError:
            return None

    def _evaluate(self, qs, on_invalid: str, method: str, want_C: bool):
        """(K ``(N, 6, 6)``, C or ``None``, bad ``(N,)``) by the screw view where it applies."""
        if method not in ("auto", "energy", "limbs"):
            raise InputError(f"method = {method!r}: expected 'auto', 'energy' or 'limbs'")
        if on_invalid not in ("raise", "nan"):
            raise InputError(f"on_invalid = {on_invalid!r}: expected 'raise' or 'nan'")
        N = len(qs)
        if method == "limbs" and self.limbs is None:
            from .limbs import LimbLayout
            LimbLayout(self.mech)                       # raises the reason
        if method != "energy" and self.limbs is not None:
            K, ok = self.limbs.stiffness(qs)
        else:
            K, ok = np.zeros((N, 6, 6)), np.zeros(N, bool)
        C = None
        bad = np.zeros(N, bool)
        if ok.all():
            bad = ~(balanced_condition(K) <= SINGULAR_CONDITION)
            if want_C:
                C = np.linalg.inv(np.where(bad[:, None, None], np.eye(6), K))
        else:
            # The energy method for the poses the screw view cannot take (rank-deficient limbs).
            red, K_e, bad_e, _ = self._reduce(qs[~ok], on_invalid)
            K[~ok] = K_e
            bad[~ok] = bad_e
            if ok.any():
                bad[ok] = ~(balanced_condition(K[ok]) <= SINGULAR_CONDITION)
            if want_C:
                C = np.empty((N, 6, 6))
                C[~ok] = red.C_M
                C[ok] = np.linalg.inv(np.where(bad[ok][:, None, None], np.eye(6), K[ok]))
        if bad.any() and on_invalid == "raise":
            i = int(np.flatnonzero(bad)[0])
            cond = float(balanced_condition(K[i]))
            raise SingularPoseError(f"{self.mech.name}: configuration {i} of the batch: K_M is singular: "
                                    f"balanced condition number {cond:.3g} > {SINGULAR_CONDITION:g} (a singular "
                                    "pose, or a platform direction in which no member or compliance deforms)")
        K = np.where(bad[:, None, None], np.nan, (K + np.swapaxes(K, -1, -2)) / 2)
        if C is not None:
            C = np.where(bad[:, None, None], np.nan, (C + np.swapaxes(C, -1, -2)) / 2)
        return K, C, bad

    def stiffness(self, q, on_invalid: str = "raise", method: str = "auto") -> np.ndarray:
        qs, single = self._batch(q)
        K = self._evaluate(qs, on_invalid, method, False)[0]
        return K[0] if single else K

    def compliance(self, q, on_invalid: str = "raise", method: str = "auto") -> np.ndarray:
        qs, single = self._batch(q)
        C = self._evaluate(qs, on_invalid, method, True)[1]
        return C[0] if single else C

    def deformation(self, q, wrench, on_invalid: str = "raise", method: str = "auto") -> np.ndarray:
        qs, single = self._batch(q)
        w = np.broadcast_to(check_wrench(wrench), (len(qs), 6))
        C = self._evaluate(qs, on_invalid, method, True)[1]
        D = np.einsum("nij,nj->ni", C, w)
        return D[0] if single else D

    def stiffness_index(self, q, wrench, on_invalid: str = "raise", method: str = "auto"):
        qs, single = self._batch(q)
        w = np.broadcast_to(check_wrench(wrench), (len(qs), 6))
        if not (np.abs(w) > 0).any(-1).all():
            raise InputError("wrench is zero: expected a non-zero load for the stiffness index")
        C = self._evaluate(qs, on_invalid, method, True)[1]
        kappa = 1.0 / np.einsum("ni,nij,nj->n", w, C, w)
        return float(kappa[0]) if single else kappa

    def solve(self, q, wrench) -> Solution:
        qs, single = self._batch(q)
        w = np.broadcast_to(check_wrench(wrench), (len(qs), 6)).astype(float)
        red, _, _, comp = self._reduce(qs, "raise")
        x = red.motions(w)
        D = np.einsum("nij,nj->ni", red.C_M, w)
        dq = np.zeros((len(qs), self.mech.model.nv))
        dq[:, self.joint_cols] = x[:, :len(self.joint_cols)]
        mt, mw = {}, {}
        for m, _, _, c0, _ in self.member_blocks:
            theta = x[:, c0:c0 + 6]
            mt[m.name] = theta
            mw[m.name] = np.linalg.solve(comp[m.name], theta[..., None])[..., 0]
        jt, jw = {}, {}
        if self.joint_blocks:
            fb = self.mech._frame_batch(qs, (), False, tuple(self.joint_ids))
        for name, kj, axes, K, c0, _ in self.joint_blocks:
            k = len(axes)
            local = np.zeros((len(qs), 6))
            local[:, axes] = x[:, c0:c0 + k]
            load = np.zeros((len(qs), 6))
            load[:, axes] = x[:, c0:c0 + k] @ K.T
            R = fb.joint_R[:, kj]
            rot = lambda v: np.concatenate([np.einsum("nij,nj->ni", R, v[:, :3]),  # noqa: E731
                                            np.einsum("nij,nj->ni", R, v[:, 3:])], -1)
            jt[name], jw[name] = rot(local), rot(load)
        forces = {a: k * x[:, col] for a, col, k in self.act_k}
        energy = 0.5 * np.einsum("ni,ni->n", w, D)
        if single:
            pick = lambda d: {k: v[0] for k, v in d.items()}                      # noqa: E731
            return Solution(D[0], dq[0], pick(mt), pick(mw), pick(jt), pick(jw), pick(forces), energy[0])
        return Solution(D, dq, mt, mw, jt, jw, forces, energy)


def member_summary(mech, member, q) -> str:
    """Length and elementary stiffnesses of a member at ``q``: EA/L, 3EI/L³ (tip), GJ/L."""
    a = mech.placement(member.from_frame, q).translation
    b = mech.placement(member.to_frame, q).translation
    L = float(np.linalg.norm(b - a))
    sec = member.segments[0][1]
    E, G = member.material.E, member.material.G
    stepped = " (first segment's section)" if len(member.segments) > 1 else ""
    return (f"length {L * 1e3:.4g} mm{stepped}: axial EA/L = {E * sec.A / L:.4g} N/m, bending 3EI/L^3 = "
            f"{3 * E * sec.Iy / L**3:.4g} / {3 * E * sec.Iz / L**3:.4g} N/m (about y / z), "
            f"torsion GJ/L = {G * sec.J / L:.4g} N·m/rad")

