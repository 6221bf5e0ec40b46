"""The 2UPR–2PRU on Pinocchio: a thin adapter of the paper's pose (z, β, γ) over its :class:`~pmstiff.Mechanism`.

:class:`Manipulator` holds the design's URDF tree (:mod:`pmstiff.machines.upr_pru.urdf`) and YAML sidecar,
and the generic :attr:`~Manipulator.mechanism` built from them; its Pinocchio ``model`` is the mechanism's.
The closed forms (paper Eqs. 1–4, :mod:`~pmstiff.machines.upr_pru.kinematics`) are its fast path:
configurations, closure errors, the limbs' joint twists at o and the end points of the flexible links at
the closed-form assembly. The forward kinematics is the mechanism's assembly with the actuators fixed,
read back through the one pose ↔ task mapping (:mod:`~pmstiff.machines.upr_pru.task`). The three 6D
closures are also given as ``pin.RigidConstraintModel`` (:attr:`~Manipulator.constraint_models`, for
:func:`load`); tests/support/constraint_fk.py solves them as an independent second computation. All poses
are batch-first ``(z, beta, gamma)`` in SI.

One ``pin.Data`` is kept per manipulator: a :class:`Manipulator` is not
thread-safe; use one per thread.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from ...core.mechanism import Mechanism
from ...errors import ConvergenceError, InputError
from . import urdf
from .design import Design
from .kinematics import JOINTS, LIMBS, assemble
from .task import pose_of

URDF_DIR = Path(__file__).resolve().parents[4] / "urdf"
_GUESS_ITER = 30          # Gauss–Newton steps of the forward kinematics' start (Eq. 4 least squares)


class Manipulator:
    """A 2UPR–2PRU manipulator on Pinocchio (tree + 6D closures), SI units.

    Args:
        design: the geometry and material; ``None`` is the paper's Table 1. For
            ``Design()`` the checked-in ``urdf/`` files are used when present and
            written for that design; any other design is generated in memory.

    Raises:
        InputError: ``design`` is not a :class:`~pmstiff.machines.upr_pru.design.Design`.
    """

    def __init__(self, design: Design | None = None) -> None:
        if design is not None and not isinstance(design, Design):
            raise InputError(f"design = {design!r}: expected a pmstiff.Design or None")
        self.design = Design() if design is None else design

    def __repr__(self) -> str:
        built = f"nq={self.model.nq}" if "model" in self.__dict__ else "not built"
        source = self.source if "_texts" in self.__dict__ else "?"
        return f"Manipulator(design={self.design.name!r}, {built}, source={source})"

    # -- sources -----------------------------------------------------------------------
    @functools.cached_property
    def _texts(self) -> tuple[str, str, str]:
        if self.design == Design():
            paths = URDF_DIR / urdf.URDF_NAME, URDF_DIR / urdf.CLOSURES_NAME
            if all(p.is_file() for p in paths):
                urdf_text, closures_text = (p.read_text(encoding="utf-8") for p in paths)
                # Stale files (Design() changed since they were written) are ignored.
                if yaml.safe_load(closures_text).get("design") == self.design.to_dict():
                    return urdf_text, closures_text, str(URDF_DIR)
        return (*urdf.generate(self.design), "generated")

    @property
    def urdf_text(self) -> str:
        """The URDF of the open tree."""
        return self._texts[0]

    @property
    def closures_text(self) -> str:
        """The YAML sidecar: closures, actuated joints, flexible links, design."""
        return self._texts[1]

    @property
    def source(self) -> str:
        """Where the texts came from: the ``urdf/`` folder, or ``"generated"``."""
        return self._texts[2]

    @functools.cached_property
    def closures(self) -> dict:
        """The parsed YAML sidecar."""
        return yaml.safe_load(self.closures_text)

    @functools.cached_property
    def mechanism(self):
        """This manipulator as a generic :class:`pmstiff.Mechanism` (same URDF and sidecar)."""
        return Mechanism.from_texts(self.urdf_text, self.closures_text,
                                    source=f"{urdf.CLOSURES_NAME} ({self.source})")

    # -- Pinocchio objects ---------------------------------------------------------------
    @functools.cached_property
    def model(self) -> pin.Model:
        """The Pinocchio model of the tree (nq = nv = 16): :attr:`mechanism`'s."""
        return self.mechanism.model

    @functools.cached_property
    def data(self) -> pin.Data:
        """The working ``pin.Data`` of :attr:`model` used by every method (not the mechanism's)."""
        return self.model.createData()

    @functools.cached_property
    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry (primitives only) of the tree."""
        return pin.buildGeomFromUrdfString(self.model, self.urdf_text, pin.GeometryType.VISUAL)

    @functools.cached_property
    def constraint_models(self) -> list[pin.RigidConstraintModel]:
        """The 6D closures of the sidecar's ``closed_loop`` pairs (LOCAL frames)."""
        out = []
        for (name1, name2), kind in zip(self.closures["closed_loop"], self.closures["type"]):
            if kind != "6D":
                raise InputError(f"closure type {kind!r} of {name1}-{name2}: expected '6D'")
            f1, f2 = (self.model.frames[self._frame_id(n)] for n in (name1, name2))
            cm = pin.RigidConstraintModel(pin.ContactType.CONTACT_6D, self.model,
                                          f1.parentJoint, f1.placement,
                                          f2.parentJoint, f2.placement, pin.ReferenceFrame.LOCAL)
            cm.name = f"{name1}-{name2}"
            out.append(cm)
        return out

    @functools.cached_property
    def actuation(self) -> np.ndarray:
        """``(4,)`` indices in q (= in v) of the actuated joints, upr1, upr2, pru3, pru4."""
        return np.array([self.model.joints[self.model.getJointId(n)].idx_q
                         for n in self.closures["actuated"]], dtype=int)

    # -- names ------------------------------------------------------------------------------
    @property
    def joint_names(self) -> tuple[str, ...]:
        """The 16 movable joints, limb by limb in URDF order."""
        return tuple(urdf.joint_names())

    def joints_of(self, limb: str) -> tuple[str, ...]:
        """The four joints of ``limb`` (``"upr1"`` … ``"pru4"``), URDF order.

        Raises:
            InputError: unknown limb name.
        """
        if limb not in LIMBS:
            raise InputError(f"limb {limb!r}: expected one of {LIMBS}")
        return tuple(f"{limb}_{j}" for j in JOINTS[limb])

    @property
    def platform_frame(self) -> str:
        """The frame of the platform at o (on chain upr1)."""
        return self.closures["platform"]

    @property
    def tip_frames(self) -> tuple[str, ...]:
        """Each limb's tip frame at o with the platform orientation."""
        return tuple(self.closures["flexible_links"][limb]["tip"] for limb in LIMBS)

    @property
    def from_frames(self) -> tuple[str, ...]:
        """Each flexible link's base-side end frame, at B_i."""
        return tuple(self.closures["flexible_links"][limb]["from"] for limb in LIMBS)

    @property
    def to_frames(self) -> tuple[str, ...]:
        """Each flexible link's platform-side end frame, at A_i."""
        return tuple(self.closures["flexible_links"][limb]["to"] for limb in LIMBS)

    def _frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise InputError(f"frame {name!r} is not in the model: expected one of "
                             f"{[f.name for f in self.model.frames]}")
        return self.model.getFrameId(name)

    @functools.cached_property
    def _q_index(self) -> np.ndarray:
        """idx_q of the 16 joints in :func:`pmstiff.machines.upr_pru.urdf.joint_names` order."""
        return np.array([self.model.joints[self.model.getJointId(n)].idx_q
                         for n in self.joint_names], dtype=int)

    @functools.cached_property
    def _limb_columns(self) -> np.ndarray:
        """``(4, 4)`` idx_v of each limb's joints, URDF order."""
        return np.array([[self.model.joints[self.model.getJointId(f"{limb}_{j}")].idx_v
                          for j in JOINTS[limb]] for limb in LIMBS], dtype=int)

    @functools.cached_property
    def _ids(self) -> dict:
        # Plain ints: Boost.Python refuses numpy.int64 where Pinocchio wants a frame id.
        ids = {key: tuple(int(self._frame_id(n)) for n in names)
               for key, names in (("tip", self.tip_frames), ("from", self.from_frames),
                                  ("to", self.to_frames))}
        ids["platform"] = self._frame_id(self.platform_frame)
        return ids

    # -- kinematics -------------------------------------------------------------------------
    def inverse_kinematics(self, z, beta, gamma, on_unreachable: str = "raise") -> np.ndarray:
        """Actuator values (paper Eq. 4): UPR strokes, PRU slider heights, ``(..., 4)`` m.

        Raises:
            UnreachablePoseError: a PRU limb cannot reach (the message names it).
            InputError: malformed poses.
        """
        return assemble(self.design, z, beta, gamma, on_unreachable).q

    def configuration(self, z, beta, gamma) -> np.ndarray:
        """The Pinocchio configuration of the closed-form assembly, ``(..., nq)`` (rad | m).

        Raises:
            UnreachablePoseError, InputError: as :func:`pmstiff.machines.upr_pru.kinematics.assemble`.
        """
        joints = assemble(self.design, z, beta, gamma).joints
        q = np.zeros(joints.shape[:-2] + (self.model.nq,))
        q[..., self._q_index] = joints.reshape(joints.shape[:-2] + (16,))
        return q

    def _each_pose(self, z, beta, gamma):
        """Configurations of a batch, flattened to ``(N, nq)``, and the batch shape."""
        q = self.configuration(z, beta, gamma)
        return q.reshape(-1, self.model.nq), q.shape[:-1]

    def closure_residual(self, z, beta, gamma) -> float | np.ndarray:
        """Largest closure error of the four chains at the closed-form configuration.

        Compares the ``platform`` frame with every other tip frame: translation (m)
        and ``|log3(R1ᵀ R2)|`` (rad). A float for one pose, ``(...)`` for a batch.

        Raises:
            UnreachablePoseError, InputError: as :meth:`configuration`.
        """
        model, data, ids = self.model, self.data, self._ids
        qs, shape = self._each_pose(z, beta, gamma)
        out = np.empty(len(qs))
        for n, q in enumerate(qs):
            pin.forwardKinematics(model, data, q)
            M1 = pin.updateFramePlacement(model, data, ids["platform"])
            worst = 0.0
            for fid in ids["tip"][1:]:
                M2 = pin.updateFramePlacement(model, data, fid)
                worst = max(worst, np.abs(M2.translation - M1.translation).max(),
                            np.linalg.norm(pin.log3(M1.rotation.T @ M2.rotation)))
            out[n] = worst
        return float(out[0]) if shape == () else out.reshape(shape)

    @functools.cached_property
    def home(self) -> np.ndarray:
        """``(nq,)`` the closed-form configuration at z = mean(z_range), β = γ = 0."""
        return self.configuration(float(np.mean(self.design.z_range)), 0.0, 0.0)

    def forward_kinematics(self, q_actuators) -> tuple:
        """Pose (z, β, γ) of given actuator values, by closing the loops numerically.

        :meth:`pmstiff.Mechanism.assemble` of :attr:`mechanism` with the actuators fixed (the loops
        closed by the engine to 1e-12), read back through :func:`pmstiff.machines.upr_pru.task.pose_of`.
        The engine starts from the closed-form configuration of the pose whose paper Eq. 4 actuator values
        are nearest (least squares): the engine's own continuation interpolates all four actuators, off
        the assembled set, and does not reach every pose from :attr:`home`.

        Args:
            q_actuators: ``(..., 4)`` UPR strokes and PRU slider heights (m).

        Returns:
            (z, beta, gamma) in m, rad, rad: floats for one input, ``(...)`` arrays
            for a batch.

        Raises:
            InputError: not an array of 4 finite numbers, or a UPR stroke <= 0.
            ConvergenceError: the loops do not close to 1e-12 (e.g. inconsistent
                actuator values: four actuators for three degrees of freedom).
        """
        qa = _check_actuators(q_actuators)
        flat = qa.reshape(-1, 4)
        mech = self.mechanism
        out = np.empty((len(flat), 3))
        for n, values in enumerate(flat):
            try:
                q = mech.assemble(actuators=values, q0=self._start_near(values))
            except ConvergenceError as exc:
                raise ConvergenceError(
                    f"forward kinematics of q = {values.tolist()!r} m did not converge: {exc}; expected "
                    "actuator values of an assembled pose (four actuators drive three degrees of freedom)") from None
            out[n] = pose_of(mech.task_values(q))
        if qa.ndim == 1:
            return tuple(float(v) for v in out[0])
        return tuple(out[:, k].reshape(qa.shape[:-1]) for k in range(3))

    def _start_near(self, values: np.ndarray) -> np.ndarray:
        """``(nq,)`` the closed-form configuration of the pose whose Eq. 4 actuator values are nearest
        ``values`` (least squares, Gauss–Newton from z = mean(z_range), β = γ = 0): the engine's start.
        The engine's own continuation interpolates all four actuators, which leaves the assembled set
        (four actuators, three degrees of freedom); this start is already on it, or next to it."""
        pose = np.array([float(np.mean(self.design.z_range)), 0.0, 0.0])

        def residual(p):
            return assemble(self.design, *p, on_unreachable="nan").q - values

        r = residual(pose)
        for _ in range(_GUESS_ITER):
            h = 1e-7 * np.array([max(1.0, abs(pose[0])), 1.0, 1.0])
            J = np.stack([(residual(pose + dp) - residual(pose - dp)) / (2 * h[k])
                          for k, dp in enumerate(np.diag(h))], axis=1)
            if not (np.isfinite(J).all() and np.isfinite(r).all()):
                break
            step, share = np.linalg.lstsq(J, -r, rcond=None)[0], 1.0
            while share > 1e-3:                                 # backtrack: stay reachable, go down
                trial = pose + share * step
                r_trial = residual(trial)
                if np.isfinite(r_trial).all() and np.abs(trial[1:]).max() < np.pi / 2 and trial[0] > 0 \
                        and np.linalg.norm(r_trial) < np.linalg.norm(r):
                    break
                share /= 2
            else:
                break
            pose, r = trial, r_trial
            if np.linalg.norm(share * step) < 1e-15:
                break
        return self.configuration(*pose)

    def limb_jacobians(self, z, beta, gamma) -> np.ndarray:
        """Twists of each limb's joints at o, base axes, linear first: ``(..., 4, 6, 4)``.

        Limb k's block is the LOCAL_WORLD_ALIGNED Jacobian of its tip frame restricted
        to its four joint columns (URDF order): m/rad | m/m for linear rows, rad/rad |
        rad/m for angular rows.

        Raises:
            UnreachablePoseError, InputError: as :meth:`configuration`.
        """
        model, data = self.model, self.data
        tips, cols = self._ids["tip"], self._limb_columns
        qs, shape = self._each_pose(z, beta, gamma)
        out = np.empty((len(qs), 4, 6, 4))
        for n, q in enumerate(qs):
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            for k in range(4):
                J = pin.getFrameJacobian(model, data, tips[k], pin.LOCAL_WORLD_ALIGNED)
                out[n, k] = J[:, cols[k]]
        return out.reshape(shape + (4, 6, 4))

    def link_endpoints(self, z, beta, gamma) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """End points of the flexible links and the platform centre, from Pinocchio.

        Returns:
            (A, B, o): ``(..., 4, 3)`` platform-side (``to``) and base-side (``from``)
            frame origins of each limb's link, and ``(..., 3)`` the ``platform``
            frame origin, all in O-xyz (m).

        Raises:
            UnreachablePoseError, InputError: as :meth:`configuration`.
        """
        model, data, ids = self.model, self.data, self._ids
        qs, shape = self._each_pose(z, beta, gamma)
        A, B, o = np.empty((len(qs), 4, 3)), np.empty((len(qs), 4, 3)), np.empty((len(qs), 3))
        for n, q in enumerate(qs):
            pin.forwardKinematics(model, data, q)
            for k in range(4):
                A[n, k] = pin.updateFramePlacement(model, data, ids["to"][k]).translation
                B[n, k] = pin.updateFramePlacement(model, data, ids["from"][k]).translation
            o[n] = pin.updateFramePlacement(model, data, ids["platform"]).translation
        return A.reshape(shape + (4, 3)), B.reshape(shape + (4, 3)), o.reshape(shape + (3,))


