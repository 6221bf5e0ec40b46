"""The report's still of the paper machine's deformed pose (headless Chromium)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import data
from ..view.paper import still
from ..view.stills import BrowserNotFoundError
from .section import ReportSection


def report_section(manip, out: str | Path = ".") -> ReportSection:
    """Report section with a still of Table 2 case 3 deformed (``out``/viewer_case3.png);
    without Chromium it says how to enable the figure instead of failing."""
    case = data.paper_tables()["table2_cases"][2]
    sec = ReportSection("3-D view: Table 2 case 3, deformed")
    desc = (f"z = {case['z']:g} mm, β = {np.degrees(case['beta']):g}°, γ = {np.degrees(case['gamma']):g}°, "
            f"W_M = {case['wrench']} (N, N·m), displacements × 2000")
    try:
        png = still(manip, (case["z"] / 1e3, case["beta"], case["gamma"]), case["wrench"], 2000.0,
                    Path(out) / "viewer_case3.png")
    except BrowserNotFoundError as exc:
        sec.lines.append(f"Still of {desc} not rendered: {exc}; then run the report again. "
                         "`pmstiff view --z 600 --beta 30 --gamma 30` shows it live.")
        sec.summary.append("3-D still skipped: no Chromium (apt-get install chromium)")
        return sec
    sec.files.append(png)
    sec.lines += [f"{desc}. The generic viewer of any described mechanism (pmstiff.view.mechanism) on "
                  "the 2UPR–2PRU's mechanism. Ghost: the undeformed mechanism. Solid: the deformed one, every "
                  "displacement × 2000 to first order (the mechanism's own solution): orange, the platform "
                  "moved by D_M; red, each limb's link as its deflected Timoshenko beam (clamped at B_i, "
                  "loaded at A_i by the wrench it carries, W_L·C_L⁻¹·W_Lᵀ·D_M); the joints moved by the "
                  "passive joint motions. Limbs and platform meet at the A_i. Large magnified turns stretch "
                  "the drawn parts (first order); the legend gives the largest. Arrows: the load at o, drawn "
                  "over the scene.",
                  "", f"![deformed pose, case 3]({png.name})"]
    sec.summary.append(f"3-D still: {png}")
    return sec
