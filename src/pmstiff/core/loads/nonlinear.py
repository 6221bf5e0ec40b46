"""Geometrically nonlinear statics of the elastic mechanism: equilibrium, tangent stiffness, limit loads.

The unknowns are the coordinates of the augmented tree (:mod:`pmstiff.core.loads.virtual_tree`): the
passive joints, the compliant actuators and every virtual joint; locked actuators keep their
values. The potential is V = ½·Δᵀ·K·Δ (Δ = pin.difference from the unloaded configuration: the
virtual deflections θ and the compliant actuators' strokes) plus the bodies' weight; the loads are a
wrench w at o or (``at="tool"``) at the tool point, base axes, fixed in direction (a dead load) and acting
at that point of the deformed platform, and gravity; the closures are equality
constraints c(q) = 0 with multipliers λ. Equilibrium (docs/loads.md), for a load factor s:

    r = K·Δ + s·(g(q) − J_oᵀ·w) + J_cᵀ·λ = 0,   c(q) = 0,

with g(q) Pinocchio's generalised gravity of the augmented tree. Newton on (q, λ) with load steps,
its tangent H = ∂r/∂v at fixed λ: K plus the geometric term ∂(s·(g − J_oᵀ·w) + J_cᵀ·λ)/∂v (from the
Jacobians, :mod:`pmstiff.core.loads.tangent`, or by central differences of the exact Jacobians and gravity
torques). The tangent stiffness at the load's point is the Schur complement K_T = (G·X)⁻¹ with
[[H, J_cᵀ], [J_c, 0]]·[X; Λ] = [J_oᵀ; 0] and G the derivative of that point's displacement
D = (p − p₀, log3(R·R₀ᵀ)), J_o its Jacobian. At zero load K_T is the linear K_M (carried to the tool with
``at="tool"``). A load step after which the constrained tangent H (on ker J_c) is no longer positive
definite, or past which no equilibrium can be reached, is a limit point. The linear algebra of the
constrained problem is :mod:`pmstiff.core.loads.constrained`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ...errors import ConvergenceError, InputError, SingularPoseError
from ..kinematics import model as model_mod
from ..kinematics import tool
from ..spatial.screws import check_gravity, check_wrench
from . import selfweight, tangent, virtual_tree
from .constrained import Constrained
from .refine import check_elements, check_size

MAX_NEWTON = 25
MIN_STEP = 1e-6                     # smallest load increment (of the full load) before giving up
JUMP = 20.0                         # a step moving this many times the last one's rate has jumped branch


#: The most load steps asked for: the steps shrink by themselves where Newton needs it (``min_step``), so
#: more only cost time (a million took some 25 minutes).
MAX_STEPS = 1000


def check_steps(steps) -> int:
    """The number of load steps. Raises: InputError (not a whole number from 1 to :data:`MAX_STEPS`)."""
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or not 1 <= steps <= MAX_STEPS:
        raise InputError(f"steps = {steps!r}: expected a whole number of load steps from 1 to {MAX_STEPS} (the "
                         "steps shrink by themselves where the load needs it)")
    return int(steps)


def _folds_near(seen, s: float, resolution: float = 0.0) -> bool:
    """Whether the lowest eigenvalue falls to zero just past ``s``: near a fold it goes as √(s_c − s),
    so its square is linear in s; near a bifurcation (a straight column buckling) it is linear in s
    itself. Extrapolate the last two converged points both ways; near means within 0.1 % of ``s`` or
    a few of the smallest load increments (``resolution``), the closest the stepping can get."""
    if len(seen) < 2:
        return False
    (s1, e1), (s2, e2) = seen[-2], seen[-1]
    if not (e2 < e1 and s2 > s1):
        return False
    fold = s2 + e2**2 * (s2 - s1) / (e1**2 - e2**2)
    branch = s2 + e2 * (s2 - s1) / (e1 - e2)
    return min(fold, branch) - s <= max(1e-3 * s, 4 * resolution, 1e-300)


@dataclass(frozen=True)
class Equilibrium:
    """A nonlinear equilibrium under ``load_factor`` × the load.

    Attributes:
        D: ``(6,)`` displacement of the point ``at`` (o, or the tool) on the platform: translation (m) and the
            log of its rotation (rad), base axes.
        load_factor: the share of the load reached (1.0 = the full load).
        K_T: ``(6, 6)`` tangent stiffness at the solution (N/m | N·m/rad), dw/dD, the wrench and D at ``at``.
        q: ``(nq,)`` the rigid tree's coordinates of the deformed configuration.
        theta: ``{spring: (k,)}`` each member's (``"member NAME"``) and compliant joint's
            (``"joint NAME"``) virtual deflection in the frame of its point (m, rad).
        limit: True when a limit point (K_T no longer positive definite) came before the full load.
        message: how the load stepping ended.
        limit_mode: at a limit point, the platform's motion there ``(6,)`` at ``at``, base axes (linear
            first), scaled so that its largest entry is 1; None when the full load was reached.
        elements: springs per member used (:mod:`pmstiff.core.loads.refine`).
        error: the estimated discretisation error of the answer in the measure of
            :mod:`pmstiff.core.loads.refine` (relative; 0 without members), None when not estimated.
        at: ``"o"`` or ``"tool"``: where the wrench acts (on the deformed platform) and D, K_T are taken.
        state: the solution in the solver's own coordinates, (Δ ``(nv_a,)``: pin.difference from the unloaded
            augmented configuration, λ: the closure multipliers), from which a nearby problem starts
            (:func:`pmstiff.core.loads.entry.equilibrium`, ``start``); not part of the answer.
    """

    D: np.ndarray
    load_factor: float
    K_T: np.ndarray
    q: np.ndarray
    theta: dict
    limit: bool
    message: str
    limit_mode: np.ndarray | None = None
    elements: int = 1
    error: float | None = None
    at: str = "o"
    state: tuple | None = field(default=None, repr=False, compare=False)


def _load_frame(mech, model: pin.Model, at: str) -> int:
    """The frame of the augmented ``model`` where the wrench acts: the platform's (o), or with ``at="tool"`` and a
    tool key a new frame at the tool on the platform frame's parent joint (it rides on the deformed platform)."""
    platform = mech.frame_id(mech.platform_frame)
    if at == "o" or mech.description.tool is None:
        return platform
    offset, R = tool.local_pose(mech.linkage)
    f = model.frames[platform]
    return int(model.addFrame(pin.Frame("pmstiff:tool", f.parentJoint, platform, f.placement * pin.SE3(R, offset),
                                        pin.FrameType.OP_FRAME), False))


