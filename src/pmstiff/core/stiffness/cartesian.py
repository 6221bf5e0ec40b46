"""The stiffness of any described mechanism: virtual joints, frame Jacobians, energy reduction.

Every member is a virtual 6-D joint at its ``to`` frame (twist at that origin, base axes), with
the stiffness K = C⁻¹ of its Timoshenko compliance clamped at ``from``; every compliant joint a
6-D virtual joint at the joint origin in the joint frame (its rigid axes left out); a compliant
actuator keeps its joint velocity with energy ½·k·δq². A deflection moves the frames it carries
(docs/format.md 3.1) by the twist moved to each frame's origin. K_M then follows from
:func:`pmstiff.core.stiffness.energy.reduce`.
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass

import numpy as np

from ...errors import InputError, PmStiffWarning, SingularPoseError
from ..elasticity.elastic import member_compliance, section_axes
from ..kinematics import compiled_closure
from ..kinematics import model as model_mod
from ..spatial.screws import twist_transport, wrench_rows
from . import compiled_stiffness, energy_rows
from .conditioning import SINGULAR_CONDITION, balanced_condition
from .energy import dense_blocks, reduce, rigid_directions, stiffness_only
from .limbs import LimbLayout, limb_layout
from .stacked import spd_solve

CHUNK = 512               # poses per pass of the batched linear algebra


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

    def __init__(self, mech, extra_frames: tuple[int, ...] = ()) -> None:
        self.mech = mech
        model = mech.model
        if not mech.has_elastic:
            raise InputError(mech.describe_missing_elastic())
        if mech.platform_frame is None:
            raise InputError(f"{mech.description.source}: no key `platform`; expected the platform frame "
                             "(K_M is given at its origin)")
        L = self.length = mech.length_scale
        self.platform = mech.frame_id(mech.platform_frame)
        frames = list(mech.linkage.kin_frames)
        for m in mech.members:
            for name in (m.from_frame, m.to_frame):
                frames.append(mech.frame_id(name))
        # extra_frames: frames whose twists are wanted besides (the mass model's, pmstiff.core.loads.inertia).
        self.frames = tuple(dict.fromkeys(frames + [self.platform] + list(extra_frames)))
        idx = {fid: k for k, fid in enumerate(self.frames)}
        self.k_platform = idx[self.platform]
        self.n_rows = len(mech.linkage.kin_frames)          # closure frames and the platform come first
        self.closure_rows = [(idx[mech.frame_id(c.frame1)], idx[mech.frame_id(c.frame2)], c.kind)
                             for c in mech.closures]
        f1, f2, comp = [], [], []
        for k1, k2, kind in self.closure_rows:
            n = 6 if kind == "6d" else 3
            f1 += [k1] * n
            f2 += [k2] * n
            comp += list(range(n))
        self._row_f1 = np.array(f1 + [self.k_platform] * 6, np.int64)
        self._row_f2 = np.array(f2 + [-1] * 6, np.int64)
        self._row_i = np.array(comp + list(range(6)), np.int64)
        # Unknowns: passive joint velocities, then elastic coordinates (compliant actuators'
        # velocities, members' 6-D deflections, compliant joints' deflections on their soft axes).
        act_v = dict(zip(mech.actuators, mech.linkage.actuator_v))
        self.p_cols = np.setdiff1d(np.arange(model.nv), mech.linkage.actuator_v).astype(np.int64)
        self.act_k = [(a, int(act_v[a]), k) for a, k in mech.actuator_stiffness.items()]
        e_scale = [mech.linkage.v_scale[[c for _, c, _ in self.act_k]]]
        n = len(self.act_k)
        tol = 1e-9 * L
        self.member_blocks = []          # (member, k_from, k_to, first elastic column, carried (F,) mask)
        for m in mech.members:
            fa, fb = mech.frame_id(m.from_frame), mech.frame_id(m.to_frame)
            carried = model_mod.carried_by_member(model, fa, fb, tol)
            mask = np.array([model_mod.is_carried(model, carried, f) for f in self.frames])
            self.member_blocks.append((m, idx[fa], idx[fb], n, mask))
            n += 6
            e_scale.append(np.array([L, L, L, 1.0, 1.0, 1.0]))
        self.joint_blocks = []           # (joint name, index, axes kept, K on them, first column, mask)
        self.joint_ids = []
        for name, K in mech.joint_stiffness.items():
            jid = int(model.getJointId(name))
            axes = np.flatnonzero(np.isfinite(np.diag(K)))
            subtree = model_mod.subtree(model, jid)
            mask = np.array([int(model.frames[f].parentJoint) in subtree for f in self.frames])
            self.joint_blocks.append((name, len(self.joint_ids), axes, K[np.ix_(axes, axes)], n, mask))
            self.joint_ids.append(jid)
            n += len(axes)
            e_scale.append(np.where(axes < 3, L, 1.0))
        self.n_e = n
        groups: dict = {}
        for blk in self.member_blocks:
            m = blk[0]
            groups.setdefault((repr(m.segments), repr(m.material), m.section_y), []).append(blk)
        self.member_groups = list(groups.values())
        self.p_scale = mech.linkage.v_scale[self.p_cols]
        self.e_scale = np.concatenate(e_scale)
        # Closure rows: 6d = (linear, angular), 3d = linear only; then the platform's 6 rows.
        self.row_scale = np.array([r for _, _, kind in self.closure_rows
                                   for r in ([1 / L] * 3 + ([1.0] * 3 if kind == "6d" else []))]
                                  + [1 / L] * 3 + [1.0] * 3)

    # -- assembly of the matrices -------------------------------------------------------------------
    def matrices(self, qs: np.ndarray, dense: bool = True):
        """(A_p, A_e, C, member compliances) of a batch: see :func:`pmstiff.core.stiffness.energy.reduce`.

        ``dense=False`` gives C as its diagonal blocks ``[(first column, (N, k, k)), ...]``."""
        mech = self.mech
        # Jacobians only at the frames of the rows (closure frames and the platform: the first
        # frames); the members' frames only need their placements.
        fb = mech.linkage.frame_batch(qs, self.frames, True, tuple(self.joint_ids), frame_jacobians=False)
        F = self.n_rows
        N = len(qs)
        rows = self.rows
        R_ = len(self.row_scale)
        p_rows = np.ascontiguousarray(fb.p[:, :F])
        fmask = np.ascontiguousarray(mech.linkage.support_mask(self.frames)[:F])
        idx = (self._row_f1, self._row_f2, self._row_i)
        A_p = np.empty((N, R_, len(self.p_cols)))
        energy_rows.joint_rows(p_rows, fb.J_world, fmask, self.p_cols, *idx, A_p, 0)
        A_e = np.zeros((N, R_, self.n_e))
        blocks = []
        if self.act_k:
            energy_rows.joint_rows(p_rows, fb.J_world, fmask, np.array([c for _, c, _ in self.act_k], np.int64),
                                   *idx, A_e, 0)
        for k, (_, _col, k_a) in enumerate(self.act_k):
            blocks.append((k, np.full((N, 1, 1), 1.0 / k_a)))
        comp = {}
        for group in self.member_groups:
            # One call for the members of one section and material: poses × members stacked.
            G = len(group)
            ka, kb = [g[1] for g in group], [g[2] for g in group]
            a, b = fb.p[:, ka].reshape(-1, 3), fb.p[:, kb].reshape(-1, 3)           # (N·G, 3)
            m0 = group[0][0]
            try:
                axes = self._section_axes(m0, a, b, fb.R[:, ka].reshape(-1, 3, 3))
            except InputError:                    # name the member whose frames coincide
                for m, k1, k2, *_ in group:
                    self._section_axes(m, fb.p[:, k1], fb.p[:, k2], fb.R[:, k1])
                raise
            names = ", ".join(repr(g[0].name) for g in group)
            Cm = member_compliance(a, b, b, axes, m0.segments, m0.material,
                                   f"{self.mech.description.source}: member {names}").reshape(N, G, 6, 6)
            energy_rows.member_rows(p_rows, np.ascontiguousarray(fb.p[:, kb]),
                                    np.array([g[4][:F] for g in group]), np.array([g[3] for g in group], np.int64),
                                    *idx, A_e)
            for k, (m, _, _, c0, _) in enumerate(group):
                comp[m.name] = Cm[:, k]
                blocks.append((c0, Cm[:, k]))
        for _name, kj, axes, K, c0, mask in self.joint_blocks:
            basis, k = _soft_axes(fb, kj, axes), len(axes)
            blocks.append((c0, np.broadcast_to(np.linalg.inv(K), (N, k, k))))
            T = (twist_transport(fb.p[:, :F] - fb.joint_p[:, kj, None]) @ basis[:, None]) * mask[:F, None, None]
            A_e[:, :, c0:c0 + k] = rows(T)
        return A_p, A_e, (dense_blocks(blocks, N, self.n_e) if dense else blocks), comp

    def rows(self, J: np.ndarray) -> np.ndarray:
        """``(N, m + 6, k)`` closure rows (frame1 − frame2; 6d all six, 3d the linear three) then the
        platform's six, from per-frame twists ``J`` ``(N, F, 6, k)``."""
        flat = J.reshape(J.shape[0], J.shape[1] * 6, J.shape[-1])   # (N, F·6, k): one index per row
        out = flat[:, self._row_f1 * 6 + self._row_i]
        two = self._row_f2 >= 0
        out[:, two] -= flat[:, self._row_f2[two] * 6 + self._row_i[two]]
        return out

    def frame_jacobians(self, qs: np.ndarray):
        """(FrameBatch, J_p ``(N, F, 6, n_p)``, J_e ``(N, F, 6, n_e)``, C, member compliances).

        The twist of every frame of :attr:`frames` (at its origin, base axes) per unit passive joint
        velocity and per unit elastic coordinate; C ``(N, n_e, n_e)`` the elastic coordinates'
        compliance.
        """
        mech = self.mech
        fb = mech.linkage.frame_batch(qs, self.frames, True, tuple(self.joint_ids))
        N, F = fb.p.shape[:2]
        Je = np.zeros((N, F, 6, self.n_e))
        C = np.zeros((N, self.n_e, self.n_e))
        for k, (_, col, k_a) in enumerate(self.act_k):
            Je[..., k] = fb.J[..., col]
            C[:, k, k] = 1.0 / k_a
        comp = {}
        for m, ka, kb, c0, mask in self.member_blocks:
            a, b = fb.p[:, ka], fb.p[:, kb]
            Cm = member_compliance(a, b, b, self._section_axes(m, a, b, fb.R[:, ka]), m.segments, m.material,
                                   f"{self.mech.description.source}: member {m.name!r}")
            comp[m.name] = Cm
            C[:, c0:c0 + 6, c0:c0 + 6] = Cm
            Je[:, mask, :, c0:c0 + 6] = twist_transport(fb.p[:, mask] - b[:, None])
        for _name, kj, axes, K, c0, mask in self.joint_blocks:
            basis, k = _soft_axes(fb, kj, axes), len(axes)
            C[:, c0:c0 + k, c0:c0 + k] = np.linalg.inv(K)
            Je[:, mask, :, c0:c0 + k] = twist_transport(fb.p[:, mask] - fb.joint_p[:, kj, None]) @ basis[:, None]
        return fb, fb.J[..., self.p_cols], Je, C, comp

    def _section_axes(self, m, a, b, R_from) -> np.ndarray:
        return section_axes(m, a, b, R_from, self.length, self.mech.description.source)

    # -- public computations --------------------------------------------------------------------------
    def _batch(self, q, on_invalid: str = "raise", compiled: bool = False):
        """(configurations ``(N, nq)``, single): assembled ones (``check_q``; NaN rows with ``on_invalid="nan"``);
        with ``compiled`` (a caller of :meth:`_evaluate`) a batch on the compiled pass leaves the closure to it."""
        deferred = compiled and np.ndim(q) == 2 and compiled_closure.for_batch(self.mech.linkage, len(q)) is not None
        q = self.mech.check_q(q, batch=True, assembled=not deferred, on_invalid=on_invalid)
        return q.reshape(-1, self.mech.model.nq), q.ndim == 1

    def _reduce(self, qs, on_invalid: str = "raise"):
        """The energy method: (Reduced, K ``(N, 6, 6)``, bad ``(N,)``, member compliances)."""
        A_p, A_e, C, comp = self.matrices(qs)
        red = reduce(A_p, A_e, C, self.row_scale, self.p_scale, self.e_scale)
        K = red.K_M
        bad = red.rigid | ~(balanced_condition(K) <= SINGULAR_CONDITION)
        if bad.any() and on_invalid == "raise":
            i = int(np.flatnonzero(bad)[0])
            self.raise_singular(qs[i], i, len(qs), K[i], red.rigid[i])
        return red, K, bad, comp

    def raise_singular(self, q, i: int, n: int, K, rigid: bool) -> None:
        """Raise the SingularPoseError of configuration ``i`` of ``n`` (its K_M ``K``): rigid, a
        mobility left, or an ill-conditioned K_M, named in the message."""
        name = f"{self.mech.name}: configuration {i} of the batch" if n > 1 else self.mech.name
        if rigid:
            A_p, A_e = self.matrices(np.asarray(q, float)[None])[:2]
            where = rigid_directions(A_p[0], A_e[0], self.row_scale, self.p_scale, self.e_scale)
            raise SingularPoseError(
                f"{name}: the platform is rigid in {where} (no member, compliant joint or compliant actuator "
                "deforms when it moves that way), so K_M is infinite; expected one that does in every direction "
                "(docs/format.md section 3; a planar machine of rigid links is rigid out of its plane)")
        if self.mech.mobility(q).locked > 0:
            why = ("the locked mechanism keeps a mobility: a motion of its passive joints moves the platform "
                   "without deflecting anything")
        else:
            why = (f"K_M is singular: balanced condition number {float(balanced_condition(K)):.3g} > "
                   f"{SINGULAR_CONDITION:g}")
        raise SingularPoseError(f"{name}: {why}")

    @functools.cached_property
    def limbs(self):
        """The serial-limb layout (fast screw view), or ``None`` when the limbs are not serial."""
        try:
            return limb_layout(self.mech)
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
            try:
                LimbLayout(self.mech)                   # raises the reason
            except InputError as exc:
                raise InputError(f'method="limbs": {exc}; method="energy" (or the default "auto") '
                                 "takes any mechanism") from None
        K, rigid = np.full((N, 6, 6), np.nan), np.zeros(N, bool)
        kin = compiled_closure.for_batch(self.mech.linkage, N)
        if kin is not None:                 # the compiled pass; the poses it leaves undecided by _chunk
            K, bad, rigid = compiled_stiffness.stiffness_of(self, kin, qs, method, on_invalid)
        else:
            valid = np.flatnonzero(np.isfinite(qs).all(1))      # NaN rows: not configurations (check_q)
            # Chunks of poses keep the per-pose stacks in cache (a whole 64 × 64 map of a parallel robot's
            # energy matrices is some 100 MB, and the arithmetic then waits on memory).
            for s in range(0, len(valid), CHUNK):
                rows = valid[s:s + CHUNK]
                K[rows], rigid[rows] = self._chunk(qs[rows], method)
            bad = rigid | ~(balanced_condition(K) <= SINGULAR_CONDITION)
        if bad.any() and on_invalid == "raise":
            i = int(np.flatnonzero(bad)[0])
            self.raise_singular(qs[i], i, len(qs), K[i], bool(rigid[i]))
        C = None
        if want_C:
            C = np.linalg.inv(np.where(bad[:, None, None], np.eye(6), K))
            C = np.where(bad[:, None, None], np.nan, (C + np.swapaxes(C, -1, -2)) / 2)
        K = np.where(bad[:, None, None], np.nan, (K + np.swapaxes(K, -1, -2)) / 2)
        return K, C, bad

    def _chunk(self, qs, method: str):
        """(K, rigid) of some poses: the screw view, the energy method where it cannot."""
        if method != "energy" and self.limbs is not None:
            K, ok = self.limbs.stiffness(qs)
        else:
            K, ok = np.zeros((len(qs), 6, 6)), np.zeros(len(qs), bool)
        rigid = np.zeros(len(qs), bool)
        if method == "limbs" and not ok.all():
            warnings.warn(f'{self.mech.name}: method="limbs": the screw view does not take {int((~ok).sum())} of '
                          f"{len(qs)} poses (a limb's passive twists dependent, a rod spinning between S joints, or its "
                          "compliance singular): the energy method", PmStiffWarning, stacklevel=5)
        if not ok.all():
            # The energy method for the poses the screw view cannot take (rank-deficient limbs):
            # K_M alone by the smaller factorisations, the full reduction where they do not apply.
            todo = np.flatnonzero(~ok)
            A_p, A_e, blocks, _ = self.matrices(qs[todo], dense=False)
            K_e, done = stiffness_only(A_p, A_e, blocks, self.row_scale, self.p_scale, self.e_scale)
            K[todo[done]] = K_e[done]
            if not done.all():
                C = dense_blocks([(c0, Cb[~done]) for c0, Cb in blocks], int((~done).sum()), self.n_e)
                red = reduce(A_p[~done], A_e[~done], C, self.row_scale, self.p_scale, self.e_scale)
                K[todo[~done]], rigid[todo[~done]] = red.K_M, red.rigid
        return K, rigid

    def stiffness(self, q, on_invalid: str = "raise", method: str = "auto") -> np.ndarray:
        qs, single = self._batch(q, on_invalid, compiled=True)
        K = self._evaluate(qs, on_invalid, method, False)[0]
        return K[0] if single else K

    def compliance(self, q, on_invalid: str = "raise", method: str = "auto") -> np.ndarray:
        qs, single = self._batch(q, on_invalid, compiled=True)
        C = self._evaluate(qs, on_invalid, method, True)[1]
        return C[0] if single else C

    def deformation(self, q, wrench, on_invalid: str = "raise", method: str = "auto") -> np.ndarray:
        qs, single = self._batch(q, on_invalid, compiled=True)
        D = self._deform(qs, wrench_rows(wrench, len(qs)), on_invalid, method)
        return D[0] if single else D

    def _deform(self, qs, w, on_invalid, method) -> np.ndarray:
        K, _, bad = self._evaluate(qs, on_invalid, method, False)
        if compiled_closure.for_batch(self.mech.linkage, len(qs)) is not None:
            return compiled_stiffness.deformations(K, w, bad)
        # K_M·D = W by a Cholesky vectorised over the batch (one LAPACK call per pose costs more).
        D = spd_solve(np.where(bad[:, None, None], np.eye(6), K), w[..., None])[..., 0]
        return np.where(bad[:, None], np.nan, D)

    def stiffness_index(self, q, wrench, on_invalid: str = "raise", method: str = "auto"):
        qs, single = self._batch(q, on_invalid, compiled=True)
        w = wrench_rows(wrench, len(qs))
        if not (np.abs(w) > 0).any(-1).all():
            raise InputError("wrench is zero: expected a non-zero load for the stiffness index")
        D = self._deform(qs, w, on_invalid, method)
        kappa = 1.0 / np.einsum("ni,ni->n", w, D)
        return float(kappa[0]) if single else kappa

    def solve(self, q, wrench) -> Solution:
        qs, single = self._batch(q)
        w = wrench_rows(wrench, len(qs))
        red, K, _, comp = self._reduce(qs, "raise")
        D = np.linalg.solve(K, w[..., None])[..., 0]
        qdot, theta = red.motions(D)
        dq = np.zeros((len(qs), self.mech.model.nv))
        dq[:, self.p_cols] = qdot
        for k, (_, col, _) in enumerate(self.act_k):
            dq[:, col] = theta[:, k]
        mt, mw = {}, {}
        for m, _, _, c0, _ in self.member_blocks:
            mt[m.name] = theta[:, c0:c0 + 6]
            mw[m.name] = np.linalg.solve(comp[m.name], mt[m.name][..., None])[..., 0]
        jt, jw = {}, {}
        if self.joint_blocks:
            fb = self.mech.linkage.frame_batch(qs, (), False, tuple(self.joint_ids))
        for name, kj, axes, K_j, c0, _ in self.joint_blocks:
            k = len(axes)
            local, load = np.zeros((len(qs), 6)), np.zeros((len(qs), 6))
            local[:, axes] = theta[:, c0:c0 + k]
            load[:, axes] = theta[:, c0:c0 + k] @ K_j.T
            R = fb.joint_R[:, kj]
            rot = lambda v: np.concatenate([np.einsum("nij,nj->ni", R, v[:, :3]),
                                            np.einsum("nij,nj->ni", R, v[:, 3:])], -1)
            jt[name], jw[name] = rot(local), rot(load)
        forces = {a: k_a * theta[:, k] for k, (a, _, k_a) in enumerate(self.act_k)}
        energy = 0.5 * np.einsum("ni,ni->n", w, D)
        if single:
            pick = lambda d: {k: v[0] for k, v in d.items()}
            return Solution(D[0], dq[0], pick(mt), pick(mw), pick(jt), pick(jw), pick(forces), energy[0])
        return Solution(D, dq, mt, mw, jt, jw, forces, energy)


def _soft_axes(fb, kj: int, axes) -> np.ndarray:
    """``(N, 6, k)`` a compliant joint's soft axes (its frame's), base coordinates, per pose."""
    R = fb.joint_R[:, kj]
    X = np.zeros((len(R), 6, 6))
    X[:, :3, :3] = R
    X[:, 3:, 3:] = R
    return X[:, :, axes]
