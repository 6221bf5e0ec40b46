"""``pmstiff report``: the paper's checks reproduced, written as Markdown with figures.

Paper units in the report (mm, N, N·m, degrees; rotations in rad as in Table 3),
every column labelled. Reference numbers come from the packaged paper tables.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np

from .. import data
from ..errors import InputError
from ..io import plots
from ..io.outputs import install_folder
from ..machines.upr_pru import kinematics, workspace
from ..machines.upr_pru.design import Design
from ..machines.upr_pru.stiffness import deformation, evaluate, stiffness_index
from ..units import TO_PAPER
from . import checks as validate
from .exploration import exploration_section as exploration
from .gallery_checks import gallery_section
from .idealisation import idealisation_section
from .identification import identification_section
from .loads import sections as load_sections
from .machining import machining_section
from .modes import modes_section
from .section import COMPONENTS, ReportSection, design_of, extra_missing, symmetric_rounded
from .section import SYMMETRIC_ROUND_OFF as _ROUNDOFF
from .views import report_section as still_section

COLUMNS = ("dx_mm", "dy_mm", "dz_mm", "dtheta_rad", "dphi_rad", "dpsi_rad")


def helix_check(t=None):
    """Paper Eq. 5 helix on the prototype: q(t) by Eq. 4, back to the tool tip by
    Pinocchio forward kinematics. Returns (t, q (N, 4) m, error (N,) m)."""
    from ..machines.upr_pru.model import Manipulator  # deferred: pinocchio
    proto = Manipulator(Design.prototype())
    t = np.linspace(0.0, 20.0, 401) if t is None else np.asarray(t, float)
    tool, z, b, g = kinematics.helix_poses(proto.design, t)
    q = proto.inverse_kinematics(z, b, g)
    back = np.array([proto.forward_kinematics(qk) for qk in q])
    tip = kinematics.tool_tip(proto.design, back[:, 0], back[:, 1], back[:, 2])
    return t, q, np.linalg.norm(tip - tool, axis=-1)


def kinematics_section(manip, out: Path) -> ReportSection:
    """Inverse/forward kinematics checks and the helix actuator plot (paper Fig. 2) into ``out``."""
    sec = ReportSection("Kinematics checks")
    z, b, g = kinematics.random_reachable_poses(manip.design, 200)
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
        ours = TO_PAPER * deformation(design_of(manip), case["z"] / 1e3, case["beta"], case["gamma"],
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


def table3_section(manip) -> ReportSection:
    """Paper Table 3: D_M of the four load cases against the paper's theory and FEA columns."""
    sec = ReportSection("Table 3: platform deformation in the four cases of Table 2")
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
    sec.summary.append("  case  component   pmstiff      paper theory  error     paper FEA     error")
    sec.summary += [f"  {r['case']:>4}  {r['component']:<10} {r['ours']:>11.4e}  {r['theory']:>11.4e}"
                    f"{'*' if r['misprint'] else ' '} {_pct(r['err_theory']):>9}  {r['fea']:>11.4e}"
                    f"{'*' if r['misprint'] else ' '} {_pct(r['err_fea']):>9}" for r in rows]
    sec.summary.append("  * printed exponent taken as a misprint (x0.1), see the report")
    return sec


def compliance_section(manip) -> ReportSection:
    """Paper Eqs. 11 and 16: the four limb compliances C_L at Table 2 case 3 (symmetric part)."""
    sec = ReportSection("Limb compliance matrices, Table 2 case 3")
    c = data.paper_tables()["table2_cases"][2]
    res = evaluate(design_of(manip), c["z"] / 1e3, c["beta"], c["gamma"])
    names = ("UPR 1", "UPR 2", "PRU 3", "PRU 4")
    sec.lines += ["Paper Eqs. 11 and 16 in the basis (actuation force, constraint force, constraint "
                  "couple); entries in m/N, 1/N and rad/(N·m). C_L is symmetric: printed is its "
                  "symmetric part (C_L + C_Lᵀ)/2, with entries below "
                  f"{_ROUNDOFF:g} × max|C_L| (round-off of the products Wᵀ·C_beam·W) shown as 0.", ""]
    for i, name in enumerate(names):
        sec.lines += [f"**{name}**", "", "```"]
        sec.lines += ["  ".join(f"{v: .6e}" for v in row) for row in symmetric_rounded(res.C_L[i])]
        sec.lines += ["```", ""]
    sec.lines.append(f"Condition number of K_M at this pose: {res.condition:.4g}.")
    return sec


