"""`Mechanism`: a parallel manipulator from a URDF and its YAML sidecar (docs/format.md).

The public object of the generic engine: loading and checking the description, and on top of
the closed-loop kinematics of :class:`~pmstiff.core.kinematics.linkage.Linkage` (the Pinocchio tree, its
closures and actuation, assembly, residual, mobility, task coordinates) the elastic data and what
follows from it: the stiffness (:mod:`pmstiff.core.stiffness.cartesian`), the loads (:mod:`pmstiff.core.loads.entry`)
and the modes (:mod:`pmstiff.core.modes.natural`). ``q`` is always Pinocchio's configuration vector of
:attr:`Mechanism.model`.

One ``pin.Data`` is kept per mechanism: a :class:`Mechanism` is not thread-safe; use one per
thread (or per Dask task).
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from ..batches import one_pose_loads, over_poses
from ..deprecation import deprecated, legacy
from ..errors import InputError
from .description import files, plausibility
from .description.sidecar import Description, Member
from .kinematics import mobility as kinematics
from .kinematics import tool as tool_mod
from .kinematics.linkage import Linkage
from .kinematics.mobility import Mobility
from .loads import entry as loads
from .loads.inertia import mass_summary
from .machining import compensation as compensation_mod
from .machining import path as path_mod
from .machining import placement as placement_mod
from .modes.natural import ModalModel
from .stiffness.cartesian import StiffnessModel
from .stiffness.limbs import limb_wrenches
from .summary import summary

__all__ = ["Mechanism", "Mobility", "KINEMATICS"]


class _Kinematic:
    """A name of :attr:`Mechanism.linkage` that is also the mechanism's: the kinematics a user asks for
    (documented on :class:`~pmstiff.core.kinematics.linkage.Linkage`)."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.__doc__ = getattr(getattr(Linkage, name, None), "__doc__", None) or f"The linkage's ``{name}``."

    def __get__(self, mech, owner=None):
        return self if mech is None else getattr(mech.linkage, self.name)


#: The linkage's names that answer on a :class:`Mechanism` too (its kinematic API).
KINEMATICS = ("description", "name", "model", "actuators", "closures", "platform_frame", "task", "task_coordinates",
              "length_scale", "home", "frame_id", "check_q", "placement", "closure_residual", "task_values",
              "actuator_values", "assemble", "mobility", "closed_loop_jacobian")


