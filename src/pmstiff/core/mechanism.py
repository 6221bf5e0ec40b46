"""`Mechanism`: a parallel manipulator from a URDF and its YAML sidecar (docs/format.md).

The public object of the generic engine: loading and checking the description, the
Pinocchio tree with its closures and actuation, closed-loop kinematics (assembly, residual,
mobility, task coordinates) and, through :mod:`pmstiff.core.stiffness`, the elastostatic
stiffness. ``q`` is always Pinocchio's configuration vector of :attr:`Mechanism.model`.

One ``pin.Data`` is kept per mechanism: a :class:`Mechanism` is not thread-safe; use one per
thread (or per Dask task).
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import InputError
from . import assembly, batch_assembly, frames, kinematics, loads, plausibility, tree
from . import description as desc_mod
from . import model as model_mod
from .description import TASK_COORDINATES, Closure, Description, Member
from .inertia import mass_summary
from .kinematics import Mobility
from .limbs import limb_wrenches
from .modes import ModalModel
from .stiffness import StiffnessModel
from .summary import summary

__all__ = ["Mechanism", "Mobility"]

class Mechanism:
    """A closed-loop mechanism: tree, closures, actuators, platform, elastic data.

    Build it with :meth:`load` or :meth:`from_texts`.
    """

    def __init__(self, description: Description) -> None:
        self.description = description
        self.name = description.name or self.model.name
        kinematics.check_topology(self)
        plausibility.check(self)                    # warns on what looks like a unit slip

    # -- construction --------------------------------------------------------------------------
    @classmethod
    def load(cls, first: str | Path, second: str | Path | None = None) -> "Mechanism":
        """``Mechanism.load("robot.urdf", "robot.yaml")`` or ``Mechanism.load("robot.yaml")``.

        With one argument the YAML names its URDF (key urdf``, relative to the YAML file).

        Raises:
            InputError: a file cannot be read, or the description is malformed (the message
                names the file and the key).
        """
        if second is None:
            urdf_path, yaml_path = None, Path(first)
        else:
            urdf_path, yaml_path = Path(first), Path(second)
            if urdf_path.suffix.lower() in (".yaml", ".yml") and yaml_path.suffix.lower() == ".urdf":
                urdf_path, yaml_path = yaml_path, urdf_path
        yaml_text = _read(yaml_path, "YAML sidecar")
        if second is None and (yaml_path.suffix.lower() in (".urdf", ".xml") or yaml_text.lstrip().startswith("<")):
            raise InputError(f"{str(yaml_path)!r} is a URDF: a machine also needs its YAML sidecar (closures, "
                             "actuated joints, elastic data; docs/format.md). Pass both, "
                             f"Mechanism.load({str(yaml_path)!r}, 'robot.yaml'), or give the sidecar alone "
                             f"with the key `urdf: {yaml_path.name}`: Mechanism.load('robot.yaml')")
        urdf_text = None if urdf_path is None else _read(urdf_path, "URDF")
        return cls.from_texts(urdf_text, yaml_text, base_dir=yaml_path.parent, source=str(yaml_path),
                              urdf_source=None if urdf_path is None else str(urdf_path))

    @classmethod
    def from_texts(cls, urdf_text: str | None, yaml_text: str, base_dir: str | Path | None = None,
                   source: str = "<yaml>", urdf_source: str | None = None) -> "Mechanism":
        """A mechanism from the URDF and YAML texts (for generators: nothing is written).

        ``urdf_text=None`` reads the URDF the YAML names, relative to ``base_dir``.

        Raises:
            InputError: as :meth:`load`.
        """
        d = desc_mod.parse(yaml_text, source, urdf_text, base_dir, urdf_source or f"{source} (URDF)")
        return cls(d)

    def __repr__(self) -> str:
        return (f"Mechanism({self.name!r}, nq={self.model.nq}, nv={self.model.nv}, "
                f"closures={len(self.closures)}, actuators={len(self.actuators)})")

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
        """The task specification (:class:`~pmstiff.core.description.Task`) or ``None``."""
        return self.description.task

    @property
    def task_coordinates(self) -> tuple[str, ...]:
        """Names of the task coordinates (subset of x, y, z, rx, ry, rz); empty when none."""
        return () if self.task is None else self.task.coordinates

    @property
    def members(self) -> tuple[Member, ...]:
        """Flexible members (beams between two frames)."""
        return self.description.members

    @functools.cached_property
    def joint_compliances(self) -> dict[str, np.ndarray]:
        """``{joint: (6, 6) stiffness}`` (N/m, N, N·m/rad) in the joint frame; ``inf`` = rigid axis."""
        return {jc.joint: np.array(jc.stiffness) for jc in self.description.joint_compliances}

    @functools.cached_property
    def actuator_stiffness(self) -> dict[str, float]:
        """``{actuated joint: k}`` (N/m | N·m/rad) of compliant actuators; the others are rigid."""
        return dict(self.description.actuator_stiffness)

    @property
    def has_elastic(self) -> bool:
        """Whether any member, joint or actuator compliance is given."""
        return bool(self.members or self.joint_compliances or self.actuator_stiffness)

    @functools.cached_property
    def length_scale(self) -> float:
        """A size of the machine (m): scales lengths against rotations in rank decisions."""
        return model_mod.length_scale(self.model)

    @functools.cached_property
    def v_scale(self) -> np.ndarray:
        """``(nv,)`` scale of each velocity coordinate (:func:`pmstiff.core.model.velocity_scale`)."""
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
    # -- placements and coordinates -----------------------------------------------------------------
    def check_q(self, q, batch: bool = False) -> np.ndarray:
        """``q`` as a float array ``(nq,)`` (or ``(N, nq)`` if ``batch``). Raises: InputError."""
        try:
            qa = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"configuration {q!r}: expected {self.model.nq} numbers") from None
        if qa.ndim == 0 or qa.shape[-1] != self.model.nq or (qa.ndim > 1 and not batch):
            raise InputError(f"configuration of shape {qa.shape}: expected ({self.model.nq},) "
                             + ("or (N, nq)" if batch else "") + f" for {self.name}")
        if not np.isfinite(qa).all():
            raise InputError("configuration: expected finite numbers (rad | m)")
        return qa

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
        """The compiled kinematics' layout (:mod:`pmstiff.core.tree`), ``None`` where it does not apply."""
        return tree.layout(self.model)

    def frame_batch(self, qs, frame_ids, jacobians=True, joint_ids=(), **flags) -> frames.FrameBatch:
        """Placements (and Jacobians) of ``frame_ids`` at every configuration of ``qs`` (:func:`frames.evaluate`)."""
        return frames.evaluate(self.model, self.data, qs, frame_ids, self.support_mask(tuple(frame_ids)),
                               joint_ids, jacobians, layout=self.tree_layout, **flags)

    def placement(self, frame: str, q) -> pin.SE3:
        """Pose ``oMf`` of any frame at configuration ``q`` ``(nq,)``.

        Raises:
            InputError: unknown frame or malformed ``q``.
        """
        fid, q = self.frame_id(frame), self.check_q(q)
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, fid).copy()

    def closure_residual(self, q) -> float:
        """Largest closure error at ``q``: m for positions, rad for orientations.

        Raises:
            InputError: malformed ``q``.
        """
        err = assembly.closure_error(self, self.check_q(q))[0]
        return float(np.abs(err).max()) if err.size else 0.0

    def task_values(self, q) -> dict[str, float]:
        """``{coordinate: value}`` of the YAML's task coordinates at ``q`` (m | rad).

        Raises:
            InputError: the description has no ``task``, or malformed ``q``.
        """
        if self.task is None:
            raise InputError(f"{self.description.source}: no key task; expected task: {{coordinates: "
                             "[...]}} to use task coordinates")
        M = self.placement(self.task.frame, q)
        values = assembly.task_coordinates(M.translation, M.rotation, None, self.task.rotation_order)[0]
        return {c: float(values[TASK_COORDINATES.index(c)]) for c in self.task.coordinates}

    def actuator_values(self, q) -> np.ndarray:
        """``(n_act,)`` actuator values at ``q`` (m | rad), ``name_mot`` order."""
        q = self.check_q(q)
        return np.array([model_mod.joint_value(self.model, a, q) for a in self.actuators])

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

    def assemble(self, actuators=None, task: dict | None = None, q0=None, on_invalid: str = "raise") -> np.ndarray:
        """Close the loops with the actuators, or the task coordinates, fixed.

        Args:
            actuators: ``(n_act,)`` values (m | rad) in ``name_mot`` order, or ``(N, n_act)``.
            task: ``{coordinate: value}`` for every task coordinate the YAML names; values may be
                arrays (broadcast together, flattened to N poses).
            q0: ``(nq,)`` start (default :attr:`home`).
            on_invalid: ``"nan"`` gives NaN (rows) where the loops do not close.

        Returns:
            ``(nq,)``, or ``(N, nq)`` for a batch (continuation from solved neighbours,
            docs/format.md section 4): closure residual below 1e-12 (m | rad).

        Raises:
            InputError: neither or both of ``actuators`` and ``task``, wrong count or names.
            ConvergenceError: the loops do not close (unreachable or inconsistent values); for a
                batch the message names the pose's index and values.
        """
        if assembly.is_batch(actuators, task, on_invalid):
            return batch_assembly.assemble_batch(self, actuators, task, q0, on_invalid)
        return assembly.assemble(self, actuators, task, q0, on_invalid)

    # -- mobility ----------------------------------------------------------------------------------
    def _closure_jacobian(self, q) -> np.ndarray:
        return assembly.closure_error(self, q)[1]

    def mobility(self, q=None) -> Mobility:
        """Platform degrees of freedom at ``q`` (default :attr:`home`), actuators free and locked.

        The rank of the platform frame's twist over the joint motions that keep every loop
        closed (SVD on length-scaled Jacobians, relative tolerance 1e-9).

        Raises:
            InputError: no ``platform`` frame, or malformed ``q``.
        """
        return kinematics.mobility(self, q)

    def closed_loop_jacobian(self, q, frame: str | None = None) -> np.ndarray:
        """``(6, n_act)`` twist of ``frame`` (default: the platform) per unit actuator velocity.

        LOCAL_WORLD_ALIGNED: at the frame's origin, base axes, linear rows first. The passive
        joints follow the closures by least squares, q̇_free = −J_free⁺·J_act·q̇_act (exact for a
        machine that is not redundantly actuated).

        Raises:
            InputError: unknown frame, no platform, malformed ``q``.
        """
        return kinematics.closed_loop_jacobian(self, q, frame)

    # -- text ------------------------------------------------------------------------------------------
    def describe_missing_elastic(self) -> str | None:
        """``None`` when elastic data exist, else which keys to add (docs/format.md section 3)."""
        if self.has_elastic:
            return None
        return (f"{self.description.source}: no elastic data (keys `elastic.members`, `elastic.joints`, "
                "`elastic.actuators` or `flexible_links`); the kinematics work, the stiffness needs members "
                "with section and material (docs/format.md section 3)")

    def summary(self) -> str:
        """A text summary for ``pmstiff check``: limbs, joints, closures, mobility, members, masses."""
        return summary(self) + mass_summary(self)

    # -- stiffness (pmstiff.core.stiffness) ------------------------------------------------------------
    @functools.cached_property
    def _stiffness(self):
        return StiffnessModel(self)

    def stiffness(self, q, on_invalid: str = "raise", method: str = "auto") -> np.ndarray:
        """K_M ``(6, 6)`` (N/m, N, N·m/rad) at the platform frame's origin, base axes, linear first.

        ``q`` ``(nq,)`` or a batch ``(N, nq)`` → ``(N, 6, 6)``. ``method``: ``"energy"`` (strain energy
        minimised over every closure-keeping motion, any mechanism), ``"limbs"`` (screw view, serial
        limbs only; the same K_M, faster) or ``"auto"`` (limbs when the limbs are serial, per pose
        falling back to the energy method). ``on_invalid="nan"`` gives NaN at singular poses
        instead of raising.

        Raises:
            InputError: no elastic data (the message names the keys to add), malformed ``q``.
            SingularPoseError: the locked mechanism keeps a mobility, or K_M is singular by
                :data:`pmstiff.core.conditioning.SINGULAR_CONDITION`.
        """
        return self._stiffness.stiffness(q, on_invalid, method)

    def compliance(self, q, on_invalid: str = "raise", method: str = "auto") -> np.ndarray:
        """C_M = K_M⁻¹ ``(6, 6)`` or ``(N, 6, 6)`` (m/N, 1/N, rad/(N·m)); Raises as :meth:`stiffness`."""
        return self._stiffness.compliance(q, on_invalid, method)

    def deformation(self, q, wrench, on_invalid: str = "raise", method: str = "auto", gravity=None) -> np.ndarray:
        """D_M = C_M·W_M ``(6,)`` | ``(N, 6)`` (m, rad) under a wrench ``(6,)`` | ``(N, 6)`` (N, N·m) at o,
        plus, with ``gravity`` (m/s², base axes; None: no weight), the first-order deflection under the
        machine's own weight (docs/loads.md).

        Raises:
            InputError: malformed wrench or gravity; otherwise as :meth:`stiffness`.
        """
        if gravity is not None:
            return loads.deformation(self, q, wrench, gravity, on_invalid, method)
        return self._stiffness.deformation(q, wrench, on_invalid, method)

    def stiffness_index(self, q, wrench, on_invalid: str = "raise", method: str = "auto"):
        """κ = 1 / (W_Mᵀ·C_M·W_M) (J⁻¹): a float, or ``(N,)`` for a batch. Raises as :meth:`deformation`."""
        return self._stiffness.stiffness_index(q, wrench, on_invalid, method)

    def solve(self, q, wrench, gravity=None):
        """The full linear solution under a wrench (and the weight, with ``gravity``):
        :class:`pmstiff.core.stiffness.Solution`; with gravity its ``actuator_forces`` hold every actuator."""
        if gravity is not None:
            return loads.solve(self, q, wrench, gravity)
        return self._stiffness.solve(q, wrench)

    def equilibrium(self, q, wrench, gravity=None, steps: int = 10, elements: int = 1):
        """Geometrically nonlinear equilibrium under ``wrench`` (N, N·m at o, base axes) and ``gravity``
        (m/s², base axes; None: no weight), from the unloaded assembled ``q`` in ``steps`` load steps, each
        member ``elements`` springs in a row (1: the VJM convention): :class:`pmstiff.core.nonlinear.Equilibrium`.

        Raises:
            ConvergenceError: no equilibrium beyond some load factor that is not a limit point.
            InputError, SingularPoseError: as :meth:`stiffness`.
        """
        return loads.equilibrium(self, q, wrench, gravity, steps, elements)

    def tangent_stiffness(self, q, wrench, gravity=None, elements: int = 1) -> np.ndarray:
        """K_T = K_0 + K_C (6, 6) at o, base axes (N/m | N·m/rad), at the equilibrium under the load.

        Raises:
            SingularPoseError: a limit point comes before the full load. Others as :meth:`equilibrium`.
        """
        return loads.tangent_stiffness(self, q, wrench, gravity, elements)

    # -- masses and modes (pmstiff.core.inertia, pmstiff.core.modes) ------------------------------------
    @functools.cached_property
    def _modal(self):
        return ModalModel(self)

    def mass_matrix(self, q) -> np.ndarray:
        """Reflected inertia ``(6, 6)`` (kg, kg·m, kg·m²) at o, base axes, linear first: kinetic energy
        ½·δᵀ·M·δ when the platform moves by δ, the rest with least strain energy. Raises as :meth:`modes`."""
        return self._modal.mass_matrix(q)

    def modes(self, q, count: int = 6):
        """The ``count`` lowest natural modes at ``q`` ``(nq,)``: :class:`pmstiff.core.modes.Modes` (Hz). Raises:
        InputError (no mass, fewer than ``count`` modes with mass, bad ``q``); SingularPoseError (no stiffness)."""
        return self._modal.modes(q, count)

    def limb_wrenches(self, q):
        """Screw view: per serial limb, its wrench basis W ``(6, k)`` and compliance C ``(k, k)``.

        Raises:
            InputError: a limb is not a serial chain with its own members.
        """
        return limb_wrenches(self, self.check_q(q))


def _read(path: Path, what: str) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read the {what} {str(path)!r} ({exc.strerror}); expected a readable file") \
            from None
