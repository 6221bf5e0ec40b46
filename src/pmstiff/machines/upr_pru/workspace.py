"""Workspace evaluation (paper Section 4): κ maps, singularities, Table 4 statistics.

Grids are in the orientation workspace (β, γ) at one height z; ``kappa[i, j]``
belongs to ``beta[i]``, ``gamma[j]``. Angles in rad in the API; grid steps and
limits are given in degrees because the paper's grids are (1° steps, ±40°).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from ...core.spatial.screws import check_wrench
from ...core.stiffness.conditioning import balanced_condition
from ...errors import InputError
from .design import as_design as _design
from .stiffness import as_manipulator, check_method, evaluate

#: Largest orientation grid one map may hold (poses): a 1 MB-per-row-free budget of about
#: 18 bytes per pose (κ, condition, masks), i.e. ~70 MB; a ±40° map at 0.04° steps.
MAX_GRID_POSES = 4_000_000

#: Table 4's selected ranges (deg, borders inclusive): β ∈ [-40, 0] with γ ∈ [-40, -20] or [20, 40].
SELECTED_RANGES = (((-40.0, 0.0), (-40.0, -20.0)), ((-40.0, 0.0), (20.0, 40.0)))


@dataclass(frozen=True)
class OrientationGrid:
    """κ over a (β, γ) grid at height z.

    Attributes:
        z: height of o (m). wrench: (6,) W_M (N, N·m). method: how K_M was computed.
        beta, gamma: ``(nb,)``, ``(ng,)`` grid axes (rad). beta_deg, gamma_deg: the same in degrees.
        kappa: ``(nb, ng)`` stiffness index (J⁻¹), NaN where unreachable or singular.
        reachable: ``(nb, ng)`` every limb reaches.
        singular: ``(nb, ng)`` the singular curve (a PRU link parallel to x) crosses the
            cell, i.e. lies within half a step in β, or the pose is exactly singular.
        condition: ``(nb, ng)`` balanced condition number cond₂(S·K_M·S) of
            :mod:`pmstiff.core.stiffness.conditioning` (NaN where κ is).
        singular_beta: β of the inverse-kinematic singularities at this height (rad).
    """

    z: float
    wrench: np.ndarray
    method: str
    beta: np.ndarray
    gamma: np.ndarray
    beta_deg: np.ndarray
    gamma_deg: np.ndarray
    kappa: np.ndarray
    reachable: np.ndarray
    singular: np.ndarray
    condition: np.ndarray
    singular_beta: np.ndarray


def _real(name: str, value, unit: str) -> float:
    """A real scalar (Python or numpy number, 0-d array) as float, else InputError."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        if not (isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf"):
            raise InputError(f"{name} = {value!r}: expected one number ({unit})")
    v = float(value)
    if not np.isfinite(v):
        raise InputError(f"{name} = {v:g} {unit}: expected a finite number")
    return v


def grid_size(step_deg: float, limit_deg: float) -> int:
    """Points of :func:`grid_axis_deg` per axis, computed without allocating.

    Raises:
        InputError: a step or limit that is not a number, not positive, or |limit| ≥ 90°.
    """
    step_deg = _real("step_deg", step_deg, "deg")
    limit_deg = _real("limit_deg", limit_deg, "deg")
    if not step_deg > 0:
        raise InputError(f"step_deg = {step_deg:g}: expected a positive number of degrees")
    if not 0 < limit_deg < 90:
        raise InputError(f"limit_deg = {limit_deg:g}: expected 0 < limit < 90 degrees")
    return 2 * int(np.floor(limit_deg / step_deg + 1e-9)) + 1


def check_grid(step_deg: float, limit_deg: float, max_poses: int = MAX_GRID_POSES) -> int:
    """Poses of a (β, γ) grid; InputError, before anything is allocated, above ``max_poses``."""
    n = grid_size(step_deg, limit_deg)
    if n * n > max_poses:
        smallest = 2 * limit_deg / (np.sqrt(max_poses) - 1)
        raise InputError(f"step {float(step_deg):g} deg over ±{float(limit_deg):g} deg gives {n} × {n} = "
                         f"{float(n) * n:.3g} poses per map: expected at most {max_poses:.3g} poses per map "
                         f"(a step of at least {np.ceil(smallest * 1e3) / 1e3:g} deg)")
    return n * n


