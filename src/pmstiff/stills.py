"""Stills of the viewer's scene: headless Chromium renders the saved page to PNG
(software WebGL, the flags of SPEC.md), and the report section built on it."""

from __future__ import annotations

from typing import TYPE_CHECKING

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from .errors import PmStiffError

if TYPE_CHECKING:
    from .report import Section


class BrowserNotFoundError(PmStiffError, RuntimeError):
    """No Chromium to render a still; the message says how to install one."""


def browser() -> str:
    """Path of a Chromium (env ``PMSTIFF_CHROMIUM``, chromium, chromium-browser, google-chrome).

    Raises:
        BrowserNotFoundError: none is on PATH (the message says how to install one).
    """
    for name in filter(None, (os.environ.get("PMSTIFF_CHROMIUM"), "chromium", "chromium-browser",
                              "google-chrome")):
        if shutil.which(name):
            return shutil.which(name)
    raise BrowserNotFoundError("no Chromium found (PMSTIFF_CHROMIUM, chromium, chromium-browser, "
                               "google-chrome): install one, e.g. `apt-get install -y "
                               "--no-install-recommends chromium` on Debian")


def render_png(html: str | Path, png_path: str | Path, window: tuple[int, int] = (800, 600),
               timeout: float = 120.0) -> Path:
    """Screenshot a page of ``window`` px with headless Chromium, software WebGL (SPEC flags).

    Raises:
        BrowserNotFoundError: no Chromium. PmStiffError: Chromium failed or wrote no PNG.
    """
    png, page = Path(png_path).resolve(), Path(html).resolve()
    png.parent.mkdir(parents=True, exist_ok=True)
    png.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(prefix="pmstiff-chromium-") as profile:
        flags = ("headless no-sandbox disable-gpu disable-quic no-first-run disable-background-networking "
                 "disable-component-update disable-sync use-angle=swiftshader enable-unsafe-swiftshader "
                 "hide-scrollbars virtual-time-budget=5000").split()      # the budget lets WebGL draw
        cmd = [browser(), *(f"--{f}" for f in flags), f"--user-data-dir={profile}",
               f"--window-size={window[0]},{window[1]}", f"--screenshot={png}", page.as_uri()]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True)
        try:
            out, _ = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, 9)                   # its own session: only its helpers
            out, _ = proc.communicate()
    if proc.returncode != 0 or not png.is_file():
        raise PmStiffError(f"chromium exited {proc.returncode} without writing {png}: "
                           f"{out.decode(errors='replace')[-1500:]}")
    return png


def still(manip, pose, wrench, scale: float = 2000.0, png_path: str | Path = "view.png",
          limb_wrenches: bool = False, window: tuple[int, int] = (800, 600)) -> Path:
    """PNG of :func:`show`'s scene (legend overlay, no control panel) by headless Chromium.

    Raises:
        BrowserNotFoundError: no Chromium. Others as :func:`show` and :func:`render_png`.
    """
    from .viewer import show
    browser()                                        # fail before building the scene
    with tempfile.TemporaryDirectory(prefix="pmstiff-view-") as tmp:
        with show(manip, pose, wrench, scale, limb_wrenches=limb_wrenches) as viewer:
            page = viewer.save(Path(tmp) / "view.html", controls=False)
        return render_png(page, png_path, window)


def report_section(manip, out: str | Path = ".") -> "Section":
    """Report section with a still of Table 2 case 3 deformed (``out``/viewer_case3.png);
    without Chromium it says how to enable the figure instead of failing."""
    from . import data
    from .report import Section
    case = data.paper_tables()["table2_cases"][2]
    sec = Section("3-D view: Table 2 case 3, deformed")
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
    sec.lines += [f"{desc}. Ghost: the undeformed mechanism. Solid: the deformed one, every "
                  "displacement × 2000 to first order: orange, the platform moved by D_M; red, each limb's "
                  "link as its Timoshenko beam (clamped at B_i, loaded at A_i by its share "
                  "W_L·C_L⁻¹·W_Lᵀ·D_M of the load); the joints moved by the limbs' passive joint motions "
                  "dq, solved from D_M = J·dq + (the beam's tip deflection at o). Limbs and platform meet "
                  "at the A_i. Large magnified turns stretch the drawn parts (first order); the legend "
                  "gives the largest. Arrows: the load at o, drawn over the scene.",
                  "", f"![deformed pose, case 3]({png.name})"]
    sec.summary.append(f"3-D still: {png}")
    return sec
