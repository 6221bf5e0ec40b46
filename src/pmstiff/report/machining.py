"""The report's machining section (docs/path.md): the paper's helix prototype (2UPR–2PRU, Sec. 2.2) cutting
the helical contour of paper Eq. 5 under a mean milling wrench and its own weight. The tool's elastic error
along the path, what the compensating commands leave (on the coordinates the machine controls and on the
others), and the height at which to put the part.

Kept cheap: the linear model, a few tens of points, the placement over one offset on a small grid; the
weight makes every point an energy solution on the augmented tree (about 0.1 s each), which is the cost.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.machining.milling import Cut, mean_forces, wrenches
from ..io import plots
from ..io.markdown import ReportSection, table
from ..machines.upr_pru import kinematics
from ..machines.upr_pru.design import Design
from .section import masses

GRAVITY = (0.0, 0.0, -9.81)
#: Paper Eq. 5's times (s): the first two turns of the helix (one turn is 4 s).
TIMES = (0.0, 8.0)
#: An aluminium alloy's mechanistic coefficients (Altintas, ch. 2) and a small finishing cut (SI).
CUT = Cut(K_tc=796e6, K_rc=169e6, K_ac=222e6, K_te=27.7e3, K_re=30.8e3, K_ae=1.7e3, teeth=2,
          feed_per_tooth=0.05e-3, axial_depth=1e-3, radial_depth=1e-3, diameter=6e-3, mode="down")
#: The placement's offset of the task coordinate z (m): the path (z 89.9–114.9 mm) moved within the design's z_range.
PLACE_Z = (-0.004, 0.04)
_COORDS = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class MachiningStudy:
    """What the section prints, as computed (SI): the path, its wrenches, and the three results
    (:class:`pmstiff.core.machining.path.PathError`, :class:`pmstiff.core.machining.compensation.Compensation`,
    :class:`pmstiff.core.machining.placement.Placement`)."""

    mech: object
    times: np.ndarray
    task: dict
    wrench: np.ndarray
    error: object
    compensation: object
    placement: object
    seconds: float


def machine():
    """The helix prototype's :class:`pmstiff.Mechanism` with its tool at o' = o + h·w (YAML ``tool``)."""
    from ..core.mechanism import Mechanism  # deferred: pinocchio
    from ..machines.upr_pru.model import Manipulator
    d = Design.prototype()
    man = Manipulator(d)
    return Mechanism.from_texts(man.urdf_text, man.closures_text + f"tool: {{offset: [0, 0, {d.h!r}]}}\n")


def machining_study(points: int = 32, grid: int = 5, refine: int = 2) -> MachiningStudy:
    """The helix of Eq. 5 (``points`` samples of :data:`TIMES`) on the prototype under :data:`CUT` and the
    weight: ``path_error``, ``compensate`` (linear model) and ``place_path`` over z (:data:`PLACE_Z`, ``grid``
    values, ``refine`` halvings). Task coordinates: z = z, ry = β, rx = γ (report/loads.py)."""
    m = machine()
    t0 = time.perf_counter()
    t = np.linspace(*TIMES, points)
    _, z, beta, gamma = kinematics.helix_poses(Design.prototype(), t)
    task = {"z": z, "ry": beta, "rx": gamma}
    unloaded = m.path_error(task, np.zeros(6))
    w = wrenches(unloaded.position, CUT)
    err = m.path_error(task, w, gravity=GRAVITY)
    comp = m.compensate(task, w, gravity=GRAVITY)
    best = m.place_path(task, w, over={"z": PLACE_Z}, gravity=GRAVITY, grid=grid, refine=refine)
    return MachiningStudy(m, t, task, w, err, comp, best, time.perf_counter() - t0)


def _worst(v: np.ndarray) -> float:
    return float(np.nanmax(np.abs(v)))


def _cell(k: int, v: float) -> str:
    return f"{1e3 * v:.4g}" if k < 3 else f"{np.degrees(v):.4g}"


def machining_section(out: Path, points: int = 32, grid: int = 5, refine: int = 2) -> ReportSection:
    """The section of :func:`machining_study`, its figure (error along the path) written into ``out``."""
    s = machining_study(points, grid, refine)
    m, e, c, pl = s.mech, s.error, s.compensation, s.placement
    d = Design.prototype()
    links, members = masses(m, e.q[0])
    kg = sum(links.values()) + sum(members.values())
    fx, fy, fz, torque = mean_forces(CUT)
    sec = ReportSection("Machining: the helix of Eq. 5 under a milling wrench and the weight")
    sec.lines += [
        f"The paper's helix prototype (Sec. 2.2: l = {1e3 * d.l:g} mm, d = {1e3 * d.d:g} mm steel members) with "
        f"its tool at o' = o + h·w, h = {1e3 * d.h:g} mm (YAML `tool`), follows the helix of paper Eq. 5 for "
        f"t = {TIMES[0]:g}–{TIMES[1]:g} s (two turns of radius 5 mm, rising "
        f"{1e3 * 0.002 * np.pi / 2 * TIMES[1]:.3g} mm), {points} points, the poses z, β, γ of `helix_poses` as "
        f"task z, ry, rx. Load at the tool (base axes): the mean milling wrench of docs/path.md 4 (down milling, {CUT.teeth} teeth, ⌀{1e3 * CUT.diameter:g} mm, feed "
        f"{1e3 * CUT.feed_per_tooth:g} mm/tooth, axial and radial depth {1e3 * CUT.axial_depth:g} mm, aluminium "
        f"coefficients K_tc = {CUT.K_tc / 1e6:g} N/mm²: mean forces ({fx:.3g}, {fy:.3g}, {fz:.3g}) N in the feed "
        f"frame, spindle torque {1e3 * torque:.3g} N·mm), the feed along each segment, plus the machine's weight "
        f"({kg:.3g} kg moving, {GRAVITY[2]:g} m/s² along z). Linear model (`path_error`, `compensate`).", ""]
    rows = []
    ctrl = set(c.controlled)
    for k, name in enumerate(_COORDS):
        unit = "mm" if k < 3 else "deg"
        rows.append((f"{name} ({unit})", "controlled" if name in ctrl else "not controlled",
                     _cell(k, _worst(c.before[:, k])), _cell(k, _worst(c.after[:, k]))))
    norm_before = float(np.nanmax(np.linalg.norm(e.translation, axis=1)))
    norm_after = float(np.nanmax(np.linalg.norm(c.after[:, :3], axis=1)))
    rows.append(("tool translation, norm (mm)", "", f"{1e3 * norm_before:.4g}", f"{1e3 * norm_after:.4g}"))
    sec.lines += ["Largest error along the path, loaded − nominal tool coordinates (x, y, z and the angles of the "
                  "task's rotation order), before and after compensation:", ""]
    sec.lines += table(("coordinate", "commands", "before", "after compensation"), rows)
    left = list(c.uncontrolled)
    sec.lines += ["", f"The commands (z, β, γ) cancel the error on the controlled coordinates to "
                  f"{c.tol:g} m | rad in {c.iterations} steps; {', '.join(left)} are not the machine's to set. "
                  "Correcting the tool's orientation moves its parasitic x and y: the uncorrectable part is "
                  "what is left there after compensation, not before, and it is reported, not hidden.", ""]
    grid_rows = [(f"{1e3 * zo:+.4g}", "out of reach" if not np.isfinite(g) else f"{1e3 * g:.4g}")
                 for zo, g in zip(pl.grid["z"], pl.grid_error)]
    sec.lines += [f"Where to put the part (`place_path` over the z offset {1e3 * PLACE_Z[0]:+g} to "
                  f"{1e3 * PLACE_Z[1]:+g} mm, the path kept in the design's z range "
                  f"{1e3 * d.z_range[0]:g}–{1e3 * d.z_range[1]:g} mm; {grid} grid values then a compass search of "
                  f"{refine} halvings, "
                  f"{pl.evaluations} placements, each the whole path): the worst tool translation error against "
                  "the z offset:", ""]
    sec.lines += table(("z offset (mm)", "worst tool error (mm)"), grid_rows)
    before = float(np.nanmax(np.linalg.norm(e.translation, axis=1)))
    sec.lines += ["", f"Best: z offset {1e3 * pl.offset['z']:+.4g} mm, worst tool error {1e3 * pl.error:.4g} mm "
                  f"against {1e3 * before:.4g} mm as given ({100 * (pl.error / before - 1):+.1f} %)"
                  + ("; at a bound of the search: the best placement is at the edge of the z range searched."
                     if min(abs(pl.offset["z"] - b) for b in PLACE_Z) < 1e-12 else ".")]
    png = plots.path_errors("2UPR–2PRU prototype: tool error along the helix", {
        "before (|tool translation|)": 1e3 * np.linalg.norm(e.translation, axis=1),
        "after, on z (controlled)": 1e3 * np.abs(c.after[:, 2]),
        "after, on x, y (not controlled)": 1e3 * np.linalg.norm(c.after[:, :2], axis=1),
        f"at the best placement (z {1e3 * pl.offset['z']:+.3g} mm), before": 1e3 * np.linalg.norm(
            pl.table.translation, axis=1)}, Path(out) / "machining_path_error.png")
    sec.files.append(png)
    sec.lines += ["", f"![tool error along the helix]({png.name})", "",
                  f"Cost: {s.seconds:.3g} s on one core ({points} points; the weight makes each point an energy "
                  "solution on the augmented tree, the compensation several per point and the placement "
                  f"{pl.evaluations} × {points})."]
    sec.summary.append(f"machining (helix prototype, milling + weight, {points} points): worst tool error "
                       f"{1e3 * before:.4g} mm; after compensation {1e3 * norm_after:.4g} mm (not controlled: "
                       f"{', '.join(left)}); best z offset {1e3 * pl.offset['z']:+.4g} mm: {1e3 * pl.error:.4g} mm")
    return sec