class Statics:
    """The nonlinear statics of ``mech`` around the unloaded, assembled configuration ``q0``."""

    def __init__(self, mech, q0: np.ndarray, gravity=None, elements: int = 1, at: str = "o") -> None:
        self.mech = mech
        self.at = tool.check_at(at)
        q0 = mech.check_q(q0, assembled=True)
        mech.stiffness(q0, method="energy")                      # the linear problem must be well posed
        if check_elements(elements) is None:
            raise InputError("elements = None: Statics takes a whole number of springs per member "
                             "(Mechanism.equilibrium refines for None)")
        self.elements = int(elements)
        self.tree = virtual_tree.build(mech.model, virtual_tree.member_springs(mech, q0, self.elements))
        model = self.model = self.tree.model
        check_size(mech.name, self.elements, model.nv, len(mech.members))     # before any pin.Data of it
        self.gravity = check_gravity(gravity, warn=False)        # the entry points warn (pmstiff.core.loads.entry)
        model.gravity = pin.Motion(np.r_[self.gravity, 0.0, 0.0, 0.0])
        # The wrench acts, and D and K_T are taken, at o or at the tool: a frame of its own on the platform's
        # body of the augmented tree, so that the load's point moves with the deformed platform.
        self.point = _load_frame(mech, model, at)
        # One Data: Pinocchio 4.1 allocates nv³ second-order tensors in each (1.4 s and 0.9 GB at nv = 300),
        # and appending bodies leaves a Data valid (it holds no inertia values).
        self.data = model.createData()
        self.weights = np.zeros(model.nv)
        if self.gravity.any():                  # the masses weigh nothing without gravity (half the set-up time)
            self.weights = selfweight.member_forces(selfweight.add_masses(mech, self.tree, q0, int(elements),
                                                                          self.data), self.gravity, model.nv)
        self.q0 = self.tree.lift(q0)
        nv = model.nv
        self.K = np.zeros((nv, nv))
        for s, cols in self.tree.springs:
            self.K[np.ix_(cols, cols)] = s.K
        act = self.tree.v_index[mech.linkage.actuator_v]
        for a, k in mech.actuator_stiffness.items():
            self.K[act[mech.actuators.index(a)], act[mech.actuators.index(a)]] = k
        locked = [act[i] for i, a in enumerate(mech.actuators) if a not in mech.actuator_stiffness]
        self.free = np.setdiff1d(np.arange(nv), locked)
        self.mask = tangent.support_mask(model) if tangent.supported(model) else None
        self.closures = [(mech.frame_id(c.frame1), mech.frame_id(c.frame2), c.kind) for c in mech.closures]
        self.scale = model_mod.velocity_scale(model, mech.length_scale)
        for s, cols in self.tree.springs:
            self.scale[cols] = np.where(np.array(s.axes) < 3, mech.length_scale, 1.0)
        self.la = Constrained(self.free, self.scale, nv)
        pin.framesForwardKinematics(model, self.data, self.q0)
        self.M0 = self.data.oMf[self.point].copy()
        self.idle = self.la.set_idle(self.K, self.kinematics(self.q0)[1])       # zero-energy motions

    # -- pieces of the equations ------------------------------------------------------------------
    def kinematics(self, q):
        """At the augmented configuration ``q``: the closure residual c (m | rad), its Jacobian J_c
        ``(m, nv)``, the Jacobian J_o ``(6, nv)`` of the load's frame (o or the tool, base axes) and its placement."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)

        def J(f):
            return pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)

        res, jac = [], []
        for f1, f2, kind in self.closures:
            M1, M2, J1, J2 = data.oMf[f1], data.oMf[f2], J(f1), J(f2)
            if kind == "6d":
                Rrel = M1.rotation.T @ M2.rotation
                res.append(pin.log3(Rrel))
                jac.append(pin.Jlog3(Rrel) @ M2.rotation.T @ (J2[3:] - J1[3:]))
            res.append(M2.translation - M1.translation)
            jac.append(J2[:3] - J1[:3])
        c = np.concatenate(res) if res else np.zeros(0)
        A = np.concatenate(jac) if jac else np.zeros((0, model.nv))
        return c, A, J(self.point), data.oMf[self.point].copy()

    def _forces(self, q, lam, w, s):
        """s·(g(q) − J_oᵀ·w) + J_cᵀ·λ: the configuration-dependent generalised forces (nv,)."""
        _, A, Jo, _ = self.kinematics(q)
        f = A.T @ lam - s * (Jo.T @ w)
        if s and self.gravity.any():
            f += s * (pin.computeGeneralizedGravity(self.model, self.data, q) - self.weights)
        return f

    def _tangent(self, q, lam, w, s) -> np.ndarray:
        """H = K + ∂(s·(g − J_oᵀ·w) + J_cᵀ·λ)/∂v (nv, nv): from the Jacobians (:mod:`pmstiff.core.loads.tangent`)
        where every joint allows it, else :meth:`tangent_differences`."""
        if not (s and (np.any(w) or self.gravity.any()) or np.any(lam)):
            return self.K.copy()
        if self.mask is not None:
            return self.K + tangent.geometric(self, self.mask, q, lam, w, s)
        return self.tangent_differences(q, lam, w, s)

    def tangent_differences(self, q, lam, w, s) -> np.ndarray:
        """H by central differences of the exact generalised forces (the reference of the analytic one)."""
        nv = self.model.nv
        H = self.K.copy()
        for i in range(nv):
            h = 1e-6 * self.scale[i]
            e = np.zeros(nv)
            e[i] = h
            fp = self._forces(pin.integrate(self.model, q, e), lam, w, s)
            fm = self._forces(pin.integrate(self.model, q, -e), lam, w, s)
            H[:, i] += (fp - fm) / (2 * h)
        return H

    # -- the solver --------------------------------------------------------------------------------
    def _newton(self, q, lam, w, s):
        """Converged (q, λ) under ``s`` × (the wrench ``w`` and gravity), or None.

        The tangent is taken at the first iteration and again only when a step does not shrink
        the correction fourfold (a chord Newton: the residual is exact, so is the solution).
        """
        model = self.model
        solve, last = None, np.inf
        for _ in range(MAX_NEWTON):
            c, A, _, _ = self.kinematics(q)
            r = self.K @ pin.difference(model, self.q0, q) + self._forces(q, lam, w, s)
            if solve is None:
                solve = self.la.factor(self._tangent(q, lam, w, s), A)
            dv, dlam = solve(-r, -c)
            if not np.isfinite(dv).all():
                return None
            q, lam = pin.integrate(model, q, dv), lam + dlam
            size = np.abs(dv / self.scale).max()
            if size < 1e-12 and np.abs(c).max(initial=0.0) < 1e-11 * self.mech.length_scale:
                return q, lam
            if size > 0.25 * last:
                solve = None
            last = size
        return None

    def equilibrium(self, wrench, steps: int = 10, on_step=None, min_step: float = MIN_STEP,
                    start: tuple | None = None) -> Equilibrium:
        """The load stepping of docs/loads.md 5; ``on_step(s, D)`` runs after each converged step (load
        factor, platform displacement (6,)), ``min_step`` is the smallest increment (of the full load).

        ``start``: :attr:`Equilibrium.state` of a nearby problem (the previous point of a path, or the same
        point at a slightly different command) to try first, Newton at the full load from there
        (:meth:`_from_start`); the load stepping when that does not hold.
        """
        w_full = check_wrench(wrench)
        check_steps(steps)
        m0 = len(self.kinematics(self.q0)[0])
        out = None if start is None else self._from_start(start, w_full, m0)
        if out is not None:
            q, lam, H = out
            return self._result(q, lam, 1.0, w_full, False, "full load reached (Newton from a nearby solution)", H=H)
        q, lam, s, ds = self.q0.copy(), np.zeros(m0), 0.0, 1.0 / steps
        H_last = None
        eig0 = self.la.min_eig(self.K, self.kinematics(self.q0)[1], self.idle)[0]
        seen = [(0.0, eig0)]                            # (load factor, reduced tangent's lowest eigenvalue)
        rate = None                                     # the last accepted step's motion per unit load factor
        limit, message, limit_mode = False, "full load reached", None
        while s < 1.0 - 1e-15:
            target = 1.0 if s + ds > 1.0 - 1e-12 else s + ds
            out = self._newton(q, lam, w_full, target)
            ok = out is not None
            if ok:
                H = self._tangent(out[0], out[1], w_full, target)
                eig, _ = self.la.min_eig(H, self.kinematics(out[0])[1], self.idle)
                moved = np.abs(pin.difference(self.model, q, out[0]) / self.scale).max() / (target - s)
                # a step that moves far more than the last one did per unit load has jumped to
                # another branch (past a snap-through): not an equilibrium reached by the loading
                ok = eig > 0 and (rate is None or moved <= JUMP * rate)
            if ok:
                q, lam, s, rate, H_last = out[0], out[1], target, moved, H
                seen.append((s, eig))
                if on_step is not None:
                    on_step(s, self.displacement(q))
                continue
            ds /= 2
            if ds < min_step:
                H = self._tangent(q, lam, w_full, s)
                eig, motion = self.la.min_eig(H, self.kinematics(q)[1], self.idle)
                if eig < 1e-2 * eig0 or _folds_near(seen, s, min_step):
                    limit = True
                    Jo = self.kinematics(q)[2]
                    mode = Jo @ motion
                    mode /= np.abs(mode).max() if np.abs(mode).max() > 0 else 1.0
                    limit_mode = mode
                    H_last = H
                    message = (f"limit point at load factor {s:.6g}: the tangent stiffness loses positive "
                               f"definiteness; the platform's mode there (at {self.at}, base axes) "
                               f"{np.array2string(mode, precision=3, suppress_small=True)}")
                    break
                raise ConvergenceError(f"{self.mech.name}: the nonlinear equilibrium did not converge beyond load "
                                       f"factor {s:.6g} of the load (wrench {w_full.tolist()} N, N·m; gravity "
                                       f"{self.gravity.tolist()} m/s²); the tangent is "
                                       "still positive definite there, so this is not a limit point")
        return self._result(q, lam, s, w_full, limit, message, limit_mode, H_last)

    def _from_start(self, start: tuple, w: np.ndarray, m: int):
        """(q, λ, H) at the full load by Newton from ``start`` = (Δ, λ) of a nearby problem, Δ applied at this
        problem's unloaded configuration; None when the start does not fit this tree, Newton does not converge,
        the state is not stable (the reduced tangent not positive definite), or Newton moved it further than
        half the start's own deflection (another branch than the neighbour's: left to the load stepping)."""
        dv, lam = start
        if np.shape(dv) != (self.model.nv,) or np.shape(lam) != (m,):
            return None
        q = pin.integrate(self.model, self.q0, dv)
        out = self._newton(q, np.array(lam, float), w, 1.0)
        if out is None:
            return None
        H = self._tangent(out[0], out[1], w, 1.0)
        moved = np.abs(pin.difference(self.model, q, out[0]) / self.scale).max()
        if not (moved <= 0.5 * np.abs(dv / self.scale).max()
                and self.la.min_eig(H, self.kinematics(out[0])[1], self.idle)[0] > 0):
            return None
        return out[0], out[1], H

    def displacement(self, q) -> np.ndarray:
        """The displacement D (6,) at ``at`` (o or the tool), base axes, of the configuration ``q``."""
        M = self.kinematics(q)[3]
        return np.concatenate([M.translation - self.M0.translation, pin.log3(M.rotation @ self.M0.rotation.T)])

    def _result(self, q, lam, s, w, limit, message, limit_mode=None, H=None) -> Equilibrium:
        """The record at the state (q, λ) under ``s`` × the load; ``H`` the tangent there when known."""
        c, A, Jo, M = self.kinematics(q)
        dR = M.rotation @ self.M0.rotation.T
        D = np.concatenate([M.translation - self.M0.translation, pin.log3(dR)])
        G = np.eye(6)
        G[3:, 3:] = pin.Jlog3(dR) @ dR.T
        # The platform is elastic in every direction (the linear K_M exists: checked at the start), so
        # C is invertible; near a limit point K_T is nearly singular, which is the point.
        K_T = np.linalg.inv(G @ self.la.compliance(self._tangent(q, lam, w, s) if H is None else H, A, Jo))
        change = pin.difference(self.model, self.q0, q)
        theta = {sp.name: change[cols] for sp, cols in self.tree.springs}
        return Equilibrium(D, float(s), K_T, self.tree.rigid(q), theta, limit, message, limit_mode, self.elements,
                           at=self.at, state=(change, np.array(lam, float)))

    def linear(self, wrench):
        """The first-order solution under ``wrench`` and the weight: (x (nv,), λ, Q (nv,)).

        x minimises ½·xᵀ·K·x − Qᵀ·x over the closure-keeping motions (locked actuators fixed),
        Q = J_oᵀ·w − g(q₀) + the members' own weight on their deflections (null-space form).

        Raises:
            SingularPoseError: the load drives a motion that deflects nothing.
        """
        w = check_wrench(wrench)
        c, A, Jo, _ = self.kinematics(self.q0)
        Q = Jo.T @ w + self.weights
        if self.gravity.any():
            Q = Q - pin.computeGeneralizedGravity(self.model, self.data, self.q0)
        Hn, N = self.la.reduced(self.K, A)
        S = self.scale[self.free]
        b = N.T @ (S * Q[self.free])
        ev, V = np.linalg.eigh((Hn + Hn.T) / 2)
        live = ev > 1e-12 * max(ev.max(), 1e-300)
        idle = V[:, ~live].T @ b
        if np.abs(idle).max(initial=0.0) > 1e-9 * max(np.abs(b).max(), 1e-300):
            raise SingularPoseError(f"{self.mech.name}: the load drives a motion that deflects no member, "
                                    "compliant joint or actuator (a mechanism); expected a machine that holds it")
        y = V[:, live] @ ((V[:, live].T @ b) / ev[live])
        x = np.zeros(self.model.nv)
        x[self.free] = S * (N @ y)
        lam = np.linalg.lstsq(A[:, self.free].T, Q[self.free] - (self.K @ x)[self.free], rcond=None)[0] \
            if A.shape[0] else np.zeros(0)
        return x, lam, Q

    def linear_deformation(self, wrench) -> np.ndarray:
        """D (6,) at ``at`` (o or the tool), base axes (m, rad): the first-order motion under the wrench (at the
        same point) and the weight."""
        return self.kinematics(self.q0)[2] @ self.linear(wrench)[0]