def load(design: Design | None = None) -> tuple[pin.Model, pin.GeometryModel,
                                                 list[pin.RigidConstraintModel], np.ndarray]:
    """Pinocchio objects of a 2UPR–2PRU manipulator, in the style of robot loaders.

    Returns:
        (model, visual_model, constraint_models, actuation): the tree model, its
        visual geometry, the three 6D closures, and ``(4,)`` the q indices of the
        actuated joints (upr1, upr2, pru3, pru4).
    """
    robot = Manipulator(design)
    return robot.model, robot.visual_model, robot.constraint_models, robot.actuation


def _check_actuators(q_actuators) -> np.ndarray:
    try:
        qa = np.asarray(q_actuators, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"actuator values {q_actuators!r}: expected 4 numbers (m)") from None
    if qa.ndim == 0 or qa.shape[-1] != 4:
        raise InputError(f"actuator values of shape {qa.shape} ({q_actuators!r}): "
                         "expected shape (..., 4): q1, q2 (UPR strokes), q3, q4 (PRU sliders) in m")
    if not np.isfinite(qa).all():
        raise InputError(f"actuator values {qa.tolist()!r}: expected finite numbers (m)")
    if (qa[..., :2] <= 0).any():
        raise InputError(f"actuator values {qa.tolist()!r}: expected UPR strokes q1, q2 > 0 (m)")
    return qa
