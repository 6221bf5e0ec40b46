"""`Linkage`: the closed-loop kinematics of a description, the layout that the core modules share.

What a :class:`~pmstiff.core.mechanism.Mechanism` holds as its ``linkage``: the Pinocchio tree
(joints rebuilt), its closures, actuators, platform and task frames, with the indices and scales
the algorithms read (:attr:`kin_frames`, :attr:`closure_index`, :attr:`v_scale`, ...), placements
and Jacobians of chosen frames per configuration (:meth:`frame_batch`), assembly and mobility. In
the manner of Pinocchio's Model and Data: one ``pin.Data`` is kept, so a linkage is not
thread-safe; use one per thread (or per Dask task).
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pinocchio as pin

from ...batches import over_poses
from ...deprecation import deprecated
from ...errors import ConvergenceError, InputError, PmStiffWarning
from ..description.sidecar import TASK_COORDINATES, Closure, Description
from . import assembly, batch_assembly, cautions, compiled_closure, configuration, frames, reach, tree
from . import mobility as kinematics
from . import model as model_mod
from .mobility import Mobility

__all__ = ["Linkage"]


class Linkage:
    """The rigid closed-loop kinematics of a :class:`~pmstiff.core.description.sidecar.Description`."""

    def __init__(self, description: Description) -> None:
        self.description = description
        self.name = description.name or self.model.name

    # -- the Pinocchio objects -------------------------------------------------------------------
    @functools.cached_property
    def model(self) -> pin.Model:
        """The Pinocchio model of the tree, joints rebuilt by ``joint_name``/``joint_type``."""
        d = self.description
        known = model_mod.urdf_joints(d.urdf_text, d.urdf_source)
        for k, (name, _) in enumerate(d.joint_types):
            if name not in known:
                raise InputError(f"{d.source}: key joint_name[{k}]: joint {name!r} is not in the URDF "
                                 f"{d.urdf_source}; expected one of {sorted(known)}")
        return model_mod.build_model(d.urdf_text, d.joint_types, d.urdf_source)

    @functools.cached_property
    def data(self) -> pin.Data:
        """The working ``pin.Data`` of :attr:`model`."""
        return self.model.createData()

    @property
    def actuators(self) -> tuple[str, ...]:
        """Actuated joint names, in ``name_mot`` order (the order of actuator values)."""
        return self.description.actuators

    @property
    def closures(self) -> tuple[Closure, ...]:
        """Loop closures: frame pairs and kind (``6d`` | ``3d``)."""
        return self.description.closures

    @property
    def platform_frame(self) -> str | None:
        """The frame at the platform's reference point o (stiffness is given there)."""
        return self.description.platform

    @property
    def task(self):
        """The task specification (:class:`~pmstiff.core.description.sidecar.Task`) or ``None``."""
        return self.description.task

    @property
    def task_coordinates(self) -> tuple[str, ...]:
        """Names of the task coordinates (subset of x, y, z, rx, ry, rz); empty when none."""
        return () if self.task is None else self.task.coordinates

    @functools.cached_property
    def length_scale(self) -> float:
        """A size of the machine (m): scales lengths against rotations in rank decisions."""
        return model_mod.length_scale(self.model)

    @functools.cached_property
    def v_scale(self) -> np.ndarray:
        """``(nv,)`` scale of each velocity coordinate (:func:`pmstiff.core.kinematics.model.velocity_scale`)."""
        return model_mod.velocity_scale(self.model, self.length_scale)

    def frame_id(self, name: str) -> int:
        """Index of a frame of :attr:`model`.

        Raises:
            InputError: unknown frame.
        """
        if not self.model.existFrame(name):
            raise InputError(f"frame {name!r} is not in {self.name}; expected a link or joint name "
                             f"({', '.join(f.name for f in list(self.model.frames)[1:13])}, ...)")
        return model_mod.frame_id(self.model, name)

    @functools.cached_property
    def actuator_v(self) -> np.ndarray:
        """``(n_act,)`` velocity indices (idx_v) of the actuated joints."""
        return np.array([self.model.joints[self.model.getJointId(a)].idx_v for a in self.actuators], int)

    # -- checks ------------------------------------------------------------------------------------
    @functools.cached_property
    def unit_blocks(self) -> tuple[tuple[str, int, int, str], ...]:
        """``(joint, first q index, size, what)`` of each normalised part of q (quaternions, (cos, sin))."""
        return configuration.unit_blocks(self.model)

    def check_q(self, q, batch: bool = False, assembled: bool = False, on_invalid: str = "raise") -> np.ndarray:
        """``q`` as a float array ``(nq,)`` (or ``(N, nq)`` if ``batch``), checked row by row.

        Each row must be finite, with unit quaternions (spherical, free-flyer joints) and unit
        (cos, sin) pairs (continuous joints) within 1e-9; with ``assembled``, its closure residual
        (m | rad) at most :data:`pmstiff.core.kinematics.configuration.ASSEMBLED_TOL` × max(1, :attr:`length_scale`)
        (the residual of the whole batch evaluated at once).

        Args:
            on_invalid: ``"nan"`` returns the rows that fail as NaN rows instead of raising.

        Raises:
            InputError: not real numbers, wrong shape, or (``on_invalid="raise"``) a row that fails,
                the message naming the row, the value (or joint and norm, or the residual and the
                closure) and what was expected.
        """
        return configuration.check(self, q, batch, assembled, on_invalid)

    # -- placements and coordinates -----------------------------------------------------------------
    @functools.cached_property
    def kin_frames(self) -> tuple[int, ...]:
        """Frame ids the kinematics evaluates: both frames of each closure, the task and platform frames."""
        ids = []
        for c in self.closures:
            ids += [self.frame_id(c.frame1), self.frame_id(c.frame2)]
        if self.task is not None:
            ids.append(self.frame_id(self.task.frame))
        if self.platform_frame is not None:
            ids.append(self.frame_id(self.platform_frame))
        return tuple(dict.fromkeys(ids))

    @functools.cached_property
    def closure_index(self) -> tuple[tuple[int, int, str], ...]:
        """Per closure: the positions of its two frames in :attr:`kin_frames`, and its kind."""
        k = {fid: i for i, fid in enumerate(self.kin_frames)}
        return tuple((k[self.frame_id(c.frame1)], k[self.frame_id(c.frame2)], c.kind) for c in self.closures)

    @functools.cached_property
    def task_index(self) -> int:
        """Position of the task frame in :attr:`kin_frames`."""
        return self.kin_frames.index(self.frame_id(self.task.frame))

    # The cache holds at most 8 (mechanism, frames) entries, so it keeps at most 8 Mechanisms alive.
    @functools.lru_cache(maxsize=8)  # noqa: B019
    def support_mask(self, frame_ids: tuple[int, ...]) -> np.ndarray:
        """``(F, nv)`` which velocity coordinates move each of ``frame_ids`` (cached per tuple)."""
        return frames.support_mask(self.model, frame_ids)

    @functools.cached_property
    def tree_layout(self):
        """The compiled kinematics' layout (:mod:`pmstiff.core.kinematics.tree`), ``None`` where it does not apply."""
        return tree.layout(self.model)

    @functools.cached_property
    def compiled_kinematics(self) -> compiled_closure.Kinematics | None:
        """The compiled pass's arrays (:mod:`pmstiff.core.kinematics.compiled_closure`), ``None`` where it does not
        apply (a joint type the compiled tree does not know): batches then run on the numpy path."""
        return compiled_closure.kinematics(self)

    def frame_batch(self, qs, frame_ids, jacobians=True, joint_ids=(), **flags) -> frames.FrameBatch:
        """Placements (and Jacobians) of ``frame_ids`` at every configuration of ``qs`` (:func:`frames.evaluate`)."""
        return frames.evaluate(self.model, self.data, qs, frame_ids, self.support_mask(tuple(frame_ids)),
                               joint_ids, jacobians, layout=self.tree_layout, **flags)

    def placement(self, q, frame: str) -> frames.FramePose:
        """Where ``frame`` is at ``q`` ``(nq,)`` or ``(N, nq)``: :class:`~pmstiff.core.kinematics.frames.FramePose`
        (``translation`` m, ``rotation``, ``homogeneous``; a leading N for a batch). q first, as everywhere;
        the 0.3 order ``placement(frame, q)`` still works with a ``DeprecationWarning``.

        Raises:
            InputError: unknown frame or malformed ``q``.
        """
        if isinstance(q, str) and not isinstance(frame, str):
            deprecated("placement(frame, q)", "placement(q, frame)")
            q, frame = frame, q
        fid, q = self.frame_id(frame), self.check_q(q, batch=True)
        if q.ndim == 2:                                  # a batch: the compiled frames (to 1e-12)
            fb = self.frame_batch(q, (fid,), jacobians=False)
            return frames.FramePose(fb.p[:, 0], fb.R[:, 0])
        pin.forwardKinematics(self.model, self.data, q)
        M = pin.updateFramePlacement(self.model, self.data, fid)
        return frames.FramePose(np.array(M.translation), np.array(M.rotation))

    def closure_residual(self, q):
        """Largest closure error at ``q``: m for positions, rad for orientations (a float; ``(N,)`` for a
        batch ``(N, nq)``).

        Raises:
            InputError: malformed ``q``.
        """
        q = self.check_q(q, batch=True)
        if q.ndim == 2:
            r = configuration.residuals(self, q)
            return np.abs(r).max(1) if r.shape[1] else np.zeros(len(q))
        err = assembly.closure_error(self, q)[0]
        return float(np.abs(err).max()) if err.size else 0.0

    def task_values(self, q) -> dict:
        """``{coordinate: value}`` of the YAML's task coordinates at ``q`` (m | rad; floats, or ``(N,)`` arrays
        for a batch ``(N, nq)``).

        Raises:
            InputError: the description has no ``task``, or malformed ``q``.
        """
        if self.task is None:
            raise InputError(f"{self.description.source}: no key task; expected task: {{coordinates: "
                             "[...]}} to use task coordinates")
        M = self.placement(q, self.task.frame)
        if M.translation.ndim == 2:
            values = batch_assembly.task_values_batch(M.translation, M.rotation, None, self.task.rotation_order)[0]
            return {c: values[:, TASK_COORDINATES.index(c)] for c in self.task.coordinates}
        values = assembly.task_coordinates(M.translation, M.rotation, None, self.task.rotation_order)[0]
        return {c: float(values[TASK_COORDINATES.index(c)]) for c in self.task.coordinates}

    def actuator_values(self, q) -> np.ndarray:
        """``(n_act,)`` actuator values at ``q`` (m | rad), ``name_mot`` order; ``(N, n_act)`` for a batch."""
        q = self.check_q(q, batch=True)
        one = lambda qk: np.array([model_mod.joint_value(self.model, a, qk) for a in self.actuators])
        return np.array([one(qk) for qk in q]).reshape(len(q), -1) if q.ndim == 2 else one(q)

    # -- assembly ----------------------------------------------------------------------------------
    @functools.cached_property
    def start(self) -> np.ndarray:
        """``(nq,)`` the solver's start: ``home`` values, else 0 (mid-limits when 0 is outside)."""
        model = self.model
        q = pin.neutral(model)
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.nq == 1 and np.isfinite(lo[jm.idx_q]) and np.isfinite(hi[jm.idx_q]) \
                    and not lo[jm.idx_q] <= 0 <= hi[jm.idx_q]:
                q[jm.idx_q] = (lo[jm.idx_q] + hi[jm.idx_q]) / 2
        for name, value in self.description.home:
            i, vals = model_mod.joint_values(model, name, value)
            q[i:i + len(vals)] = vals
        return q

    @functools.cached_property
    def home(self) -> np.ndarray:
        """``(nq,)`` an assembled configuration near :attr:`start` (every joint free).

        Raises:
            ConvergenceError: the loops cannot be closed from the start configuration.
        """
        free = np.ones(self.model.nv, bool)
        return assembly.solve(self, self.start, free, None, "assembly from the home configuration")

    def assemble(self, actuators=None, task: dict | None = None, q0=None, on_invalid: str = "raise", *,
                 on_wave=None) -> np.ndarray:
        """Close the loops with the actuators, or the task coordinates, fixed.

        Args:
            actuators: ``(n_act,)`` values (m | rad) in ``name_mot`` order, or ``(N, n_act)``.
            task: ``{coordinate: value}`` for every task coordinate the YAML names; values may be
                arrays (broadcast together, flattened to N poses).
            q0: ``(nq,)`` start (default :attr:`home`).
            on_invalid: ``"nan"`` gives NaN (rows) where the loops do not close or the values are
                not finite.
            on_wave: for a batch, ``on_wave(done, N)`` after each wave of the continuation (poses tried
                so far, of N): a progress bar. Not called for a single pose.

        Returns:
            ``(nq,)``, or ``(N, nq)`` for a batch (continuation from solved neighbours,
            docs/format.md section 4): closure residual below 1e-12 (m | rad). A single pose more than
            0.1 (rad, or machine sizes) from ``q0``'s values, or that does not converge from ``q0``, is
            reached by continuation in steps along the line from ``q0``'s
            values to the target.

        Raises:
            InputError: neither or both of ``actuators`` and ``task``, wrong count or names, values
                that are not finite (with ``on_invalid="nan"``: NaN, rows of a batch).
            ConvergenceError: the loops do not close (unreachable or inconsistent values): the
                message names the closure (limb) or task coordinate where the residual is largest and,
                for a task pose, the limbs that do not reach it on their own
                (:mod:`pmstiff.core.kinematics.reach`); for a batch it names the pose's index and values.

        Warns:
            PmStiffWarning: a configuration puts a joint past its URDF limits (not enforced); a task angle of
                more than a full turn (degrees?) or a length over 100 machine sizes (mm?); once per mechanism,
                task coordinates that do not fix the platform at home.
        """
        cautions.warn_units(self, task, actuators)
        if task is not None and "_task_checked" not in self.__dict__:
            self.__dict__["_task_checked"] = words = kinematics.task_defect(self)
            if words:
                warnings.warn(words, PmStiffWarning, stacklevel=2)
        if assembly.is_batch(actuators, task, on_invalid):
            q = batch_assembly.assemble_batch(self, actuators, task, q0, on_invalid, on_wave)
        else:
            try:
                q = assembly.assemble(self, actuators, task, q0, on_invalid)
            except ConvergenceError as exc:
                if task is None:
                    raise
                raise reach.explained(self, exc, q0, task) from None
        cautions.warn_limits(self, q)
        return q

    # -- mobility ----------------------------------------------------------------------------------
    def _closure_jacobian(self, q) -> np.ndarray:
        return assembly.closure_error(self, q)[1]

    def mobility(self, q=None) -> Mobility:
        """Platform degrees of freedom at ``q`` (default :attr:`home`), actuators free and locked (for a batch
        ``(N, nq)``, one Mobility whose fields are ``(N,)``).

        The rank of the platform frame's twist over the joint motions that keep every loop
        closed (SVD on length-scaled Jacobians, relative tolerance 1e-9).

        Raises:
            InputError: no ``platform`` frame, or malformed ``q``.
        """
        return over_poses(lambda qk: kinematics.mobility(self, qk), q)

    def closed_loop_jacobian(self, q, frame: str | None = None) -> np.ndarray:
        """``(6, n_act)`` twist of ``frame`` (default: the platform) per unit actuator velocity; ``(N, 6, n_act)``
        for a batch ``(N, nq)``.

        LOCAL_WORLD_ALIGNED: at the frame's origin, base axes, linear rows first. The passive
        joints follow the closures by least squares, q̇_free = −J_free⁺·J_act·q̇_act (exact for a
        machine that is not redundantly actuated).

        Raises:
            InputError: unknown frame, no platform, malformed ``q``.
        """
        return over_poses(lambda qk: kinematics.closed_loop_jacobian(self, qk, frame), q)
