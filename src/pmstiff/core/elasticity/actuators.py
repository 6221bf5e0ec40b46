"""Axial stiffness of a ball-screw actuator from catalogue-style inputs.

The drive is springs in series (the model of the ball-screw manufacturers' technical sections,
e.g. THK's "Axial rigidity of the feed screw system" and NSK's ball-screw technical guide):

    1/k = 1/k_shaft,supported + 1/k_nut + 1/k_housing + 1/k_rotary,axial

* Screw shaft, E·A/L over the unsupported length, A = π·d_r²/4 with d_r the root (thread
  minor) diameter. Catalogues give d_r in their dimension tables; without it pmstiff takes
  d_r ≈ d − d_ball (the ball-centre circle is close to the nominal diameter d).
  - fixed–free (or fixed–supported: the far end carries no axial load): the nut at distance
    L from the fixed bearing, k_shaft = E·A/L, and the support bearing k_b in series.
  - fixed–fixed: bearings at both ends of a span L, the nut at x from the first: the two
    shaft segments carry the load in parallel, k_shaft = E·A/x + E·A/(L − x) = E·A·L/(x(L − x)),
    smallest at mid-span, 4·E·A/L. With compliant bearings each segment is in series with
    its own bearing and the two paths are in parallel (with rigid bearings this is the
    catalogue formula).
* Nut: the catalogue's axial stiffness of the nut (ball contacts), N/m. Catalogues list it
  at a reference preload (THK: 10 % of the dynamic load rating C_a); Hertz contact makes it
  grow as the cube root of the preload: :func:`nut_stiffness_at_preload`.
* Support bearings: the catalogue's axial stiffness of the bearing set at each fixed end.
* Housing (nut bracket, bearing housing): optional, stiffness in N/m.
* The motor side (coupling, motor holding stiffness) is rotary, k_θ in N·m/rad; through the
  lead it is an axial spring k_θ·(2π/lead)² in series (optional).

Lead does not change the axial stiffness of the screw, nut and bearings; it converts the drive
to a rotary spring seen by the motor, k_θ = k·(lead/2π)² (:func:`rotary_stiffness`).

Steel: E = 206 GPa, the value the catalogues use for screw shafts (2.06·10⁵ N/mm²).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...checks import positive, positive_array
from ...errors import InputError

#: Young's modulus the ball-screw catalogues use for the screw shaft (Pa).
SCREW_STEEL_E = 206e9
MOUNTINGS = ("fixed-free", "fixed-fixed")


@dataclass(frozen=True)
class BallScrewStiffness:
    """The terms of a ball-screw drive's axial stiffness, all N/m, arrays of the batch shape.

    Attributes:
        shaft: E·A/L (fixed–free) or E·A·L/(x(L − x)) (fixed–fixed), bearings rigid.
        supported_shaft: the shaft with its support bearings (``bearing`` in series with the
            shaft for fixed–free; for fixed–fixed each segment in series with its bearing,
            the two in parallel).
        nut, bearing: the catalogue values used (N/m; ``bearing`` at the first fixed end).
        housing: nut bracket and bearing housing (N/m, ``inf`` when not given).
        motor: the motor side as an axial spring, k_θ·(2π/lead)² (N/m, ``inf`` when not given).
        axial: the drive, every term in series (N/m).
        lead: screw lead (m), or None.
        root_diameter: d_r used for the shaft area (m).
    """

    shaft: np.ndarray
    supported_shaft: np.ndarray
    nut: float
    bearing: float
    housing: float
    motor: float
    axial: np.ndarray
    lead: float | None
    root_diameter: float

    @property
    def rotary(self) -> np.ndarray:
        """The drive as a rotary spring at the screw, k·(lead/2π)² (N·m/rad).

        Raises:
            InputError: no lead was given.
        """
        if self.lead is None:
            raise InputError("rotary stiffness needs the screw lead: lead = None, expected m > 0")
        return rotary_stiffness(self.axial, self.lead)


def _series(*k) -> np.ndarray:
    """Springs in series: 1/Σ(1/k_i); an infinite term adds no compliance."""
    return 1.0 / sum(1.0 / np.asarray(ki, float) for ki in k)


def approximate_root_diameter(diameter: float, ball_diameter: float) -> float:
    """Approximate root (thread minor) diameter d_r ≈ d − d_ball (m).

    A catalogue's dimension table gives d_r (THK: "thread minor diameter d1"); use it when
    available: the approximation ignores the groove's conformity and clearance.

    Raises:
        InputError: a size is not positive, or the ball is not smaller than the shaft.
    """
    d = positive(diameter, "diameter")
    db = positive(ball_diameter, "ball_diameter")
    if db >= d:
        raise InputError(f"ball_diameter = {ball_diameter!r} m: expected less than the "
                         f"nominal diameter {diameter!r} m")
    return d - db


def ball_screw_stiffness(*, diameter: float, length, nut: float, bearing: float,
                         ball_diameter: float | None = None, root_diameter: float | None = None,
                         mounting: str = "fixed-free", position=None,
                         bearing_far: float | None = None, housing: float = math.inf,
                         motor_rotary: float = math.inf, lead: float | None = None,
                         E: float = SCREW_STEEL_E) -> BallScrewStiffness:
    """Axial stiffness of a ball-screw drive: shaft, nut, support bearings in series (N/m).

    Args:
        diameter: nominal screw diameter d (m).
        length: fixed–free: distance L from the fixed bearing to the nut (m), a number or an
            array (the nut travels: batch over positions); fixed–fixed: the bearing span (m).
        nut: catalogue axial stiffness of the nut (N/m).
        bearing: catalogue axial stiffness of the support bearing set at the fixed end (N/m),
            ``math.inf`` for rigid.
        ball_diameter: ball diameter (m), for d_r ≈ d − d_ball when ``root_diameter`` is
            not given.
        root_diameter: root diameter d_r from the catalogue (m); wins over ``ball_diameter``.
        mounting: ``"fixed-free"`` (also fixed–supported) or ``"fixed-fixed"``.
        position: fixed–fixed only: distance x of the nut from the first bearing (m, number or
            array); default mid-span L/2 (the least stiff point, 4·E·A/L).
        bearing_far: fixed–fixed only: axial stiffness of the second bearing set (N/m);
            default the same as ``bearing``.
        housing: nut bracket and bearing housing in series (N/m); default rigid.
        motor_rotary: motor and coupling torsional stiffness at the screw (N·m/rad); with
            ``lead`` it adds k_θ·(2π/lead)² in series; default rigid.
        lead: screw lead (m), for :attr:`BallScrewStiffness.rotary` and ``motor_rotary``.
        E: Young's modulus of the shaft (Pa); default 206 GPa as in the catalogues.

    Returns:
        :class:`BallScrewStiffness`; its arrays have the broadcast shape of ``length`` and
        ``position``.

    Raises:
        InputError: a value is missing, not positive, the mounting is unknown, the nut is
            outside the span, or ``motor_rotary`` is finite without a lead.
    """
    if mounting not in MOUNTINGS:
        raise InputError(f"mounting = {mounting!r}: expected one of {MOUNTINGS}")
    if root_diameter is not None:
        d_r = positive(root_diameter, "root_diameter")
        if d_r >= positive(diameter, "diameter"):
            raise InputError(f"root_diameter = {root_diameter!r} m: expected less than the "
                             f"nominal diameter {diameter!r} m")
    elif ball_diameter is not None:
        d_r = approximate_root_diameter(diameter, ball_diameter)
    else:
        raise InputError("ball_screw_stiffness needs root_diameter (from the catalogue) or "
                         "ball_diameter (for d_r = d - d_ball): both are None")
    E = positive(E, "E")
    k_nut = positive(nut, "nut", allow_inf=True)
    k_b = positive(bearing, "bearing", allow_inf=True)
    k_h = positive(housing, "housing", allow_inf=True)
    k_rot = positive(motor_rotary, "motor_rotary", allow_inf=True)
    if lead is not None:
        lead = positive(lead, "lead")
    if math.isfinite(k_rot) and lead is None:
        raise InputError(f"motor_rotary = {motor_rotary!r} N·m/rad needs the lead to become an "
                         "axial spring: lead = None, expected m > 0")
    EA = E * math.pi * d_r**2 / 4
    L = positive_array(length, "length")
    if mounting == "fixed-free":
        if position is not None or bearing_far is not None:
            raise InputError("position and bearing_far are for mounting = 'fixed-fixed'; "
                             "for 'fixed-free' give the bearing-to-nut distance as length")
        shaft = EA / L
        supported = _series(shaft, k_b)
    else:
        x = L / 2 if position is None else np.asarray(position, float)
        if not np.isfinite(x).all() or not ((x > 0) & (x < L)).all():
            raise InputError(f"position = {position!r} m: expected 0 < x < length = {length!r} m")
        k_b2 = k_b if bearing_far is None else positive(bearing_far, "bearing_far", allow_inf=True)
        shaft = EA * L / (x * (L - x))
        # Each segment in series with its own bearing; the two load paths in parallel.
        supported = _series(EA / x, k_b) + _series(EA / (L - x), k_b2)
    k_motor = math.inf if not math.isfinite(k_rot) else axial_from_rotary(k_rot, lead)
    axial = _series(supported, k_nut, k_h, k_motor)
    return BallScrewStiffness(shaft=shaft, supported_shaft=supported, nut=k_nut, bearing=k_b,
                              housing=k_h, motor=float(k_motor), axial=axial, lead=lead,
                              root_diameter=d_r)


def rotary_stiffness(axial, lead: float) -> np.ndarray:
    """An axial spring k (N/m) seen through a screw of ``lead`` (m): k·(lead/2π)² (N·m/rad).

    A screw turn θ moves the nut lead·θ/2π; equal energy ½kx² = ½k_θθ² gives the factor.
    """
    lead = positive(lead, "lead")
    return np.asarray(axial, float) * (lead / (2 * math.pi)) ** 2


def axial_from_rotary(k_theta, lead: float) -> np.ndarray:
    """A rotary spring k_θ (N·m/rad) at a screw of ``lead`` (m) as an axial one, k_θ·(2π/lead)²."""
    lead = positive(lead, "lead")
    return np.asarray(k_theta, float) * (2 * math.pi / lead) ** 2


def nut_stiffness_at_preload(k_catalogue: float, preload: float, dynamic_load_rating: float,
                             reference_fraction: float = 0.1) -> float:
    """A catalogue nut stiffness moved to another preload: k·(F_p/(f·C_a))^(1/3) (N/m).

    Catalogues list the nut stiffness at a reference preload f·C_a (THK: f = 0.1 of the
    dynamic load rating C_a). Ball contacts are Hertzian (deflection ∝ F^(2/3)), so the
    stiffness grows as the cube root of the preload.

    Args:
        k_catalogue: the table's nut stiffness (N/m). preload: F_p (N).
        dynamic_load_rating: C_a (N). reference_fraction: f of the table (default 0.1).

    Raises:
        InputError: a value is not positive.
    """
    k = positive(k_catalogue, "k_catalogue")
    ratio = positive(preload, "preload") / (positive(dynamic_load_rating, "dynamic_load_rating")
                                             * positive(reference_fraction, "reference_fraction"))
    return k * ratio ** (1.0 / 3.0)
