"""Mean milling forces, mechanistic model (Altintas, *Manufacturing Automation*, 2nd ed., 2012, ch. 2; docs/path.md 4).

A tooth at immersion φ (measured clockwise from the feed frame's y axis, seen from the spindle side)
cuts a chip h = c·sin φ (c the feed per tooth) over the axial depth a, and feels on the tool

    F_t = a·(K_tc·h + K_te),  F_r = a·(K_rc·h + K_re),  F_a = a·(K_ac·h + K_ae)

(tangential against the cutting speed, radial towards the axis, axial along +z), that is in the
feed frame (x along the feed, z along the tool axis towards the spindle, y = z × x)

    F_x = −F_t·cos φ − F_r·sin φ,  F_y = F_t·sin φ − F_r·cos φ,  F_z = F_a,

and the torque F_t·D/2 about +z. Averaged over a revolution (= over one tooth period) with N teeth, the
mean is (N/2π)·∫ over the cutting arc [φ_st, φ_ex], in closed form

    F̄_x = (N·a·c/8π)·[K_tc·cos 2φ − K_rc·(2φ − sin 2φ)] + (N·a/2π)·[−K_te·sin φ + K_re·cos φ]
    F̄_y = (N·a·c/8π)·[K_tc·(2φ − sin 2φ) + K_rc·cos 2φ] − (N·a/2π)·[K_te·cos φ + K_re·sin φ]
    F̄_z = (N·a/2π)·[−K_ac·c·cos φ + K_ae·φ]
    T̄   = (N·a·D/4π)·[−K_tc·c·cos φ + K_te·φ]

each evaluated from φ_st to φ_ex (Altintas Eq. 2.37 for the forces). Up milling: φ_st = 0,
φ_ex = arccos(1 − 2·a_e/D); down milling: φ_st = π − arccos(1 − 2·a_e/D), φ_ex = π (a_e the radial depth).
Moments of the forces about the tool point from their lever arms (radius, axial depth) are left out:
the wrench is the force and the spindle torque at the tool point.
"""

from __future__ import annotations

import math
import numbers
import warnings
from dataclasses import dataclass

import numpy as np

from ...errors import InputError, PmStiffWarning

#: The lengths of a :class:`Cut` (m).
LENGTHS = ("feed_per_tooth", "axial_depth", "radial_depth", "diameter")
#: A cutter length (m) above this looks like mm typed for m.
LONG = 1.0


@dataclass(frozen=True)
class Cut:
    """Cutting data of one tool and material, SI.

    Attributes:
        K_tc, K_rc, K_ac: cutting force coefficients (N/m², tangential, radial, axial).
        K_te, K_re, K_ae: edge force coefficients (N/m).
        teeth: number of teeth N. feed_per_tooth: c (m). axial_depth: a (m). radial_depth: a_e (m).
        diameter: D (m). mode: ``"up"`` or ``"down"`` milling.

    Numbers may be numpy scalars (kept as Python floats and int).

    Raises:
        InputError: a coefficient not finite, a length not positive, teeth not a positive integer,
            a_e > D, a mode not ``"up"`` or ``"down"``.

    Warns:
        PmStiffWarning: a length over :data:`LONG` (1 m): mm typed for m.
    """

    K_tc: float
    K_rc: float
    K_ac: float
    K_te: float
    K_re: float
    K_ae: float
    teeth: int
    feed_per_tooth: float
    axial_depth: float
    radial_depth: float
    diameter: float
    mode: str = "up"

    def __post_init__(self) -> None:
        for name in ("K_tc", "K_rc", "K_ac", "K_te", "K_re", "K_ae"):
            v = getattr(self, name)
            if not _real(v) or not math.isfinite(v):
                raise InputError(f"Cut: {name} = {v!r}: expected a finite number (N/m² | N/m)")
            object.__setattr__(self, name, float(v))        # numpy scalars as Python floats (no float32 sums)
        for name in LENGTHS:
            v = getattr(self, name)
            if not _real(v) or not 0 < v < math.inf:
                raise InputError(f"Cut: {name} = {v!r}: expected a positive length (m)")
            object.__setattr__(self, name, float(v))
        teeth = self.teeth
        if isinstance(teeth, (bool, np.bool_)) or not isinstance(teeth, numbers.Integral) or teeth < 1:
            raise InputError(f"Cut: teeth = {teeth!r}: expected a positive integer")
        object.__setattr__(self, "teeth", int(teeth))
        if self.radial_depth > self.diameter:
            raise InputError(f"Cut: radial_depth = {self.radial_depth:g} m is over the diameter {self.diameter:g} m; "
                             "expected 0 < a_e <= D")
        if self.mode not in ("up", "down"):
            raise InputError(f"Cut: mode = {self.mode!r}: expected 'up' or 'down'")
        big = [f"{name} = {getattr(self, name):g} m" for name in LENGTHS if getattr(self, name) > LONG]
        if big:
            # stacklevel 3: the caller of the dataclass's __init__
            warnings.warn(f"Cut: {', '.join(big)}, over {LONG:g} m: a milling cutter's lengths are in m here "
                          "(in mm?)", PmStiffWarning, stacklevel=3)