def _fmt_stats(st: dict) -> str:
    return f"{st['min']:.4g} | {st['max']:.4g} | {st['mean']:.4g}"


def workspace_sections(manip, out: Path, progress: bool = False) -> list[ReportSection]:
    """Paper Figs. 8, 9, the singularities and Table 4 (Table 1 design)."""
    tables = data.paper_tables()
    return [_figure8_section(manip, out, tables), _singularities_section(manip, tables),
            _figure9_section(manip, out, tables), _table4_section(manip, tables, progress)]


def _figure8_section(manip, out: Path, tables: dict) -> ReportSection:
    """Fig. 8: seven κ maps at the paper's height, one per single load."""
    f8 = tables["figure8_loads"]
    z8 = f8["z"] / 1e3
    fig8 = ReportSection(f"Figure 8: κ at z = {f8['z']:g} mm under seven loads")
    fig8.lines += ["Full grid β, γ ∈ [−40°, 40°] in 1° steps (the paper shows the top-left quarter). "
                   "Grey hatch: out of reach; dashed: singular line (its β marked above the frame; the "
                   "β axis runs 1.5° past the grid so that a line on its border stays in view). Every map "
                   "has a log colour scale with 1-2-5 ticks (1…9 within a narrow range) and 10° axis ticks.",
                   ""]
    for key in "abcdefg":
        g = workspace.orientation_grid(design_of(manip), z8, f8[key])
        path = plots.kappa_map(g, out / f"fig8{key}.png", f"Fig. 8{key}: W_M = {f8[key]} (N, N·m)")
        fig8.files.append(path)
        fig8.lines += [f"**8{key}** W_M = {f8[key]} (N, N·m): κ from {np.nanmin(g.kappa):.4g} to "
                       f"{np.nanmax(g.kappa):.4g} J⁻¹; {int((~g.reachable).sum())} of {g.kappa.size} grid "
                       "poses out of reach (hatched)", "", f"![Fig. 8{key}]({path.name})", ""]
    fig8.summary.append(f"Fig. 8 a-g: 7 maps at z = {f8['z']:g} mm")
    return fig8


def _singularities_section(manip, tables: dict) -> ReportSection:
    """The singular lines at Fig. 8's height, their Pinocchio check and κ on approach."""
    f8 = tables["figure8_loads"]
    z8 = f8["z"] / 1e3
    sing = ReportSection("Singularities")
    sb = workspace.singular_beta(design_of(manip), z8)
    inside = sb[np.abs(sb) <= manip.design.beta_limit + np.radians(1)]
    sigma = workspace.limb_rank_margin(design_of(manip), z8, inside)
    away = workspace.limb_rank_margin(design_of(manip), z8, np.array([0.0]))
    sing.lines += [f"A PRU link parallel to x (the square root of Eq. 4 vanishes) at z = {f8['z']:g} mm: "
                   f"β = {', '.join(f'{np.degrees(b):+.4f}°' for b in inside)} (paper: "
                   f"{', '.join(f'{b:+g}°' for b in f8['singular_beta_deg'])}); the singularity does not "
                   "depend on γ. Beyond these lines the PRU limbs cannot reach. Confirmed from the Pinocchio "
                   "twist matrices of the PRU limbs (smallest singular value, lengths scaled by l): "
                   f"{', '.join(f'{v:.1e}' for v in np.min(sigma, -1))} at the singular poses against "
                   f"{np.min(away):.3f} at β = 0.", "",
                   "κ on approach to the singular line (γ = 0), J⁻¹, for the single loads of Fig. 8:", "",
                   "| β − β_s (deg) | " + " | ".join(f"8{k} {f8[k]}" for k in "abcdef") + " |",
                   "|---" * 7 + "|"]
    bs = inside[inside > 0][0] if (inside > 0).any() else inside[0]
    for delta in (10.0, 5.0, 1.0, 0.1, 0.01, 0.001):
        b = bs - np.sign(bs) * np.radians(delta)
        ks = [float(stiffness_index(design_of(manip), z8, b, 0.0, f8[k])) for k in "abcdef"]
        sing.lines.append(f"| {-np.sign(bs) * delta:+g} | " + " | ".join(f"{k:.5g}" for k in ks) + " |")
    sing.lines += ["", "In this model κ stays finite and continuous up to the singular line: with the "
                   "actuators locked, each PRU limb still transmits three independent wrenches there, so "
                   "K_M keeps full rank (condition number of order 10³–10⁴). At the singular pose itself "
                   "pmstiff raises SingularPoseError, since the actuator no longer controls the limb."]
    sing.summary.append("singular beta at z = 600 mm: "
                        + ", ".join(f"{np.degrees(b):+.3f} deg" for b in inside))
    return sing


