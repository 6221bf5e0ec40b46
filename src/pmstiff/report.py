"""``pmstiff report``: the paper's checks reproduced, written as Markdown with figures.

Paper units in the report (mm, N, N·m, degrees; rotations in rad as in Table 3),
every column labelled. Reference numbers come from the packaged paper tables.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import data, kinematics, plots
from .design import Design
from .stiffness import deformation, evaluate

COMPONENTS = ("δx (mm)", "δy (mm)", "δz (mm)", "δθ (rad)", "δφ (rad)", "δψ (rad)")
COLUMNS = ("dx_mm", "dy_mm", "dz_mm", "dtheta_rad", "dphi_rad", "dpsi_rad")
TO_PAPER = np.array([1e3, 1e3, 1e3, 1.0, 1.0, 1.0])        # m → mm; rad stays


@dataclass
class Section:
    """One part of the report: Markdown lines, summary lines for the terminal, files."""

    title: str
    lines: list[str] = field(default_factory=list)
    summary: list[str] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def random_reachable_poses(design: Design, count: int, seed: int = 0):
    """``count`` reachable poses drawn uniformly in the design's ranges (m, rad)."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(*design.z_range, 4 * count)
    b = rng.uniform(-design.beta_limit, design.beta_limit, 4 * count)
    g = rng.uniform(-design.gamma_limit, design.gamma_limit, 4 * count)
    ok = kinematics.assemble(design, z, b, g, on_unreachable="nan").reachable
    return z[ok][:count], b[ok][:count], g[ok][:count]


def helix_check(t=None):
    """Paper Eq. 5 helix on the prototype: q(t) by Eq. 4, back to the tool tip by
    Pinocchio forward kinematics. Returns (t, q (N, 4) m, error (N,) m)."""
    from .model import Manipulator
    proto = Manipulator(Design.prototype())
    t = np.linspace(0.0, 20.0, 401) if t is None else np.asarray(t, float)
    tool, z, b, g = kinematics.helix_poses(proto.design, t)
    q = proto.inverse_kinematics(z, b, g)
    back = np.array([proto.forward_kinematics(qk) for qk in q])
    tip = kinematics.tool_tip(proto.design, back[:, 0], back[:, 1], back[:, 2])
    return t, q, np.linalg.norm(tip - tool, axis=-1)


def kinematics_section(manip, out: Path) -> Section:
    sec = Section("Kinematics checks")
    z, b, g = random_reachable_poses(manip.design, 200)
    closure = float(np.max(manip.closure_residual(z, b, g)))
    fk_err = 0.0
    for k in range(20):
        zz, bb, gg = manip.forward_kinematics(manip.inverse_kinematics(z[k], b[k], g[k]))
        fk_err = max(fk_err, abs(zz - z[k]), abs(bb - b[k]), abs(gg - g[k]))
    t, q, err = helix_check()
    fig = plots.helix_actuators(t, q, out / "helix_actuators.png", error_mm=1e3 * err)
    sec.files.append(fig)
    sec.lines += [
        "Closed-form inverse displacement (paper Eq. 4) against the Pinocchio model of the "
        "four open chains closed by 6D constraints.",
        "",
        "| check | poses | largest error | bound |",
        "|---|---|---|---|",
        f"| closure residual of the Eq. 4 configuration (m, rad) | {len(z)} | {closure:.3e} | 1e-10 |",
        f"| forward ∘ inverse kinematics (m, rad) | 20 | {fk_err:.3e} | 1e-9 |",
        f"| helix tool tip, FK of q(t) (mm) | {len(t)} | {1e3 * err.max():.3e} | 1e-9 "
        f"(paper, SolidWorks: {data.paper_tables()['helix_check']['paper_max_error_mm']:g}) |",
        "",
        f"![actuator values along the helix]({fig.name})",
    ]
    sec.summary += [f"closure residual (200 poses): {closure:.2e}",
                    f"FK∘IK error (20 poses): {fk_err:.2e}",
                    f"helix tool-tip error (prototype, {len(t)} samples): {1e3 * err.max():.2e} mm"]
    return sec


def table3_rows(manip, method: str = "analytic") -> list[dict]:
    """Our Table 3 deformations (paper units) beside the paper's theory and FEA columns.

    Each row: case, component, ours, theory, fea, and relative errors (None where the
    paper's value is zero); ``theory_used``/``fea_used`` are the printed values with
    known misprints corrected (:data:`pmstiff.data.MISPRINTS`), ``misprint`` flags them.
    """
    theory, fea = data.table3("theory"), data.table3("fea_ansys_beam188")
    rows = []
    for case in data.paper_tables()["table2_cases"]:
        n = case["case"]
        ours = TO_PAPER * deformation(manip, case["z"] / 1e3, case["beta"], case["gamma"],
                                      case["wrench"], method)
        for j, col in enumerate(COLUMNS):
            factor = data.MISPRINTS.get(("table3", n, col), 1.0)
            th, fe = theory[n][j] * factor, fea[n][j] * factor
            rows.append({"case": n, "component": COMPONENTS[j], "ours": float(ours[j]),
                         "theory": theory[n][j], "fea": fea[n][j],
                         "theory_used": th, "fea_used": fe, "misprint": factor != 1.0,
                         "err_theory": _rel(ours[j], th), "err_fea": _rel(ours[j], fe)})
    return rows