def grid_axis_deg(step_deg: float, limit_deg: float) -> np.ndarray:
    """−limit … +limit in steps (deg), both ends included, rounded to kill drift."""
    n = (grid_size(step_deg, limit_deg) - 1) // 2
    return np.round(np.arange(-n, n + 1) * float(step_deg), 10)


def singular_beta(manip, z: float) -> np.ndarray:
    """β (rad) where a PRU link is parallel to x at height z, sorted; |β| < 90°.

    The radicand of paper Eq. 4 vanishes when the link's horizontal span equals l:
    z·tanβ + a·cosβ + c = 0 with (a, c) = (−l3, l4 ∓ l) for limb 3 and (l3, −l4 ∓ l)
    for limb 4. With t = tan(β/2) this is the quartic
    (a − c)t⁴ + 2z·t³ − 2a·t² + 2z·t + (a + c) = 0, solved for its real roots.
    The singularity does not depend on γ (A3, A4 lie on the u axis).

    Raises:
        InputError: ``z`` is not one positive height (an array gets this too: call once per height).
    """
    d = _design(manip)
    if np.ndim(z) != 0:       # one set of roots per height, of varying count: no batch shape
        raise InputError(f"z with shape {np.shape(z)}: expected one height (a number, m); the singular β "
                         "differ in number between heights, so call singular_beta once per height")
    try:
        z = float(z)
    except (TypeError, ValueError):
        raise InputError(f"z = {z!r}: expected a positive height (a number, m)") from None
    if not (np.isfinite(z) and z > 0):
        raise InputError(f"z = {z!r} m: expected a positive height")
    roots = []
    for a, c in ((-d.l3, d.l4 - d.l), (-d.l3, d.l4 + d.l), (d.l3, -d.l4 - d.l), (d.l3, -d.l4 + d.l)):
        for t in np.roots([a - c, 2 * z, -2 * a, 2 * z, a + c]):
            if abs(t.imag) < 1e-9:
                b = 2 * np.arctan(t.real)
                if abs(b) < np.pi / 2 - 1e-9 and abs(z * np.tan(b) + a * np.cos(b) + c) < 1e-9:
                    roots.append(b)
    return np.unique(np.round(np.array(roots), 14))


def limb_rank_margin(manip, z: float, beta, gamma=0.0) -> np.ndarray:
    """Smallest singular value of each PRU limb's twist matrix (Pinocchio), ``(..., 2)``.

    The twists are scaled to unit angular and l-sized linear parts; the value drops
    to zero at an inverse-kinematic singularity, confirming :func:`singular_beta`.
    """
    m = as_manipulator(_design(manip))           # a Manipulator warns (deprecated)
    beta = np.asarray(beta, float)
    J = m.limb_jacobians(np.full(beta.shape, z), beta, np.broadcast_to(gamma, beta.shape))[..., 2:, :, :]
    J = J.copy()
    J[..., :3, 0] /= m.design.l        # the prismatic column: a pure translation, made unitless
    J[..., :3, 1:] /= m.design.l       # moments of the revolute columns per unit length
    return np.linalg.svd(J, compute_uv=False)[..., -1]