def _figure9_section(manip, out: Path, tables: dict) -> ReportSection:
    """Fig. 9: κ maps at four heights under the combined load."""
    w9 = tables["table4_kappa"]["wrench"]
    fig9 = ReportSection("Figure 9: κ at four heights, combined load")
    fig9.lines += [f"W_M = {w9} (N, N·m); the same map rules as Fig. 8. Singular lines outside the "
                   "β range of the grid are not drawn; they are named under each map as outside.", ""]
    for k, zmm in zip("abcd", tables["figure9_heights"]):
        g = workspace.orientation_grid(design_of(manip), zmm / 1e3, w9)
        path = plots.kappa_map(g, out / f"fig9{k}.png", f"Fig. 9{k}: z = {zmm:g} mm, W_M = {w9} (N, N·m)")
        fig9.files.append(path)
        unreachable = int((~g.reachable).sum())
        fig9.lines += [f"**9{k}** z = {zmm:g} mm: κ from {np.nanmin(g.kappa):.4g} to {np.nanmax(g.kappa):.4g} "
                       f"J⁻¹; {unreachable} of {g.kappa.size} grid poses out of reach", "",
                       f"![Fig. 9{k}]({path.name})", ""]
    fig9.summary.append("Fig. 9 a-d: 4 maps")
    return fig9


def _table4_section(manip, tables: dict, progress: bool) -> ReportSection:
    """Table 4: κ statistics in the selected and other orientation ranges against the paper."""
    w9 = tables["table4_kappa"]["wrench"]
    t4 = ReportSection("Table 4: κ in the selected and other orientation ranges")
    heights = [float(h) for h in tables["figure9_heights"]]
    rows = workspace.table4(design_of(manip), [h / 1e3 for h in heights], w9, progress=progress)
    t4.lines += ["Selected ranges: β ∈ [−40°, 0°] with γ ∈ [−40°, −20°] or [20°, 40°], borders "
                 "inclusive; other: the rest of the ±40° grid (1° steps). Poses out of reach are excluded "
                 "and counted. κ in J⁻¹.", "",
                 "| z (mm) | range | poses (excluded) | pmstiff min | max | mean | paper min | max | mean |",
                 "|---|---|---|---|---|---|---|---|---|"]
    for h, r in zip(heights, rows):
        ref = tables["table4_kappa"][f"{h:g}"]
        for name in ("selected", "other"):
            st = r[name]
            t4.lines.append(f"| {h:g} | {name} | {st['count']} ({st['excluded']}) | {_fmt_stats(st)} | "
                            f"{' | '.join(f'{v:.4g}' for v in ref[name])} |")
    t4.lines += ["", "Selected/other ratio (min, max, mean) — pmstiff against the paper:", "",
                 "| z (mm) | pmstiff | paper |", "|---|---|---|"]
    for h, r in zip(heights, rows):
        ref = tables["table4_kappa"][f"{h:g}"]
        paper_ratio = [a / b for a, b in zip(ref["selected"], ref["other"])]
        ours = ", ".join(f"{100 * r['ratio'][k]:.1f} %" for k in ("min", "max", "mean"))
        theirs = ", ".join(f"{100 * v:.1f} %" for v in paper_ratio)
        t4.lines.append(f"| {h:g} | {ours} | {theirs} |")
    means = [r["selected"]["mean"] for r in rows]
    dev = np.array([[abs(r[n][k] / v - 1) for n in ("selected", "other")
                     for k, v in zip(("min", "max", "mean"), tables["table4_kappa"][f"{h:g}"][n])]
                    for h, r in zip(heights, rows)])
    mean_dev = dev[:, [2, 5]]
    higher = all(r["ratio"]["mean"] > 1 for r in rows)
    falling = bool(np.all(np.diff(means) < 0))
    t4.lines += ["", f"pmstiff against the paper's Table 4: entries differ by {100 * dev.min():.1f}–"
                 f"{100 * dev.max():.1f} % (means: {100 * mean_dev.min():.1f}–{100 * mean_dev.max():.1f} %), "
                 "while the same model reproduces Table 3 to about 1 %; the paper's grid, border and "
                 "unreachable-pose conventions for this table are not stated, and none tried reproduces it "
                 "as a whole. Trends: the mean κ of the selected ranges is "
                 + ("above" if higher else "not everywhere above") + " that of the other ranges at every "
                 "height, and the selected mean " + ("falls" if falling else "does not fall monotonically")
                 + " with height (" + " → ".join(f"{m:.3g}" for m in means) + " J⁻¹)."]
    t4.summary.append("Table 4 selected mean kappa: " + ", ".join(
        f"{h:g} mm {m:.4g} (paper {tables['table4_kappa'][f'{h:g}']['selected'][2]:g})"
        for h, m in zip(heights, means)))
    return t4


