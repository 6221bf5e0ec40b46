"""The record of natural modes (:class:`Modes`), shared by the engine's two mass models and the FE."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Modes:
    """The lowest natural modes at one configuration (``count`` modes, ascending frequency).

    The frequencies are undamped natural frequencies f = ω/2π of the linear model about the
    configuration (no damping anywhere in the model).

    Attributes:
        frequencies: ``(count,)`` natural frequencies (Hz).
        shapes: ``(count, 6)`` the platform's twist at o (or at the tool, ``at``), base axes, linear first, of each
            mass-normalised mode: xᵀ·M·x = 1, a pure number (SI coordinates: translations in 1/√kg,
            rotations in 1/(m·√kg); the motion η·x of a modal coordinate η in m·√kg has the kinetic
            energy ½·η̇² and the strain energy ½·ω²·η²).
        dq: ``(count, nv + n_virtual)`` each mode's motion of every coordinate, named by
            :attr:`columns`: first the model's ``nv`` velocities (passive joints; compliant actuators'
            own motion at their column; rigid actuators 0), then each member's deflection twist at
            its ``to`` origin (6 columns, base axes, m and rad; with ``elements`` springs per member, the
            sum of its pieces' deflections moved to ``to``), then each compliant joint's soft axes
            (joint frame, m and rad). ``None`` from :func:`pmstiff.fea.modes`.
        modal_masses: ``(count, 6)`` effective modal masses for platform motion along each base
            axis (kg on rows 0–2, kg·m² on 3–5): (xᵀ·M·r_d)² with r_d the machine's static motion for
            a unit platform twist d; over all modes they sum to the diagonal of the model's reflected
            inertia (:meth:`pmstiff.Mechanism.mass_matrix` for the light-member model). ``None`` where
            the platform is rigid in some direction (K_M infinite: no static motion to project on, e.g.
            one slider), and from :func:`pmstiff.fea.modes`.
        columns: the names of the columns of ``dq`` (empty from :func:`pmstiff.fea.modes`).
        platform_share: ``(count,)`` the platform's share of each mode's kinetic energy (0 to 1): the
            bodies moving rigidly with the platform frame (its URDF links and the payload).
        member: ``(count,)`` for a member mode, the name of the member with the largest share of the
            kinetic energy, where that share is larger than the platform's; ``None`` for the others.
        member_share: ``(count,)`` the largest share of one member in each mode.
        elements: the springs per member of the model: 0 for the light-member model (each member's
            mass on its two end frames, no member modes); beam elements per member for
            :func:`pmstiff.fea.modes`.
        error: ``(count,)`` the estimated discretisation error of each frequency: its relative change
            between ``n`` and ``2n`` springs per member (the model returned is the finer one when
            ``elements`` was chosen, the one asked for otherwise); ``None`` for the light-member model and
            the FE.
        at: ``"o"`` or ``"tool"``: the point whose twists ``shapes`` are (:meth:`pmstiff.Mechanism.modes`).
    """

    frequencies: np.ndarray
    shapes: np.ndarray
    dq: np.ndarray | None
    modal_masses: np.ndarray | None
    columns: tuple[str, ...]
    platform_share: np.ndarray | None = None
    member: tuple = ()
    member_share: np.ndarray | None = None
    elements: int = 0
    error: np.ndarray | None = None
    at: str = "o"


def name_members(platform: np.ndarray, members: dict) -> tuple[tuple, np.ndarray]:
    """(``member`` and ``member_share`` of :class:`Modes`) from the platform's share ``(count,)`` and each
    member's ``{name: (count,)}``: the member with the largest share where it exceeds the platform's."""
    count = len(platform)
    if not members:
        return (None,) * count, np.zeros(count)
    names = list(members)
    table = np.array([members[n] for n in names])
    best = np.argmax(table, 0)
    share = table[best, np.arange(count)]
    return tuple(names[b] if share[k] > platform[k] else None for k, b in enumerate(best)), share