def _real(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


def check_cut(cut) -> Cut:
    """``cut`` as given, if it is a :class:`Cut`.

    Raises:
        InputError: anything else (a dict of its fields too).
    """
    if not isinstance(cut, Cut):
        text = repr(cut) if len(repr(cut)) <= 60 else repr(cut)[:57] + "..."
        hint = "; for a dict of its fields, Cut(**cut)" if isinstance(cut, dict) else ""
        raise InputError(f"cut = {text}: expected a Cut (pmstiff.core.machining.milling.Cut, SI){hint}")
    return cut


def immersion(cut: Cut) -> tuple[float, float]:
    """(φ_st, φ_ex) of the cutting arc (rad).

    Raises:
        InputError: ``cut`` not a :class:`Cut`.
    """
    check_cut(cut)
    arc = math.acos(1.0 - 2.0 * cut.radial_depth / cut.diameter)
    return (0.0, arc) if cut.mode == "up" else (math.pi - arc, math.pi)


def tooth_forces(cut: Cut, phi) -> np.ndarray:
    """``(..., 4)`` one tooth's F_x, F_y, F_z (N, feed frame) and torque about +z (N·m) at immersion ``phi``
    (rad, any real: taken modulo 2π; zero outside the cutting arc).

    Raises:
        InputError: ``cut`` not a :class:`Cut`; ``phi`` not finite numbers.
    """
    st, ex = immersion(cut)
    try:
        raw = np.asarray(phi)
    except ValueError:                                       # ragged nested lists
        raw = np.asarray(None)
    if raw.dtype.kind not in "iuf" or not np.isfinite(raw).all():      # no str, None, bool, NaN
        text = repr(phi) if len(repr(phi)) <= 60 else repr(phi)[:57] + "..."
        raise InputError(f"phi = {text}: expected finite immersion angles (rad)")
    phi = raw.astype(float)
    p = np.mod(phi, 2 * math.pi)
    cutting = (p >= st) & (p <= ex)
    h = cut.feed_per_tooth * np.sin(p)
    a = cut.axial_depth
    Ft, Fr, Fa = a * (cut.K_tc * h + cut.K_te), a * (cut.K_rc * h + cut.K_re), a * (cut.K_ac * h + cut.K_ae)
    out = np.stack([-Ft * np.cos(p) - Fr * np.sin(p), Ft * np.sin(p) - Fr * np.cos(p), Fa, Ft * cut.diameter / 2], -1)
    return np.where(cutting[..., None], out, 0.0)


def mean_forces(cut: Cut) -> np.ndarray:
    """``(4,)`` the mean F̄_x, F̄_y, F̄_z (N, feed frame) and T̄ (N·m about +z), closed form (module docstring).

    Raises:
        InputError: ``cut`` not a :class:`Cut`.
    """
    check_cut(cut)
    N, a, c, D = cut.teeth, cut.axial_depth, cut.feed_per_tooth, cut.diameter

    def primitive(f):
        fx = N * a * c / (8 * math.pi) * (cut.K_tc * math.cos(2 * f) - cut.K_rc * (2 * f - math.sin(2 * f))) \
            + N * a / (2 * math.pi) * (-cut.K_te * math.sin(f) + cut.K_re * math.cos(f))
        fy = N * a * c / (8 * math.pi) * (cut.K_tc * (2 * f - math.sin(2 * f)) + cut.K_rc * math.cos(2 * f)) \
            - N * a / (2 * math.pi) * (cut.K_te * math.cos(f) + cut.K_re * math.sin(f))
        fz = N * a / (2 * math.pi) * (-cut.K_ac * c * math.cos(f) + cut.K_ae * f)
        torque = N * a * D / (4 * math.pi) * (-cut.K_tc * c * math.cos(f) + cut.K_te * f)
        return np.array([fx, fy, fz, torque])

    st, ex = immersion(cut)
    return primitive(ex) - primitive(st)


def wrenches(positions, cut: Cut, axis=(0.0, 0.0, 1.0)) -> np.ndarray:
    """``(N, 6)`` the mean cutting wrench on the tool at each path point (N, N·m, base axes, at the tool point).

    The feed at point i is the direction to point i + 1 (the last point keeps the previous segment's),
    projected on the plane normal to ``axis``: x_f; z_f = ``axis`` (unit, base axes, from the tool tip
    towards the spindle; ``(3,)`` or ``(N, 3)``), y_f = z_f × x_f; the wrench is
    (x_f·F̄_x + y_f·F̄_y + z_f·F̄_z; z_f·T̄).

    Raises:
        InputError: ``cut`` not a :class:`Cut`; fewer than two points, positions or axis not finite, a zero
            axis, or a segment along the axis (no feed direction; the message names the point).
    """
    check_cut(cut)
    try:
        p = np.asarray(positions, dtype=float)
        z = np.asarray(axis, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"positions {str(positions)[:40]!r}, axis {str(axis)[:40]!r}: expected (N, 3) and (3,) "
                         "arrays of numbers (m, base axes)") from None
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2 or not np.isfinite(p).all():
        raise InputError(f"positions of shape {p.shape}: expected (N, 3) finite tool positions (m), N >= 2")
    try:
        z = np.broadcast_to(z, p.shape)
    except ValueError:
        raise InputError(f"axis of shape {z.shape}: expected (3,) or ({len(p)}, 3)") from None
    size = np.linalg.norm(z, axis=1)
    if not np.isfinite(z).all() or not (size > 0).all():
        raise InputError(f"axis {np.asarray(axis).tolist()}: expected a finite non-zero vector (3,) or (N, 3)")
    z = z / size[:, None]
    step = np.diff(p, axis=0)
    step = np.vstack([step, step[-1:]])
    feed = step - np.einsum("ni,ni->n", step, z)[:, None] * z
    length = np.linalg.norm(feed, axis=1)
    scale = max(float(np.abs(p).max()), 1.0)
    flat = ~(length > 1e-12 * scale)
    if flat.any():
        i = int(np.flatnonzero(flat)[0])
        raise InputError(f"path point {i}: the segment to the next point has no component normal to the tool axis "
                         "(a plunge or a repeated point); expected a feed direction in the cutting plane")
    x = feed / length[:, None]
    y = np.cross(z, x)
    F = mean_forces(cut)
    return np.concatenate([x * F[0] + y * F[1] + z * F[2], z * F[3]], 1)