def design_workspace_section(manip, out: Path) -> ReportSection:
    """κ maps of any design: the combined load of Fig. 9 at four heights across its z_range,
    over its orientation range, with the singular lines and whole-grid statistics."""
    d = manip.design
    w = data.paper_tables()["table4_kappa"]["wrench"]
    limit = float(np.floor(np.degrees(min(d.beta_limit, d.gamma_limit))))
    sec = ReportSection("κ over the workspace")
    sec.lines += [f"W_M = {w} (N, N·m) at o; β, γ ∈ [−{limit:g}°, {limit:g}°] in 1° steps; heights "
                  "spread over the design's z_range. Grey hatch: out of reach; dashed: singular line.", "",
                  "| z (mm) | κ min | max | mean (J⁻¹) | out of reach | singular β (deg) |",
                  "|---|---|---|---|---|---|"]
    figures = []
    for k, z in enumerate(np.linspace(*d.z_range, 4)):
        g = workspace.orientation_grid(design_of(manip), float(z), w, 1.0, limit)
        st = workspace.region_stats(g.kappa, np.ones(g.kappa.shape, bool))
        sb = [f"{np.degrees(b):+.2f}" for b in g.singular_beta if abs(b) <= np.radians(limit + 1)]
        sec.lines.append(f"| {1e3 * z:.4g} | {_fmt_stats(st)} | {st['excluded']} of {g.kappa.size} | "
                         f"{', '.join(sb) or 'none in range'} |")
        path = plots.kappa_map(g, out / f"kappa_z{k + 1}.png",
                               f"κ at z = {1e3 * z:.4g} mm, W_M = {w} (N, N·m)")
        sec.files.append(path)
        figures += [f"![κ at z = {1e3 * z:.4g} mm]({path.name})", ""]
        sec.summary.append(f"kappa at z = {1e3 * z:.4g} mm: {_fmt_stats(st).replace(' |', ',')} J^-1")
    sec.lines += [""] + figures
    return sec


def render(design: Design, sections: list[ReportSection]) -> str:
    """The Markdown text of a report: the design's header, then each section."""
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
    """Write ``out_dir/report.md`` and its figures; return its path and summary lines.

    The report is built in a temporary folder beside ``out_dir`` and moved in when complete:
    the previous report's files (its manifest ``.pmstiff-report``, or the files its report.md
    links) are removed, the new ones moved in, report.md last. A build stopped midway leaves
    the previous report as it was and no temporary folder; other files in ``out_dir`` stay.

    Raises:
        InputError: ``out_dir`` is a file, or its parent folder cannot be written.
    """
    from ..machines.upr_pru.model import Manipulator  # deferred: pinocchio
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"out = {str(out)!r}: expected a folder for the report, found a file")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name or 'report'}.tmp-", dir=out.parent)).resolve()
    except OSError as exc:
        raise InputError(f"out = {str(out)!r}: cannot write a report there ({exc})") from None
    try:
        manip = Manipulator(design)
        sections = [kinematics_section(manip, tmp)]
        if manip.design == Design():
            sections += [table3_section(manip), compliance_section(manip), still_section(manip, tmp)]
            sections += workspace_sections(manip, tmp)
            sections += validate.sections(manip.design, fea=True, nonlinear=True)
            sections += load_sections(manip, tmp)
            sections += [gallery_section(), idealisation_section(tmp, manip), modes_section(tmp)]
            sections += [identification_section(), machining_section(tmp, points=16)]
            try:
                sections.append(exploration(tmp))
            except ImportError as exc:                  # pymoo is the `explore` extra, not the base install
                sections.append(extra_missing("Design exploration", "explore", exc))
        else:
            sections += [design_workspace_section(manip, tmp)]
            sections += validate.sections(manip.design, fea=True, nonlinear=False)
        (tmp / "report.md").write_text(render(manip.design, sections), encoding="utf-8")
        install_folder(tmp, out, "report.md")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    path = out / "report.md"
    summary = [f"design: {manip.design.name} ({manip.design.digest()})"]
    for s in sections:
        summary += [line.replace(str(tmp), str(out.resolve())) for line in s.summary]
    summary.append(f"report written to {path}")
    return path, summary