def _rel(value, ref):
    return None if ref == 0 or abs(ref) < 1e-12 else float((value - ref) / ref)


def _pct(x):
    return "/" if x is None else f"{100 * x:+.3f} %"


def table3_section(manip) -> Section:
    sec = Section("Table 3: platform deformation in the four cases of Table 2")
    rows = table3_rows(manip)
    cases = data.paper_tables()["table2_cases"]
    sec.lines += ["Loads at o, base axes. z in mm, angles in degrees, forces in N, moments in N·m.", "",
                  "| case | z (mm) | β (deg) | γ (deg) | Fx, Fy, Fz (N) | Mx, My, Mz (N·m) |",
                  "|---|---|---|---|---|---|"]
    for c in cases:
        w = c["wrench"]
        sec.lines.append(f"| {c['case']} | {c['z']:g} | {np.degrees(c['beta']):g} | "
                         f"{np.degrees(c['gamma']):g} | {w[0]:g}, {w[1]:g}, {w[2]:g} | "
                         f"{w[3]:g}, {w[4]:g}, {w[5]:g} |")
    sec.lines += ["", "| case | component | pmstiff | paper theory | error | paper FEA (ANSYS) | error |",
                  "|---|---|---|---|---|---|---|"]
    for r in rows:
        mark = " ¹" if r["misprint"] else ""
        sec.lines.append(f"| {r['case']} | {r['component']} | {r['ours']:.5g} | {r['theory']:.5g}{mark} | "
                         f"{_pct(r['err_theory'])} | {r['fea']:.5g}{mark} | {_pct(r['err_fea'])} |")
    worst = max(abs(r["err_theory"]) for r in rows if r["err_theory"] is not None)
    case1 = [r for r in rows if r["case"] == 1 and r["component"].startswith("δz")][0]
    sec.lines += ["", "¹ Printed as 4.17e-1 (theory) and 4.16e-1 (FEA) in the paper; case 3 scaled by "
                  "the loads gives about 4.1e-2, so the exponent is taken as a misprint and the error "
                  "is against the value times 0.1.", "",
                  f"Largest deviation from the paper's theory column: {100 * worst:.2f} % "
                  f"(case 1, pure axial load: {100 * abs(case1['err_theory']):.3f} %). The paper does not "
                  "state its shear coefficient; pmstiff uses Cowper's k = 6(1+ν)/(7+6ν)."]
    sec.summary.append(f"Table 3: largest deviation from paper theory {100 * worst:.2f} % "
                       f"(case 1: {100 * abs(case1['err_theory']):.3f} %)")
    sec.summary += [f"  case {r['case']} {r['component']}: {r['ours']:.5g} (paper {r['theory']:.5g}"
                    f"{', misprint' if r['misprint'] else ''})" for r in rows
                    if r["err_theory"] is not None and r["component"] in (COMPONENTS[0], COMPONENTS[2])]
    return sec


def compliance_section(manip) -> Section:
    sec = Section("Limb compliance matrices, Table 2 case 3")
    c = data.paper_tables()["table2_cases"][2]
    res = evaluate(manip, c["z"] / 1e3, c["beta"], c["gamma"])
    names = ("UPR 1", "UPR 2", "PRU 3", "PRU 4")
    sec.lines += ["Paper Eqs. 11 and 16 in the basis (actuation force, constraint force, constraint "
                  "couple); entries in m/N, 1/N and rad/(N·m).", ""]
    for i, name in enumerate(names):
        sec.lines += [f"**{name}**", "", "```"]
        sec.lines += ["  ".join(f"{v: .6e}" for v in row) for row in res.C_L[i]]
        sec.lines += ["```", ""]
    sec.lines.append(f"Condition number of K_M at this pose: {res.condition:.4g}.")
    return sec


def render(design: Design, sections: list[Section]) -> str:
    head = ["# pmstiff report", "",
            f"Design: **{design.name}** (hash `{design.digest()}`): l1 = {1e3 * design.l1:g} mm, "
            f"l2 = {1e3 * design.l2:g} mm, l3 = {1e3 * design.l3:g} mm, l4 = {1e3 * design.l4:g} mm, "
            f"l = {1e3 * design.l:g} mm, d = {1e3 * design.d:g} mm, E = {design.E / 1e9:g} GPa, "
            f"G = {design.G / 1e9:g} GPa, ν = {design.nu:g}, shear coefficient k = {design.k_shear:.4f}.", ""]
    body = []
    for s in sections:
        body += [f"## {s.title}", ""] + s.lines + [""]
    return "\n".join(head + body)


def build(out_dir: str | Path = "out", design: Design | None = None) -> tuple[Path, list[str]]:
    """Write ``out_dir/report.md`` and its figures; return its path and summary lines."""
    from .model import Manipulator
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    manip = Manipulator(design)
    sections = [kinematics_section(manip, out)]
    if manip.design == Design():
        sections += [table3_section(manip), compliance_section(manip)]
    path = out / "report.md"
    path.write_text(render(manip.design, sections), encoding="utf-8")
    summary = [f"design: {manip.design.name} ({manip.design.digest()})"]
    for s in sections:
        summary += s.summary
    summary.append(f"report written to {path}")
    return path, summary
