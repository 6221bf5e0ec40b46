"""The inputs and outputs of the frame-model layout (:mod:`pmstiff.fea.layout`), SI units.

:class:`FrameSpec` is what the FE models read from a description (a loader's members,
sections, closures and compliances, resolved to numbers); :class:`Layout` is what
:func:`pmstiff.fea.layout.layout` makes of it at one configuration: rigid parts (:class:`Part`),
joint releases (:class:`Release`) and member beams (:class:`Beam`), positions in m, base axes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Two points closer than this (m) are the same point.
POINT_TOL = 1e-8


@dataclass(frozen=True)
class Segment:
    """A uniform part of a member: ``length`` (m; None for the rest of the member), modulus
    ``E`` and ``G`` (Pa), area ``A`` (m²), ``Iy``, ``Iz`` (bending about section y and z),
    ``J`` (torsion, m⁴) and shear areas ``Ay``, ``Az`` (m², along section y and z)."""
    length: float | None
    E: float
    G: float
    A: float
    Iy: float
    Iz: float
    J: float
    Ay: float
    Az: float


@dataclass(frozen=True)
class MemberSpec:
    """A flexible member: a straight beam from frame ``frame_from`` to frame ``frame_to``.

    ``section_y`` is the section's y axis (3,) in the ``from`` frame, or None for the
    format's default; ``section_y_world`` (3,) in base axes overrides it (what a loader has
    already resolved)."""
    name: str
    frame_from: str
    frame_to: str
    segments: tuple[Segment, ...]
    section_y: tuple | None = None
    section_y_world: tuple | None = None


@dataclass(frozen=True)
class FrameSpec:
    """Everything the FE models read from a description.

    ``model``: the Pinocchio model of the open tree. ``closures``: (frame a, frame b, '6d' |
    '3d'). ``actuated``: Pinocchio joint names of the actuators (locked unless they have an
    entry in ``actuator_stiffness``, N/m or N·m/rad). ``joint_stiffness``: Pinocchio joint
    name → (6, 6) stiffness in the joint frame (inf on the diagonal: rigid axis).
    ``platform``: the frame at o.
    """
    model: object
    platform: str
    closures: tuple
    actuated: tuple
    members: tuple
    actuator_stiffness: dict = field(default_factory=dict)
    joint_stiffness: dict = field(default_factory=dict)
    name: str = "machine"


@dataclass
class Part:
    """A rigid piece: ``points`` (n, 3) m, base axes; ``base``: fixed to the ground."""
    index: int
    points: list
    base: bool = False

    def point(self, x) -> int:
        """Index of point ``x`` in this part (added when new)."""
        x = np.asarray(x, float)
        for k, p in enumerate(self.points):
            if np.linalg.norm(p - x) < POINT_TOL:
                return k
        self.points.append(x.copy())
        return len(self.points) - 1


@dataclass(frozen=True)
class Release:
    """A joint between two parts at one point.

    ``axes`` (3, 3): columns are the local x, y, z axes in base axes; ``free``: the local
    DOFs (1–3 translations, 4–6 rotations) the joint leaves free, in the order of its motion
    variables; ``spring``: {dof: N/m | N·m/rad} on free DOFs (compliant actuators);
    ``bearing``: (6, 6) stiffness in the joint frame ``bearing_axes`` or None."""
    name: str
    parent: tuple
    child: tuple
    position: np.ndarray
    axes: np.ndarray
    free: tuple
    spring: dict
    bearing: np.ndarray | None = None
    bearing_axes: np.ndarray | None = None
    motions: tuple = ()        # ((slides: bool, unit axis (3,) base axes), ...) in motion order


@dataclass(frozen=True)
class Beam:
    """A member from (part, point) ``start`` to ``end``; ``y_axis`` (3,) base axes."""
    name: str
    start: tuple
    end: tuple
    segments: tuple
    y_axis: np.ndarray


@dataclass
class Layout:
    parts: list
    releases: list
    beams: list
    platform: tuple
    stiffness_scale: tuple     # (k_t N/m, k_r N·m/rad, length m)
    frame_parts: dict = field(default_factory=dict)    # {frame id: part index}: where a frame's mass goes
