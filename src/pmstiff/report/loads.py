"""The report's sections on the machine under load (docs/loads.md): the paper's Table 2 cases linear,
with self-weight and nonlinear, and load–deflection curves of the 2UPR–2PRU and the gallery 3-RPS,
the engine's nonlinear path beside the corotational FE's (the ``fea`` extra).

Coarse load steps keep the run short (each curve is one load stepping of the engine with 8 springs
per member, its increments halved near the end until the limit load is known to 1e-3 × the reference
load, and one FE load-control run); paper units in the text and figures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import data
from ..core.spatial.screws import twist_words
from ..errors import ConvergenceError
from ..fea import corotational
from ..fea.linear import spec_of
from ..io import plots
from ..machines import gallery
from ..machines.upr_pru.stiffness import deformation
from ..machines.upr_pru.task import task_of
from .section import COMPONENTS, ReportSection, masses, percent_differences, percent_text, round_off_cut

GRAVITY = (0.0, 0.0, -9.81)
ELEMENTS = 8
#: How far the curves go (× the reference load), unless a limit load comes first.
MAX_FACTOR = 10.0
_TO_CLI = np.array([1e3, 1e3, 1e3, 1.0, 1.0, 1.0])


def _case_pose(m, case):
    return m.assemble(task=task_of(case["z"] / 1e3, case["beta"], case["gamma"]))


def table2_section(manip, case4=None, elements: int = ELEMENTS) -> ReportSection:
    """Table 2's four cases: linear (Table 3's numbers), with self-weight, nonlinear (8 springs per member).

    ``case4``: the nonlinear D (6,) at case 4 when already solved (the curve's point at 1×), or None;
    ``elements``: springs per member of the nonlinear column.
    """
    m = manip.mechanism
    sec = ReportSection("Table 2 cases under load: linear, with self-weight, nonlinear")
    links, member_kg = masses(m, m.home)
    bodies, members = sum(links.values()), sum(member_kg.values())
    sec.lines += [f"The 2UPR–2PRU with the generator's assumed masses (docs/format.md 3.7): steel members "
                  f"(7850 kg/m³) {members:.4g} kg, bodies (platform plate) {bodies:.4g} kg, "
                  f"{bodies + members:.4g} kg moving in all. Linear: Table 3's pmstiff column. With "
                  "self-weight: the same plus standard gravity 9.81 m/s² along the base's −z (docs/loads.md 4). "
                  f"Nonlinear: `equilibrium(q, w, elements={elements})` without weight (docs/loads.md 5). "
                  "Difference: in % of the largest linear translation (δx, δy, δz) or rotation (δθ, δφ, δψ).",
                  "", "| case | component | linear | with self-weight | nonlinear | nonlinear − linear |",
                  "|---|---|---|---|---|---|"]
    worst = agree = small = 0.0
    for case in data.paper_tables()["table2_cases"]:
        w = np.array(case["wrench"], float)
        q = _case_pose(m, case)
        lin = deformation(manip.design, case["z"] / 1e3, case["beta"], case["gamma"], w) * _TO_CLI
        generic = m.deformation(q, w) * _TO_CLI
        agree = max(agree, float(np.abs(generic - lin).max() / np.abs(lin).max()))
        weight = lin + m.deformation(q, w, gravity=GRAVITY) * _TO_CLI - generic
        if case["case"] == 4 and case4 is not None:
            nl = np.asarray(case4, float) * _TO_CLI
        else:
            nl = m.equilibrium(q, w, steps=4 if case["case"] == 4 else 1, elements=elements).D * _TO_CLI
        # below 1e-9 of the largest of its kind a component is round-off: printed as 0, a kind that is
        # round-off as a whole has no percentages ("/")
        size = 1e3 * m.length_scale
        cut = [round_off_cut(v, lin, size) for v in (lin, weight, nl)]
        pct = percent_differences(lin, nl, size)
        diff = [percent_text(v) for v in pct]
        rel = float(np.nanmax(np.abs(pct), initial=0.0))
        if case["case"] == 4:
            worst = rel
        else:
            small = max(small, rel)
        for k, name in enumerate(COMPONENTS):
            sec.lines.append(f"| {case['case']} | {name} | {cut[0][k]:.5g} | {cut[1][k]:.5g} | {cut[2][k]:.5g} | "
                             f"{diff[k]} |")
    sec.lines += ["", "The weight is added as the difference it makes in the generic engine (its linear D_M "
                  f"agrees with the analytic one of Table 3 to {agree:.1e} of the largest component). Cases 1–3 (100 N, "
                  f"100 N·m) are within {small:.2g} % of linear; case 4, at {worst:.3g} %, is far past it."]
    sec.summary.append(f"Table 2 under load: masses {bodies + members:.4g} kg; case 4 nonlinear differs from "
                       f"linear by up to {worst:.1f} % of the largest component")
    return sec


#: The load stepping's smallest increment, as a share of MAX_FACTOR × the load: the limit load to
#: 1e-3 × the reference load. Each increment that fails near the limit costs a Newton run of 25
#: iterations; one halving (an increment of half a step) stopped the curves short of their limits.
LIMIT_STEP = 1e-4


def limit_text(m, w, factor: float, mode) -> str:
    """A limit point at ``factor`` × ``w`` (N, N·m at o, base axes): the load in N and N·m and, with
    ``mode`` (6,) the platform's motion there (:attr:`pmstiff.core.loads.nonlinear.Equilibrium.limit_mode`),
    that motion in words."""
    wl = factor * np.asarray(w, float)
    text = (f"a limit point at {factor:.4g}×: F = ({', '.join(f'{v:.4g}' for v in wl[:3])}) N, "
            f"M = ({', '.join(f'{v:.4g}' for v in wl[3:])}) N·m")
    if mode is not None:
        text += f", the platform's motion there {twist_words(mode, m.length_scale)}"
    return text


def engine_path(m, q, w, steps: int, elements: int = ELEMENTS) -> tuple[list, list, str]:
    """The engine's equilibrium path to MAX_FACTOR × ``w`` or its limit: (factors, D (6,) each, how it ended).

    ``steps`` increments of MAX_FACTOR / ``steps`` ×, halved near the end down to :data:`LIMIT_STEP`,
    so that a limit load comes out to 1e-3 × ``w`` (:func:`limit_text`).
    """
    from ..core.loads.nonlinear import Statics  # deferred: pinocchio
    s_got, D_got = [0.0], [np.zeros(6)]

    def record(s, D):
        s_got.append(MAX_FACTOR * s)
        D_got.append(D)

    try:
        eq = Statics(m, q, None, elements).equilibrium(MAX_FACTOR * w, steps=steps, on_step=record,
                                                       min_step=LIMIT_STEP)
        end = (limit_text(m, w, MAX_FACTOR * eq.load_factor, getattr(eq, "limit_mode", None)) if eq.limit
               else f"the full {MAX_FACTOR:g}× reached")
    except ConvergenceError:
        end = (f"no equilibrium found beyond {s_got[-1]:.4g}× in increments down to {MAX_FACTOR * LIMIT_STEP:.3g}×, "
               "with the tangent still positive definite there (not a limit point)")
    return s_got, D_got, end


def curve_section(title: str, m, q, w, load_label: str, steps: int, out: Path, stem: str,
                  elements: int = ELEMENTS, path=None) -> ReportSection:
    """The load–deflection curve of ``m`` at ``q`` along ``w``: engine (``elements`` springs per member;
    ``path`` its :func:`engine_path` when already solved), corotational FE and linear."""
    sec = ReportSection(title)
    s, D, end = path or engine_path(m, q, w, steps, elements)
    lin = np.linalg.norm(m.deformation(q, w)[:3]) * 1e3
    top = max(s[-1], 1.0)
    curves = {f"engine, nonlinear ({elements} springs per member)": (s, [1e3 * np.linalg.norm(d[:3]) for d in D])}
    fe_line = ""
    try:
        factors = np.arange(1, 81) / 80
        path = corotational.deformation_path(spec_of(m), q, MAX_FACTOR * w, factors=factors, elements=ELEMENTS,
                                max_step=1 / 160, min_step=1e-4)
    except ImportError as exc:
        fe_line = (f"Skipped, the corotational FE curve: the `fea` extra is not installed ({exc}); "
                   "pip install 'pmstiff[fea]'.")
        fe_reached = None
        sec.summary.append(f"{title}: FE curve skipped, needs pip install 'pmstiff[fea]'")
    else:
        fs = MAX_FACTOR * np.asarray(path["factors"], float)
        fe_reached = MAX_FACTOR * float(path["reached"])
        curves["corotational FE (8 elements per member)"] = (
            np.r_[0.0, fs], np.r_[0.0, 1e3 * np.linalg.norm(np.asarray(path["D"]).reshape(-1, 6)[:, :3], axis=1)])
        errs = []                                   # (factor, error) at the load factors both recorded
        for k, fi in enumerate(fs):
            j = int(np.argmin(np.abs(np.asarray(s) - fi)))
            if abs(s[j] - fi) < 1e-9:
                ref = np.asarray(path["D"])[k]
                errs.append((fi, np.abs(D[j] - ref).max() / np.abs(ref).max()))
        early = [e for f, e in errs if f <= 0.9 * fe_reached]
        fe_line = (f"Corotational FE (load control, steps of {MAX_FACTOR / 160:.3g}×): "
                   f"{'the full load' if path['converged'] else f'no convergence beyond {fe_reached:.4g}×'}. "
                   + (f"Engine against FE, largest component error in % of the largest component: "
                      f"{100 * max(early):.2g} % up to 90 % of the FE's last load, "
                      f"{100 * errs[-1][1]:.2g} % at {errs[-1][0]:.4g}× (near the limit the tangent is soft "
                      "and small differences of the models show)." if early else ""))
        if end.startswith("a limit point") and not path["converged"]:
            fe_line += (f" The engine's limit load is {100 * (s[-1] / fe_reached - 1):+.1f} % off the FE's last "
                        f"converged load ({s[-1]:.4g}× against {fe_reached:.4g}×).")
    curves["linear"] = ([0.0, top], [0.0, top * lin])
    png = plots.load_deflection(title, load_label, curves, out / f"{stem}.png")
    sec.files.append(png)
    sec.lines += [f"Load: {load_label}, w = {[float(v) for v in w]} (N, N·m at o, base axes), scaled by the "
                  f"load factor, dead; from 0 to {MAX_FACTOR:g}× or "
                  f"the limit load, whichever comes first. Engine (`equilibrium`, {elements} springs per member, "
                  f"load steps of {MAX_FACTOR / steps:.3g}×, halved near the end down to {MAX_FACTOR * LIMIT_STEP:.2g}×): "
                  f"{end}.", "", fe_line, "",
                  f"![{title}]({png.name})"]
    sec.summary.append(f"{title}: engine {end.split(': F = ')[0]}"
                       + ("" if fe_reached is None else f"; FE to {fe_reached:.4g}×"))
    return sec


#: Load steps of the 2UPR–2PRU's curve over 0–10× case 4 (0.5× each: one lands on case 4 itself).
UPR_STEPS = 20
#: The gallery machine of the second curve (4 springs per member: within 1 % of the FE, tests/fea), its reference load (N, N·m at o, base axes).
GALLERY_CURVE = ("3-rps", (2e4, -1e4, -5e4, 2e3, 1e3, 0.0))


def sections(manip, out: Path) -> list[ReportSection]:
    """The three sections (Table 2 under load, the 2UPR–2PRU's curve, the gallery machine's)."""
    out = Path(out)
    case = data.paper_tables()["table2_cases"][3]
    m = manip.mechanism
    w4 = np.array(case["wrench"], float)
    label4 = "case 4's W_M"
    q4 = _case_pose(m, case)
    path = engine_path(m, q4, w4, UPR_STEPS)
    at1 = [d for f, d in zip(path[0], path[1]) if abs(f - 1.0) < 1e-9]
    secs = [table2_section(manip, at1[0] if at1 else None),
            curve_section("Load–deflection: 2UPR–2PRU at case 4's pose", m, q4, w4, label4, UPR_STEPS, out,
                          "load_deflection_upr_pru", path=path)]
    name, w = GALLERY_CURVE
    g = gallery.build(name)
    secs.append(curve_section(f"Load–deflection: gallery {g.name} at home", g, g.home, np.array(w),
                              "w_ref", 10, out, f"load_deflection_{name}", elements=4))
    return secs