def orientation_grid(manip, z: float, wrench, step_deg: float = 1.0, limit_deg: float = 40.0,
                     method: str = "analytic", progress: bool = False) -> OrientationGrid:
    """κ over β, γ ∈ [−limit, limit] at height z (paper Figs. 8, 9).

    Args:
        manip: a :class:`~pmstiff.Design` (a Manipulator is deprecated). z: height of o (m).
        wrench: W_M (N, N·m) at o, base axes.
        step_deg, limit_deg: grid step and half-range (deg).
        method: "analytic" (compiled closed forms) or "pinocchio" (row by row).
        progress: show a tqdm progress bar over the β rows.

    Raises:
        InputError: bad wrench, step, limit, height or method.
    """
    check_method(method)
    w = check_wrench(wrench)
    if w.shape != (6,) or not np.any(w):
        raise InputError(f"wrench {w.tolist()}: expected one non-zero load of 6 numbers")
    z = _real("z", z, "m")
    if not z > 0:
        raise InputError(f"z = {z:g} m: expected a positive height")
    check_grid(step_deg, limit_deg)                       # refuse before any allocation
    design = _design(manip)
    bd = gd = grid_axis_deg(step_deg, limit_deg)
    beta, gamma = np.radians(bd), np.radians(gd)
    from . import batch  # deferred: numba
    r = batch.kappa_grid(design, [z], beta, gamma, w, condition=True)
    kappa, status, condition = r.kappa[0], r.cause[0], r.condition[0]
    reachable = status != batch.UNREACHABLE
    if method == "pinocchio":
        rows = range(len(beta))
        if progress:
            rows = tqdm(rows, desc=f"κ map z = {1e3 * z:g} mm (pinocchio)", unit="row")
        for i in rows:
            K = evaluate(manip, z, beta[i], gamma, "pinocchio", "nan", "nan").K_M
            ok = np.isfinite(K).all((-1, -2))
            D = np.linalg.solve(np.where(ok[:, None, None], K, np.eye(6)), np.broadcast_to(w, (gamma.size, 6))[..., None])
            kappa[i] = np.where(ok, 1.0 / (D[..., 0] @ w), np.nan)
            condition[i] = np.where(ok, balanced_condition(K), np.nan)
    valid = np.isfinite(condition)
    if valid.any() and not (np.isfinite(kappa[valid]) & (kappa[valid] > 0)).all():
        raise InputError(f"wrench {w.tolist()}: κ = 1/(W_Mᵀ·C_M·W_M) leaves the floating-point range "
                         "for a load this small or large; expected a load within about 1e-100 … 1e100 N")
    sb = singular_beta(design, z)
    near = np.zeros(beta.shape, bool)
    for s in sb:
        near |= np.abs(beta - s) <= np.radians(step_deg) / 2 + 1e-12
    singular = (status == 2) | (near[:, None] & np.ones(gamma.shape, bool))
    return OrientationGrid(z=float(z), wrench=w, method=method, beta=beta, gamma=gamma,
                           beta_deg=bd, gamma_deg=gd, kappa=kappa, reachable=reachable,
                           singular=singular, condition=condition, singular_beta=sb)


def selected_mask(grid: OrientationGrid, ranges=SELECTED_RANGES) -> np.ndarray:
    """``(nb, ng)`` True inside Table 4's selected ranges (deg, borders inclusive)."""
    B, G = np.meshgrid(grid.beta_deg, grid.gamma_deg, indexing="ij")
    mask = np.zeros(B.shape, bool)
    for (b0, b1), (g0, g1) in ranges:
        mask |= (B >= b0) & (B <= b1) & (G >= g0) & (G <= g1)
    return mask


def region_stats(kappa: np.ndarray, mask: np.ndarray) -> dict:
    """min / max / mean of the finite κ under ``mask``, with counts (no NaN leaks)."""
    values = kappa[mask & np.isfinite(kappa)]
    out = {"count": int(values.size), "excluded": int(mask.sum() - values.size)}
    if values.size:
        out.update(min=float(values.min()), max=float(values.max()), mean=float(values.mean()))
    else:
        out.update(min=np.nan, max=np.nan, mean=np.nan)
    return out


def table4(manip, heights, wrench, step_deg: float = 1.0, limit_deg: float = 40.0,
           method: str = "analytic", progress: bool = False) -> list[dict]:
    """Paper Table 4: κ statistics in the selected and other orientation ranges per height.

    Args:
        heights: heights of o (m).

    Returns:
        One dict per height: ``z`` (m), ``selected`` and ``other`` (see :func:`region_stats`;
        unreachable or singular poses are excluded and counted) and the ``ratio`` of the
        selected to the other statistics.
    """
    heights = np.atleast_1d(np.asarray(heights, float))
    it = heights
    if progress:
        it = tqdm(heights, desc="Table 4", unit="height")
    out = []
    for z in it:
        g = orientation_grid(manip, float(z), wrench, step_deg, limit_deg, method)
        sel = selected_mask(g)
        s, o = region_stats(g.kappa, sel), region_stats(g.kappa, ~sel)
        ratio = {k: s[k] / o[k] for k in ("min", "max", "mean")}
        out.append({"z": float(z), "selected": s, "other": o, "ratio": ratio})
    return out
