"""What every section of the report shares: the deformation columns and their round-off rules (the
section record and the Markdown table are :mod:`pmstiff.io.markdown`'s)."""

from __future__ import annotations

import numpy as np

from ..io.markdown import ReportSection, table

__all__ = ["COMPONENTS", "ROUND_OFF", "ReportSection", "table", "extra_missing", "round_off_cut",
           "percent_differences", "percent_text", "masses", "symmetric_rounded", "SYMMETRIC_ROUND_OFF", "design_of"]

COMPONENTS = ("δx (mm)", "δy (mm)", "δz (mm)", "δθ (rad)", "δφ (rad)", "δψ (rad)")
#: Round-off, relative: a component of D under this share of the largest of its kind prints as 0, and
#: a kind (translations, or rotations × the machine's size) under this share of the other has no
#: percentages of its own ("/").
ROUND_OFF = 1e-9


def extra_missing(title: str, extra: str, exc: Exception) -> ReportSection:
    """The one-line section of a part of the report whose optional dependencies are not installed."""
    line = f"Skipped: the `{extra}` extra is not installed ({exc})."
    return ReportSection(title, [line], [f"{title.lower()}: skipped, needs pip install 'pmstiff[{extra}]'"])


def _kind_scales(linear, length: float) -> tuple[np.ndarray, np.ndarray]:
    """(largest |component| of each kind repeated (6,), whether that kind is round-off (6,))."""
    lin = np.asarray(linear, float)
    t, r = float(np.abs(lin[:3]).max()), float(np.abs(lin[3:]).max())
    top = max(t, r * length)
    off = [t <= ROUND_OFF * top, r * length <= ROUND_OFF * top]
    return np.repeat([t, r], 3), np.repeat(off, 3)


def round_off_cut(values, linear, length: float) -> np.ndarray:
    """``values`` (6,) with each component under :data:`ROUND_OFF` × the largest of its kind in
    ``linear`` (6,) set to 0 (translations in the unit of ``length``, rotations in rad)."""
    scale, _ = _kind_scales(linear, length)
    v = np.asarray(values, float)
    return np.where(np.abs(v) < ROUND_OFF * scale, 0.0, v) + 0.0


def percent_differences(linear, other, length: float) -> np.ndarray:
    """``(6,)`` (other − linear) of D in % of the largest linear component of its kind (δx, δy, δz or
    δθ, δφ, δψ), both cut by :func:`round_off_cut`; NaN for a kind whose linear part is round-off
    (all of it under :data:`ROUND_OFF` × the other kind, rotations × ``length``): a percentage of
    round-off is noise.

    Args:
        linear, other: D (6,) as translations (the unit of ``length``) and rotations (rad).
        length: the machine's size, in the unit of the translations.
    """
    scale, off = _kind_scales(linear, length)
    a, b = round_off_cut(linear, linear, length), round_off_cut(other, linear, length)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 100.0 * (b - a) / scale
    return np.where(off | ~(scale > 0), np.nan, out)


def percent_text(value: float, spec: str = "+.2f") -> str:
    """A difference of :func:`percent_differences` as text: ``"+1.23 %"``, ``"/"`` where it is NaN."""
    return "/" if not np.isfinite(value) else f"{value:{spec}} %"


def masses(mech, q) -> tuple[dict, dict]:
    """The moving masses at ``q`` as the report states them: ``({URDF link: kg}, {member: kg})`` (links of
    the rigid tree with an inertial; members with a density)."""
    from ..core.loads.inertia import link_inertias, member_mass  # deferred: pinocchio
    links: dict = {}
    for _, name, inertia in link_inertias(mech.model):
        links[name] = links.get(name, 0.0) + float(inertia.mass)
    members = {m.name: member_mass(mech, m, q) for m in mech.members if m.material.density}
    return links, members


#: Relative to max|C|: entries below are products' round-off (the limb compliances C_L of the report).
SYMMETRIC_ROUND_OFF = 1e-10


def symmetric_rounded(C, rel: float = SYMMETRIC_ROUND_OFF) -> np.ndarray:
    """The symmetric part of a matrix with round-off-level entries (below ``rel``·max|C|) set to 0.

    Args:
        C: ``(..., n, n)``; rel: the relative threshold.

    Returns:
        ``(..., n, n)`` (C + Cᵀ)/2 with the small entries exactly 0.
    """
    C = np.asarray(C, float)
    S = (C + np.swapaxes(C, -1, -2)) / 2
    scale = np.abs(S).max(axis=(-2, -1), keepdims=True)
    return np.where(np.abs(S) < rel * scale, 0.0, S)


def design_of(manip):
    """The 2UPR–2PRU's Design of a report section's machine (the sections take its Manipulator or Design):
    what the paper functions take."""
    return getattr(manip, "design", manip)
