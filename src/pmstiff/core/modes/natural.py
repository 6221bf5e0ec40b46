"""Natural frequencies and mode shapes of a described mechanism, actuators locked.

Two mass models (docs/loads.md, section 7): the light-member model here, each member's mass on its
two end frames, and :mod:`pmstiff.core.modes.member_modes`, each member n springs in a row carrying its
own mass. :meth:`ModalModel.modes` picks the light one when every member weighs under
:data:`LIGHT_SHARE` of the moving mass (its error, about 0.05·m/M, is then ≈ 0.1 %), else refines n
= 1, 2, 4, 8, 16 until the frequencies change by less than :data:`TOLERANCE` from n to 2n.

The light-member model. Coordinates x = (passive joint velocities q̇, elastic coordinates θ) as in
:mod:`pmstiff.core.stiffness.cartesian`: compliant actuators, members' 6-D deflections at their ``to``
frame, compliant joints' soft axes. The stiffness is that model's, ½·θᵀ·C⁻¹·θ; the mass
(:mod:`pmstiff.core.loads.inertia`) is ½·ẋᵀ·M·ẋ with M = Σ Jᵀ·I·J over the links' spatial inertias at
their frames, the members' bars and the payload, J the frames' twists per unit x (the virtual
joints carry no mass of their own but move what they carry). Pinocchio's CRBA is the tree block
of M (a test checks it).

On the motions that keep every loop closed (null space of the closure rows):

- idle motions (passive, moving neither the platform nor any elastic coordinate: a rod spinning
  between two spherical joints) have no stiffness; they stay free and are condensed out of the
  mass, M_eff = M_pp − M_pz·M_zz⁺·M_zp, so that their inertia couples as it does physically;
- any other motion without deflection moves the platform: no stiffness, SingularPoseError;
- ω² are the generalised eigenvalues of (G, M_eff), solved as μ = 1/ω² of M_eff against the
  Cholesky factor of G (G positive definite), so that massless motions give μ = 0 (an infinite
  frequency) instead of a singular mass matrix. Decisions are made on length-scaled coordinates;
  the modes with mass are at most the rank of M_eff (its eigenvalues fall from ~1e-4 of the largest
  to rounding on the gallery), so that no artefact of rounding is returned as a mode.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings

import numpy as np
from scipy.linalg import solve_triangular

from ...errors import InputError, PmStiffWarning, SingularPoseError
from ..kinematics.mobility import null_space
from ..loads.inertia import (
    bar_coefficients,
    link_inertias,
    member_length,
    member_mass,
    payload_inertia,
    spatial_inertia,
)
from ..spatial.screws import skew
from ..stiffness.cartesian import Solution, StiffnessModel
from ..stiffness.conditioning import SINGULAR_CONDITION, balanced_condition
from ..stiffness.energy import reduce
from . import member_modes
from .member_modes import MAX_ELEMENTS, check_elements
from .mode_record import Modes, name_members

MASS_RTOL = 1e-12         # μ below this × the largest: a motion that moves no mass
LIGHT_SHARE = 0.02        # every member under this share of the moving mass: the light-member model by default
TOLERANCE = 0.005         # the frequencies' change between n and 2n springs per member that is converged
REFINE = (1, 2, 4, 8, 16)  # springs per member tried by default for heavier members


class ModalModel:
    """The mass model of a mechanism on the stiffness model's coordinates."""

    def __init__(self, mech) -> None:
        self.mech = mech
        model = mech.model
        pieces = [(fid, name, I) for fid, name, I in link_inertias(model)]
        p = mech.description.payload
        if p is not None:
            pieces.append((mech.frame_id(p.frame or mech.platform_frame), "payload", payload_inertia(p)))
        self.sm = StiffnessModel(mech, tuple(fid for fid, _, _ in pieces))
        idx = {fid: k for k, fid in enumerate(self.sm.frames)}
        self.pieces = [(idx[fid], I.mass, np.array(I.lever), np.array(I.inertia)) for fid, _, I in pieces]
        self.bars = [(m, k_a, k_b) for m, k_a, k_b, _, _ in self.sm.member_blocks if m.material.density is not None]
        if not self.pieces and not self.bars:
            raise InputError(f"{mech.description.source}: the mechanism has no mass: expected URDF <inertial> "
                             "elements, a material density or a payload (docs/format.md 3.7)")

    @functools.cached_property
    def columns(self) -> tuple[str, ...]:
        model = self.mech.model
        names = [""] * model.nv
        for j in range(1, model.njoints):
            jm = model.joints[j]
            for k in range(jm.nv):
                names[jm.idx_v + k] = model.names[j] + (f"[{k}]" if jm.nv > 1 else "")
        for m, *_ in self.sm.member_blocks:
            names += [f"{m.name}.{c}" for c in ("x", "y", "z", "rx", "ry", "rz")]
        for name, _, axes, *_ in self.sm.joint_blocks:
            names += [f"{name}.{('x', 'y', 'z', 'rx', 'ry', 'rz')[a]}" for a in axes]
        return tuple(names)

    def mass(self, q: np.ndarray):
        """(M ``(n_x, n_x)``, A ``(m + 6, n_x)``, C ``(n_e, n_e)``) at one configuration (SI)."""
        fb, Jp, Je, C, _ = self.sm.frame_jacobians(q[None])
        Jx = np.concatenate([Jp, Je], -1)[0]                       # (F, 6, n_x)
        M = np.zeros((Jx.shape[-1],) * 2)
        for k, mass, lever, I in self.pieces:
            R = fb.R[0, k]
            Iw = spatial_inertia(mass, R @ lever, R @ I @ R.T)
            M += Jx[k].T @ Iw @ Jx[k]
        for m, k_a, k_b in self.bars:
            L = float(np.linalg.norm(fb.p[0, k_b] - fb.p[0, k_a]))
            caa, cab, cbb = bar_coefficients(member_length(m.segments, L, m.name), m.material.density, L)
            Ja, Jb = Jx[k_a, :3], Jx[k_b, :3]
            M += caa * Ja.T @ Ja + cab * (Ja.T @ Jb + Jb.T @ Ja) + cbb * Jb.T @ Jb
        A = np.concatenate([self.sm.rows(Jp), self.sm.rows(Je)], -1)[0]
        return (M + M.T) / 2, A, C[0]

    def _static(self, q: np.ndarray, rigid_ok: bool = False) -> np.ndarray | None:
        """``(n_x, 6)`` the machine's motion per unit platform twist (least strain energy).

        ``None`` with ``rigid_ok`` where the platform is rigid in some direction (K_M infinite).
        """
        sm = self.sm
        A_p, A_e, C, _ = sm.matrices(q[None])
        red = reduce(A_p, A_e, C, sm.row_scale, sm.p_scale, sm.e_scale)
        if red.rigid[0] and rigid_ok:
            return None
        if red.rigid[0] or not balanced_condition(red.K_M)[0] <= SINGULAR_CONDITION:
            sm.raise_singular(q, 0, 1, red.K_M[0], bool(red.rigid[0]))
        return np.concatenate([red.qdot_map[0], red.theta_map[0]], 0)

    def mass_matrix(self, q) -> np.ndarray:
        q = self.mech.check_q(q, assembled=True)
        R = self._static(q)
        M = self.mass(q)[0]
        out = R.T @ M @ R
        return (out + out.T) / 2

    def modes(self, q, count: int = 6, elements=None) -> Modes:
        """The ``count`` lowest modes at ``q`` (:meth:`pmstiff.Mechanism.modes`)."""
        mech = self.mech
        q = mech.check_q(q, assembled=True)
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
            raise InputError(f"count = {count!r}: expected a positive whole number of modes")
        count = int(count)
        if elements is None:
            return self._light(q, count) if self.heaviest_member(q)[1] < LIGHT_SHARE else self._refined(q, count)
        if not (isinstance(elements, (int, np.integer)) and not isinstance(elements, bool) and elements == 0):
            check_elements(elements)
        if elements == 0:
            return self._light(q, count)
        n = int(elements)
        modes = member_modes.modes(mech, q, count, n, self.columns, self.sm)
        finer = member_modes.frequencies(mech, q, count, 2 * n)
        error = np.abs(modes.frequencies / finer - 1)
        if error.max() > TOLERANCE:
            warnings.warn(f"{mech.name}: modes with elements={n}: the frequencies change by up to "
                          f"{100 * error.max():.2g} % with {2 * n} springs per member (tolerance "
                          f"{100 * TOLERANCE:g} %); expected more springs per member, e.g. elements={2 * n}, or "
                          "elements=None to choose", PmStiffWarning, stacklevel=3)
        return dataclasses.replace(modes, error=error)

    def heaviest_member(self, q) -> tuple[str | None, float]:
        """(the heaviest member's name, its share of the moving mass) at ``q`` (None, 0.0 without members'
        density). The moving mass: the moving URDF links, the members and the payload."""
        mech = self.mech
        masses = {m.name: member_mass(mech, m, q) for m in mech.members if m.material.density is not None}
        total = sum(mass for _, mass, _, _ in self.pieces) + sum(masses.values())
        if not masses or total <= 0:
            return None, 0.0
        name = max(masses, key=masses.get)
        return name, masses[name] / total

    def _refined(self, q, count: int) -> Modes:
        """The member-mass model refined n = 1, 2, 4, … :data:`REFINE` until the ``count`` frequencies change
        by less than :data:`TOLERANCE` between n and 2n (the finer one returned); warns at the cap.

        At most as many modes as the model with one spring per member has (the light model's plus six
        per member): each member then has at least 16 pieces per mode of its own at the cap.

        Raises:
            InputError: ``count`` above that number (the message gives it).
        """
        mech = self.mech
        last = None
        for n in REFINE:
            try:
                modes = member_modes.modes(mech, q, count, n, self.columns, self.sm)
            except member_modes.TooFewModes as exc:
                raise InputError(f"{exc} (elements=None gives at most the modes of one spring per member; "
                                 "an explicit elements=n has more)") from None
            if last is not None:
                error = np.abs(last.frequencies / modes.frequencies - 1)
                if error.max() <= TOLERANCE or n == REFINE[-1]:
                    break
            last = modes
        if error.max() > TOLERANCE:
            warnings.warn(f"{mech.name}: modes: the {count} lowest frequencies still change by up to "
                          f"{100 * error.max():.2g} % between {REFINE[-2]} and {REFINE[-1]} springs per member "
                          f"(tolerance {100 * TOLERANCE:g} %); expected fewer modes (count) or an explicit "
                          f"elements= up to {MAX_ELEMENTS}", PmStiffWarning, stacklevel=3)
        return dataclasses.replace(modes, error=error)

    def _light(self, q, count: int) -> Modes:
        """The light-member model (module docstring): members' mass on their end frames."""
        mech, sm = self.mech, self.sm
        M, A, C = self.mass(q)
        n_p = len(sm.p_cols)
        s = np.concatenate([sm.p_scale, sm.e_scale])
        As = A * sm.row_scale[:, None] * s[None, :]
        Ms = M * s[:, None] * s[None, :]
        Cs = C / (sm.e_scale[:, None] * sm.e_scale[None, :])
        N = null_space(As[:-6])
        Z = np.zeros((len(s), 0))
        if n_p:
            Zp = null_space(As[:, :n_p])                              # passive, closure-keeping, platform still
            Z = np.concatenate([Zp, np.zeros((len(s) - n_p, Zp.shape[1]))], 0)
        U, _, _ = np.linalg.svd(N - Z @ (Z.T @ N), full_matrices=False)
        P = U[:, :N.shape[1] - Z.shape[1]]
        P_e = P[n_p:]
        sv = np.linalg.svd(P_e, compute_uv=False)
        if P.shape[1] == 0 or len(sv) < P.shape[1] or sv.min() <= 1e-9:
            raise SingularPoseError(f"{mech.name}: a mode has no stiffness: the locked mechanism keeps a mobility "
                                    "(a motion of its passive joints moves the platform without deflecting anything)")
        G = P_e.T @ np.linalg.solve(Cs, P_e)
        Mzz, Mpz = Z.T @ Ms @ Z, P.T @ Ms @ Z
        Mzz_inv = np.linalg.pinv(Mzz, rcond=1e-12, hermitian=True) if Z.shape[1] else Mzz
        M_eff = P.T @ Ms @ P - Mpz @ Mzz_inv @ Mpz.T
        try:
            L = np.linalg.cholesky((G + G.T) / 2)
        except np.linalg.LinAlgError:
            raise SingularPoseError(f"{mech.name}: a mode has no stiffness (the reduced stiffness is not positive "
                                    "definite)") from None
        B = solve_triangular(L, solve_triangular(L, M_eff, lower=True).T, lower=True)
        mu, W = np.linalg.eigh((B + B.T) / 2)
        top = mu[-1] if len(mu) else 0.0
        massive = int((mu > MASS_RTOL * top).sum()) if top > 0 else 0
        # The motions that carry mass: the rank of the reduced mass (its eigenvalues fall from ~1e-4 of the
        # largest to rounding, ~1e-16, on the gallery); the others are artefacts (3.2e7 Hz, NaN shapes).
        lam = np.linalg.eigvalsh((M_eff + M_eff.T) / 2) if len(M_eff) else np.zeros(0)
        massive = min(massive, int((lam > member_modes.MASS_RTOL * lam[-1]).sum()) if len(lam) and lam[-1] > 0 else 0)
        if massive == 0:
            raise InputError(f"{mech.name}: no mode has mass (no moving link has an <inertial>, no member a "
                             "density, no payload); expected masses (docs/format.md 3.7)")
        if count > massive:
            raise InputError(f"count = {count}: {mech.name} has {massive} mode(s) with mass at this configuration "
                             "(the other motions move no mass; members' mass on their end frames); expected count "
                             f"<= {massive}, or elements=n for the members' own modes")
        order = np.argsort(mu)[::-1][:count]
        Y = solve_triangular(L.T, W[:, order], lower=False)
        X = s[:, None] * (P @ Y - Z @ (Mzz_inv @ (Mpz.T @ Y)))
        X /= np.sqrt(np.einsum("ik,ij,jk->k", X, M, X))
        shapes = (A[-6:] @ X).T
        big = np.argmax(np.abs(shapes * np.where(np.arange(6) < 3, 1 / sm.length, 1.0)), 1)
        sign = np.sign(shapes[np.arange(count), big])
        X, shapes = X * sign, shapes * sign[:, None]
        R = self._static(q, rigid_ok=True)
        masses = None if R is None else (X.T @ M @ R) ** 2
        platform, members = self._shares(q, X)
        member, share = name_members(platform, members)
        return Modes(np.sqrt(1.0 / mu[order]) / (2 * np.pi), shapes, self._dq(X.T), masses, self.columns,
                     platform, member, share, 0, None)

    def _shares(self, q, X: np.ndarray) -> tuple[np.ndarray, dict]:
        """The platform's and each member's share of the kinetic energy of the mass-normalised modes X."""
        sm = self.sm
        fb, Jp, Je, _, _ = sm.frame_jacobians(q[None])
        Jx = np.concatenate([Jp, Je], -1)[0]
        s = np.concatenate([sm.p_scale, sm.e_scale])
        k_o = sm.k_platform
        p_o = fb.p[0, k_o]
        platform = np.zeros(X.shape[1])
        for k, mass, lever, I in self.pieces:
            R = fb.R[0, k]
            V = Jx[k] @ X
            e = np.einsum("ik,ij,jk->k", V, spatial_inertia(mass, R @ lever, R @ I @ R.T), V)
            T = np.eye(6)
            T[:3, 3:] = -skew(fb.p[0, k] - p_o)
            diff = (Jx[k] - T @ Jx[k_o]) * s
            diff[:3] /= sm.length
            ref = np.abs(Jx[k_o] * s).max()
            if np.abs(diff).max() <= 1e-9 * max(ref, 1e-300):
                platform += e
        members = {}
        for m, k_a, k_b in self.bars:
            L = float(np.linalg.norm(fb.p[0, k_b] - fb.p[0, k_a]))
            caa, cab, cbb = bar_coefficients(member_length(m.segments, L, m.name), m.material.density, L)
            Va, Vb = Jx[k_a, :3] @ X, Jx[k_b, :3] @ X
            members[m.name] = (caa * (Va * Va).sum(0) + 2 * cab * (Va * Vb).sum(0) + cbb * (Vb * Vb).sum(0))
        return platform, members

    def motion(self, q, modes: Modes, k: int) -> Solution:
        """Mode ``k`` of ``modes`` (computed at ``q``) as a :class:`Solution` (the motion of its mass-normalised
        shape; wrenches from the elastic coordinates' compliance), for :mod:`pmstiff.core.loads.deformed`."""
        sm, nv = self.sm, self.mech.model.nv
        q = self.mech.check_q(q)
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < len(modes.frequencies):
            raise InputError(f"mode {k!r}: expected 0 <= k < {len(modes.frequencies)} (0-based, of the modes computed)")
        if modes.dq is None:
            raise InputError("modes without dq (pmstiff.fea.modes): expected the engine's Mechanism.modes")
        x = modes.dq[k]
        fb, _, _, C, comp = sm.frame_jacobians(q[None])
        theta = np.concatenate([[x[col] for _, col, _ in sm.act_k], x[nv:]])
        mt = {m.name: x[nv + c0 - len(sm.act_k):nv + c0 - len(sm.act_k) + 6] for m, _, _, c0, _ in sm.member_blocks}
        mw = {name: np.linalg.solve(comp[name][0], t) for name, t in mt.items()}
        jt, jw = {}, {}
        for name, kj, axes, K_j, c0, _ in sm.joint_blocks:
            local, load = np.zeros(6), np.zeros(6)
            local[axes] = theta[c0:c0 + len(axes)]
            load[axes] = K_j @ theta[c0:c0 + len(axes)]
            R = fb.joint_R[0, kj]
            jt[name], jw[name] = np.r_[R @ local[:3], R @ local[3:]], np.r_[R @ load[:3], R @ load[3:]]
        forces = {a: k_a * x[col] for a, col, k_a in sm.act_k}
        energy = 0.5 * float(theta @ np.linalg.solve(C[0], theta))
        if modes.elements > 1:          # the pieces' own bending stores energy too: the mode's own ½·ω²
            energy = 0.5 * float((2 * np.pi * modes.frequencies[k]) ** 2)
        return Solution(np.array(modes.shapes[k]), np.array(x[:nv]), mt, mw, jt, jw, forces, energy)

    def _dq(self, X: np.ndarray) -> np.ndarray:
        sm, nv = self.sm, self.mech.model.nv
        n_p, n_act = len(sm.p_cols), len(sm.act_k)
        out = np.zeros((len(X), nv + sm.n_e - n_act))
        out[:, sm.p_cols] = X[:, :n_p]
        for k, (_, col, _) in enumerate(sm.act_k):
            out[:, col] = X[:, n_p + k]
        out[:, nv:] = X[:, n_p + n_act:]
        return out


def mode_motion(mech, q, modes: Modes, k: int) -> Solution:
    """Mode ``k`` (0-based) of ``modes = mech.modes(q, ...)`` as a :class:`pmstiff.core.stiffness.cartesian.Solution`:
    ``D`` its platform twist at o (``modes.shapes[k]``), ``dq`` the joints' motion, each member's deflection
    twist and the wrench C⁻¹·θ that bends it so, compliant joints' twists in base axes, ``energy`` the strain
    energy ½·θᵀ·C⁻¹·θ (= ω²/2 for the mass-normalised shape). For drawing and animating the mode.

    With ``modes.elements`` = n > 1 springs per member, a member's deflection twist is the sum of its
    pieces' and its wrench C⁻¹·θ the tip wrench that would bend it so: a member bent by its own inertia
    (a member mode) is drawn by that equivalent; ``energy`` is then the mode's strain energy ω²/2.

    Raises:
        InputError: ``k`` out of range, bad ``q``.
    """
    return mech.modal_model.motion(q, modes, k)