class Mechanism:
    """A closed-loop mechanism: its :attr:`linkage` (tree, closures, actuators, platform) and elastic data.

    Build it with :meth:`load` or :meth:`from_texts`. The kinematics a user asks for are the linkage's and
    answer on the mechanism too (``m.assemble``, ``m.placement``, ``m.home``, ...: :data:`KINEMATICS`); the
    layout the algorithms read (frame indices, scales, the compiled tree) stays on ``m.linkage``, in the
    manner of Pinocchio's Model and Data.
    """

    def __init__(self, description: Description) -> None:
        if not isinstance(description, Description):
            got = repr(description) if len(repr(description)) <= 60 else repr(description)[:57] + "..."
            hint = f"; for files, Mechanism.load({got})" if isinstance(description, (str, Path)) else ""
            raise InputError(f"Mechanism({got}): expected a Description (from Mechanism.load, Mechanism.from_texts "
                             f"or a gallery machine){hint}")
        self.linkage = Linkage(description)
        kinematics.check_topology(self)
        plausibility.check(self)                    # warns on what looks like a unit slip
        tool_mod.check(self.linkage)

    # -- construction --------------------------------------------------------------------------
    @classmethod
    def load(cls, yaml: str | Path, urdf: str | Path | None = None) -> "Mechanism":
        """``Mechanism.load("robot.yaml")`` (the YAML names its URDF, key ``urdf``, relative to the YAML
        file) or ``Mechanism.load("robot.yaml", urdf="robot.urdf")``.

        The 0.3 spelling ``Mechanism.load("robot.urdf", "robot.yaml")`` (URDF first) still works, with a
        ``DeprecationWarning``.

        Raises:
            InputError: a path that is not a str or Path, a file that cannot be read or is not
                UTF-8 text, or a malformed description (the message names the file and the key),
                including a URDF joint axis that is zero and an ``<inertial>`` that is malformed or
                not physical (the message names the joint or link and the value; docs/format.md 1, 3.7).
        """
        return cls(files.read(yaml, urdf))

    @classmethod
    def from_texts(cls, urdf_text: str | None, yaml_text: str, base_dir: str | Path | None = None,
                   source: str = "<yaml>", urdf_source: str | None = None) -> "Mechanism":
        """A mechanism from the URDF and YAML texts (for generators: nothing is written).

        ``urdf_text=None`` reads the URDF the YAML names, relative to ``base_dir``.

        Raises:
            InputError: as :meth:`load`.
        """
        return cls(files.parse_texts(urdf_text, yaml_text, base_dir, source, urdf_source))

    def __repr__(self) -> str:
        return (f"Mechanism({self.name!r}, nq={self.model.nq}, nv={self.model.nv}, "
                f"closures={len(self.closures)}, actuators={len(self.actuators)})")

    @property
    def members(self) -> tuple[Member, ...]:
        """Flexible members (beams between two frames)."""
        return self.description.members

    @functools.cached_property
    def joint_stiffness(self) -> dict[str, np.ndarray]:
        """``{joint: (6, 6) stiffness}`` (N/m, N, N·m/rad) in the joint frame; ``inf`` = rigid axis."""
        return {jc.joint: np.array(jc.stiffness) for jc in self.description.joint_compliances}

    @property
    def joint_compliances(self) -> dict[str, np.ndarray]:
        """Deprecated since 0.4 (it holds stiffnesses): :attr:`joint_stiffness`."""
        deprecated("Mechanism.joint_compliances", "Mechanism.joint_stiffness")
        return self.joint_stiffness

    @functools.cached_property
    def actuator_stiffness(self) -> dict[str, float]:
        """``{actuated joint: k}`` (N/m | N·m/rad) of compliant actuators; the others are rigid."""
        return dict(self.description.actuator_stiffness)

    @property
    def has_elastic(self) -> bool:
        """Whether any member, joint or actuator compliance is given."""
        return bool(self.members or self.joint_stiffness or self.actuator_stiffness)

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

    # -- stiffness (pmstiff.core.stiffness.cartesian) ------------------------------------------------------------
    @functools.cached_property
    def _stiffness(self):
        return StiffnessModel(self)

    @property
    def stiffness_model(self) -> StiffnessModel:
        """The configuration-independent layout of the elastic problem (:class:`pmstiff.core.stiffness.cartesian.StiffnessModel`:
        elastic coordinates, their blocks and the energy method's matrices), for applications that reuse it
        (the identification's sensitivities).

        Raises:
            InputError: no elastic data, or no platform frame.
        """
        return self._stiffness

    def stiffness(self, q, *_positional, method: str = "auto", on_invalid: str = "raise", at: str = "o") -> np.ndarray:
        """K_M ``(6, 6)`` (N/m, N, N·m/rad) at the platform frame's origin, base axes, linear first.

        ``q`` ``(nq,)`` or a batch ``(N, nq)`` → ``(N, 6, 6)``. ``method``: ``"energy"`` (strain energy
        minimised over every closure-keeping motion, any mechanism), ``"limbs"`` (screw view, serial
        limbs only; the same K_M, faster) or ``"auto"`` (limbs when the limbs are serial, per pose
        falling back to the energy method). ``on_invalid="nan"`` gives NaN at singular poses
        instead of raising.

        Raises:
            InputError: no elastic data (the message names the keys to add), malformed ``q``, or a
                configuration that is not assembled (closure residual above 1e-9 × max(1, length scale),
                or a non-unit quaternion: :meth:`check_q` with ``assembled=True``); with ``on_invalid="nan"``
                such a row is NaN instead; ``at`` not ``"o"`` or ``"tool"``.
            SingularPoseError: the locked mechanism keeps a mobility, or K_M is singular by
                :data:`pmstiff.core.stiffness.conditioning.SINGULAR_CONDITION`.

        ``at="tool"``: the same stiffness at the tool point (YAML key ``tool``, docs/format.md 2.4; o
        without one), base axes: T⁻ᵀ·K_M·T⁻¹ (:mod:`pmstiff.core.kinematics.tool`).
        """
        method, on_invalid = legacy("Mechanism.stiffness", _positional, ("on_invalid", "method"), method=method,
                                    on_invalid=on_invalid)
        tool_mod.check_at(at)
        K = self._stiffness.stiffness(q, on_invalid, method)
        return K if at == "o" else tool_mod.stiffness_to_tool(self.linkage, tool_mod.checked(self.linkage, q, on_invalid), K)

    def compliance(self, q, *_positional, method: str = "auto", on_invalid: str = "raise", at: str = "o") -> np.ndarray:
        """C_M = K_M⁻¹ ``(6, 6)`` or ``(N, 6, 6)`` (m/N, 1/N, rad/(N·m)), at o or (``at="tool"``) at the
        tool, T·C_M·Tᵀ; Raises as :meth:`stiffness`."""
        method, on_invalid = legacy("Mechanism.compliance", _positional, ("on_invalid", "method"), method=method,
                                    on_invalid=on_invalid)
        tool_mod.check_at(at)
        C = self._stiffness.compliance(q, on_invalid, method)
        return C if at == "o" else tool_mod.compliance_to_tool(self.linkage, tool_mod.checked(self.linkage, q, on_invalid), C)

    def deformation(self, q, wrench, *_positional, method: str = "auto", on_invalid: str = "raise", gravity=None,
                    at: str = "o") -> np.ndarray:
        """D_M = C_M·W_M ``(6,)`` | ``(N, 6)`` (m, rad) under a wrench ``(6,)`` | ``(N, 6)`` (N, N·m) at o,
        plus, with ``gravity`` (m/s², base axes; None: no weight), the first-order deflection under the
        machine's own weight (docs/loads.md). ``at="tool"``: the wrench is at the tool point (base axes)
        and the result is the tool's twist, (v_o + ω × r; ω) with r = p_tool − p_o.

        Raises:
            InputError: malformed wrench (``None`` too: pass zeros for no load) or gravity, or a batch of
                wrenches ``(M, 6)`` with M not the number of configurations; ``method="limbs"`` with ``gravity``
                (the members' weight loads them along their length: the energy method, which ``"auto"``
                picks then); otherwise as :meth:`stiffness`.

        Warns:
            PmStiffWarning: ``gravity`` above 100 m/s² (:data:`pmstiff.core.spatial.screws.GRAVITY_MAX`; a slip of units).
        """
        method, on_invalid, gravity = legacy("Mechanism.deformation", _positional, ("on_invalid", "method", "gravity"),
                                             method=method, on_invalid=on_invalid, gravity=gravity)
        if tool_mod.check_at(at) == "tool":
            return loads.deformation_at_tool(self, q, wrench, on_invalid, method, gravity)
        if gravity is not None:
            return loads.deformation(self, q, wrench, gravity, on_invalid, method)
        return self._stiffness.deformation(q, wrench, on_invalid, method)

    def stiffness_index(self, q, wrench, *_positional, method: str = "auto", on_invalid: str = "raise"):
        """κ = 1 / (W_Mᵀ·C_M·W_M) (J⁻¹): a float, or ``(N,)`` for a batch. Raises as :meth:`deformation`."""
        method, on_invalid = legacy("Mechanism.stiffness_index", _positional, ("on_invalid", "method"),
                                    method=method, on_invalid=on_invalid)
        return self._stiffness.stiffness_index(q, wrench, on_invalid, method)

    def solve(self, q, wrench, *_positional, gravity=None):
        """The full linear solution under a wrench (and the weight, with ``gravity``):
        :class:`pmstiff.core.stiffness.cartesian.Solution`, one record for one pose or a batch (every field with the
        leading N for a batch); with gravity its ``actuator_forces`` hold every actuator.

        Raises:
            InputError, SingularPoseError: as :meth:`deformation` (``on_invalid="raise"``).
        """
        (gravity,) = legacy("Mechanism.solve", _positional, ("gravity",), gravity=gravity)
        if gravity is not None:
            return loads.solve(self, q, wrench, gravity)
        return self._stiffness.solve(q, wrench)

    def equilibrium(self, q, wrench, *_positional, gravity=None, elements: int | None = None, at: str = "o",
                    steps: int = 10, estimate: bool = True):
        """Geometrically nonlinear equilibrium under ``wrench`` (N, N·m, base axes, at o or with ``at="tool"`` at
        the tool point, acting there on the deformed platform) and ``gravity`` (m/s², base axes; None: no weight),
        from the unloaded assembled ``q`` in ``steps`` load steps: :class:`pmstiff.core.loads.nonlinear.Equilibrium`,
        its D and K_T at the same point. A batch ``q`` ``(N, nq)`` (a wrench ``(6,)`` for all or ``(N, 6)``) gives
        one record with a leading N on every field (:mod:`pmstiff.batches`).

        Each member is a row of springs (docs/loads.md 5). ``elements=None`` (default) doubles them from
        1 until one doubling changes the answer by less than :data:`pmstiff.core.loads.refine.TOLERANCE`
        (0.5 %, :mod:`pmstiff.core.loads.refine`); ``elements=n`` pins n and estimates its error against 2n.
        The result says what it used (``elements``) and the estimated error (``error``).
        ``estimate=False`` with a pinned n skips the estimate (``error`` None) for a study of its own.

        Raises:
            ConvergenceError: no equilibrium beyond some load factor that is not a limit point.
            InputError: a configuration that is not assembled, malformed wrench (``None`` too: pass
                zeros), gravity, ``steps``, ``elements``, ``at`` or ``estimate`` (True or False).
            SingularPoseError: as :meth:`stiffness`.

        Warns:
            PmStiffWarning: as :meth:`deformation`; the refinement stopped at 16 springs unconverged, or a
                pinned n is estimated further than the tolerance from 2n.
        """
        gravity, steps, elements = legacy("Mechanism.equilibrium", _positional, ("gravity", "steps", "elements"),
                                          gravity=gravity, steps=steps, elements=elements)
        if np.ndim(q) == 2:                          # a batch: one record, every field with a leading N
            return over_poses(lambda qk, wk: loads.equilibrium(self, qk, wk, gravity, steps, elements, estimate,
                                                               at=at), q, wrench)
        one_pose_loads(wrench)
        return loads.equilibrium(self, q, wrench, gravity, steps, elements, estimate, at=at)

    def tangent_stiffness(self, q, wrench, *_positional, gravity=None, elements: int | None = None, at: str = "o",
                          estimate: bool = True) -> np.ndarray:
        """K_T = K_0 + K_C (6, 6) (N/m | N·m/rad) at the equilibrium under the load, with the springs per member
        of :meth:`equilibrium`: dw/dD at o, base axes, or with ``at="tool"`` at the tool (the wrench there);
        ``(N, 6, 6)`` for a batch as :meth:`equilibrium`'s.

        Raises:
            SingularPoseError: a limit point comes before the full load. Others as :meth:`equilibrium`.
        """
        gravity, elements = legacy("Mechanism.tangent_stiffness", _positional, ("gravity", "elements"),
                                   gravity=gravity, elements=elements)
        if np.ndim(q) == 2:
            return over_poses(lambda qk, wk: loads.tangent_stiffness(self, qk, wk, gravity, elements, estimate,
                                                                     at=at), q, wrench)
        one_pose_loads(wrench)
        return loads.tangent_stiffness(self, q, wrench, gravity, elements, estimate, at=at)

    # -- the machine at work (pmstiff.core.machining.path, pmstiff.core.machining.compensation; docs/path.md) -----------------
    def path_error(self, path, wrenches=None, *, on_invalid: str = "raise", gravity=None, at: str = "tool",
                   nonlinear: bool = False):
        """The tool's elastic error along a path: :class:`pmstiff.core.machining.path.PathError` (batch-first).

        ``path``: ``{task coordinate: (N,) array}`` (m, rad) or a CSV file (header: the task coordinates in
        mm and degrees, optionally ``fx, fy, fz, mx, my, mz`` in N, N·m). ``wrenches``: ``(6,)`` or ``(N, 6)``
        at the tool (``at``), base axes; None takes the CSV's. Linear (the deformation carried to the tool)
        or, ``nonlinear=True``, :meth:`equilibrium` per point. ``on_invalid="nan"``: NaN rows (``valid``
        False) where a point is out of reach or singular.

        Raises:
            InputError: malformed path, columns, wrenches (a count that is not the number of points), options.
            UnreachablePoseError: a point out of reach (named). SingularPoseError, ConvergenceError: at a point.

        Warns:
            PmStiffWarning: a path that looks like the wrong unit (docs/path.md).
        """
        return path_mod.path_error(self, path, wrenches, gravity, nonlinear, at, on_invalid)

    def compensate(self, path, wrenches=None, *, gravity=None, tol: float = 1e-9, nonlinear: bool = False,
                   max_iter: int = 30):
        """Commands that put the loaded tool on the nominal path: :class:`pmstiff.core.machining.compensation.Compensation`.

        ``path``, ``wrenches`` as :meth:`path_error` (at the tool). The commanded task values solve
        y_ctrl(c, w) = y_ctrl,nominal for the tool's controlled coordinates (the task coordinates) to ``tol``
        (m | rad) by the fixed point c ← c − G⁻¹·(y − y_nominal), G the rigid closed-loop Jacobian; the model
        is the linear deformation, or ``nonlinear=True`` the equilibrium (docs/path.md). The actuator values
        follow from the assembly; the error left on the other coordinates is ``uncorrectable``.

        Raises:
            InputError: as :meth:`path_error`; ``tol``, ``max_iter``. UnreachablePoseError: a nominal point out
                of reach. ConvergenceError: a point that does not converge in ``max_iter`` steps, or whose
                corrected command is out of reach (named). SingularPoseError: a singular point.
        """
        return compensation_mod.compensate(self, path, wrenches, gravity, tol, nonlinear, max_iter)

    def place_path(self, path, wrenches=None, *, over: dict, gravity=None, at: str = "tool", measure: str = "max",
                   grid: int = 5, refine: int = 6):
        """Where to put the path: :class:`pmstiff.core.machining.placement.Placement` (docs/path.md 5).

        Searches rigid moves of the whole path, offsets ``over={coordinate: (low, high)}`` (m | rad) of some
        of its task coordinates, for the least worst (``measure="max"``) or mean tool translation error of
        :meth:`path_error` (linear), every point reachable and not singular: a ``grid`` of values per offset
        in one batch, then a compass search from the best, its step halved ``refine`` times.

        Raises:
            InputError: as :meth:`path_error`; malformed ``over``, ``measure``, ``grid``, ``refine``.
            UnreachablePoseError: no placement of the grid keeps every point reachable.
        """
        return placement_mod.place_path(self, path, wrenches, over, gravity, at, measure, grid, refine)

    # -- masses and modes (pmstiff.core.loads.inertia, pmstiff.core.modes.natural) ------------------------------------
    @functools.cached_property
    def modal_model(self) -> ModalModel:
        """The configuration-independent layout of the mass model and the modes (:mod:`pmstiff.core.modes.natural`)."""
        return ModalModel(self)

    def mass_matrix(self, q, *, at: str = "o") -> np.ndarray:
        """Reflected inertia ``(6, 6)`` (kg, kg·m, kg·m²) at o, base axes, linear first: kinetic energy
        ½·δᵀ·M·δ when the platform moves by δ, the rest with least strain energy; ``at="tool"``: δ the tool's
        twist, T⁻ᵀ·M·T⁻¹; ``(N, 6, 6)`` for a batch ``q`` ``(N, nq)``. Raises as :meth:`modes` (``q`` must be
        assembled)."""
        tool_mod.check_at(at)
        M = over_poses(self.modal_model.mass_matrix, q)
        return M if at == "o" else tool_mod.stiffness_to_tool(self.linkage, self.check_q(q, batch=True), M)

    def modes(self, q, count: int = 6, *, elements=None, at: str = "o"):
        """The ``count`` lowest undamped natural modes at ``q`` ``(nq,)``, actuators locked:
        :class:`pmstiff.core.modes.natural.Modes` (Hz, platform shapes, each mode's platform and member energy share);
        a batch ``(N, nq)`` gives one record with a leading N on every field (:mod:`pmstiff.batches`).

        ``elements``: springs per member (:mod:`pmstiff.core.modes.member_modes`): each member ``n`` springs in a
        row, each piece carrying its own mass and rotary inertia, so that the members' own modes appear
        and the frequencies converge to a consistent-mass beam model as n grows (1 to 32; the frequencies
        are also computed with 2n, ``Modes.error``, and a change above 0.5 % warns). ``0``: the
        light-member model (each member's mass on its two end frames, no member modes). ``None``
        (default): the light-member model when every member weighs under 2 % of the moving mass
        (there its error is about 0.05·m/M), else n = 1, 2, 4, 8, 16 until the ``count`` frequencies
        change by less than 0.5 % from n to 2n (a PmStiffWarning at 16), at most as many modes as one
        spring per member has. docs/loads.md, section 7.

        ``at="tool"``: the shapes are the tool's twists (v_o + ω × r; ω), base axes (``Modes.at``); the modal
        masses stay those of the platform's motion at o.

        Raises:
            InputError: no mass, more modes than the model has with mass (the message says how many), bad
                ``q`` (or one that is not assembled), ``count``, ``elements`` or ``at``.
            SingularPoseError: a motion without stiffness.
        """
        tool_mod.check_at(at)
        if np.ndim(q) == 2:
            return over_poses(lambda qk: self.modes(qk, count, elements=elements, at=at), q)
        modes = self.modal_model.modes(q, count, elements)
        return modes if at == "o" else tool_mod.modes_to_tool(self.linkage, self.check_q(q), modes)

    def limb_wrenches(self, q):
        """Screw view: per serial limb, its wrench basis W ``(6, k)`` and compliance C ``(k, k)``; for a batch
        ``q`` ``(N, nq)``, an N-tuple of those lists.

        Raises:
            InputError: a limb is not a serial chain with its own members.
        """
        return over_poses(lambda qk: limb_wrenches(self, self.check_q(qk)), q)


for _name in KINEMATICS:
    setattr(Mechanism, _name, _Kinematic(_name))
