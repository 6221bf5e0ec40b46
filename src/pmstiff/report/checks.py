"""Finite-element validation of the stiffness model: tables for the report and the CLI.

Linear: the OpenSees frame model (:mod:`pmstiff.fea`) against the strain-energy
model (:mod:`pmstiff.machines.upr_pru.stiffness`) at Table 2's four cases and at random reachable
poses, beside the paper's ANSYS values. Nonlinear: the corotational model of any described
machine (:mod:`pmstiff.fea.corotational`, for the 2UPR–2PRU through
:mod:`pmstiff.fea.paper`) checked on large-deflection cantilevers, then the
linear model's error against it at Table 2 case 4 and along a load-scaling sweep.

Dicts carry SI values (m, rad, N, N·m, s); the Markdown tables print paper units
(mm, rad, N, N·m). ``pmstiff validate [--fea] [--nonlinear]`` prints the tables; with
``--machine NAME|all`` the gallery machines' checks (:mod:`pmstiff.report.gallery_checks`).
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import quad, solve_bvp

from .. import data
from ..fea import DEFAULT_PENALTY, convergence_study
from ..fea import deformation as fea_deformation
from ..fea import paper as nl
from ..fea.corotational import cantilever
from ..fea.opensees import INSTALL_HINT, opensees, relative_errors
from ..machines.upr_pru.design import Design
from ..machines.upr_pru.kinematics import random_reachable_poses
from ..machines.upr_pru.stiffness import deformation
from ..units import TO_PAPER
from .section import COMPONENTS, ReportSection, table

#: Most random poses ``validate --poses`` takes (each is one FE solve, a few ms).
MAX_POSES = 10000
#: Mattiasson (1981), tip-loaded elastica at P·L²/(E·I) = 1: horizontal shortening u/L,
#: deflection v/L, tip rotation (rad).
MATTIASSON_1 = (0.05643, 0.30172, 0.46135)


def table2_poses() -> list[dict]:
    """Table 2's four cases in SI: dicts with label, z (m), beta, gamma (rad), wrench (6,)."""
    return [{"label": f"case {c['case']}", "case": c["case"], "z": c["z"] / 1e3, "beta": c["beta"],
             "gamma": c["gamma"], "wrench": np.array(c["wrench"], float)}
            for c in data.paper_tables()["table2_cases"]]


def random_poses(design: Design, count: int = 20, seed: int = 0) -> list[dict]:
    """Reachable poses drawn uniformly (z in ``design.z_range``, β, γ in ±limits), each with a
    random load, components uniform in ±100 N and ±100 N·m (SI dicts as :func:`table2_poses`)."""
    z, b, g = random_reachable_poses(design, count, seed, margin=1e-3)
    w = np.random.default_rng([seed, 1]).uniform(-100.0, 100.0, (count, 6))
    return [{"label": f"random {k + 1}", "case": None, "z": float(z[k]), "beta": float(b[k]),
             "gamma": float(g[k]), "wrench": w[k]} for k in range(count)]


def linear_table(design: Design, poses, elements: int = 8, penalty: float | None = None) -> list[dict]:
    """Linear FE against the analytic model at each pose.

    Args:
        poses: dicts with z (m), beta, gamma (rad), wrench (6,) (N, N·m) and optionally
            label and case (Table 2 case number: adds the paper's ANSYS values).

    Returns:
        One dict per pose: the pose fields, ``analytic`` and ``fea`` (6,) (m, rad),
        ``err_translation`` and ``err_rotation`` (relative, see
        :func:`pmstiff.fea.relative_errors`), ``time_fea`` and ``time_analytic`` (s),
        ``paper_fea`` (6,) in paper units (mm, rad; misprints as printed) or None.

    Raises:
        ImportError: openseespy is missing. UnreachablePoseError, InputError: a bad pose.
    """
    penalty = DEFAULT_PENALTY if penalty is None else penalty
    ansys = data.table3("fea_ansys_beam188")
    rows = []
    for pose in poses:
        args = (pose["z"], pose["beta"], pose["gamma"], pose["wrench"])
        t0 = time.perf_counter()
        D_a = deformation(design, *args)
        t1 = time.perf_counter()
        D_f = fea_deformation(design, *args, elements=elements, penalty=penalty)
        t2 = time.perf_counter()
        et, er = relative_errors(D_f, D_a, length=design.l)
        case = pose.get("case")
        rows.append({**pose, "analytic": D_a, "fea": D_f, "err_translation": et, "err_rotation": er,
                     "time_analytic": t1 - t0, "time_fea": t2 - t1,
                     "paper_fea": np.array(ansys[case]) if case in ansys else None})
    return rows


def elastica(alpha: float) -> tuple[float, float, float]:
    """Inextensible cantilever under a dead tip load perpendicular to it, P·L²/(E·I) = alpha.

    Solves E·I·θ'' = −P·cos θ, θ(0) = 0, θ'(L) = 0 (scipy ``solve_bvp``); returns
    (u/L, v/L, θ(L)): shortening, deflection, tip rotation (rad).
    """
    s = np.linspace(0.0, 1.0, 401)
    sol = solve_bvp(lambda s, y: np.vstack([y[1], -alpha * np.cos(y[0])]),
                    lambda a, b: np.array([a[0], b[1]]), s,
                    np.vstack([0.5 * alpha * s * (1 - s / 2), np.full_like(s, 0.1)]),
                    tol=1e-10, max_nodes=100000)
    x = quad(lambda t: math.cos(sol.sol(t)[0]), 0.0, 1.0, epsabs=1e-13)[0]
    y = quad(lambda t: math.sin(sol.sol(t)[0]), 0.0, 1.0, epsabs=1e-13)[0]
    return 1.0 - x, y, float(sol.sol(1.0)[0])


def cantilever_checks(design: Design, elements: int = 16) -> list[dict]:
    """The corotational element on large-deflection cantilevers of the design's link.

    End moment φ·E·I/L bends the beam into an arc of angle φ (closed form: tip at
    L·(sin φ, 1 − cos φ)/φ); tip loads P·L²/(E·I) = 1, 10 against the elastica
    (:func:`elastica`; 1 also against Mattiasson's table). The FE section is made
    inextensible and shear-rigid (area ×1e4) to match the references.

    Returns:
        dicts with name, fe (3,), reference (3,) (x/L or u/L, y/L or v/L, rotation) and
        error (largest absolute difference, in units of L and rad).
    """
    E, I, L = design.E, design.inertia, design.l
    props = (E, design.G, 1e4 * design.area, I, design.polar_inertia, 1.0, L)
    out = []
    for phi, name in ((math.pi / 2, "end moment, quarter circle"),
                      (2 * math.pi, "end moment, full circle")):
        tip = cantilever(*props, (0, 0, 0, 0, 0, phi * E * I / L), elements=elements)[-1]
        ref = np.array([math.sin(phi) / phi, (1 - math.cos(phi)) / phi, phi])
        out.append({"name": name, "fe": np.array([tip[0] / L, tip[1] / L, tip[5]]),
                    "reference": ref})
    for alpha in (1.0, 10.0):
        tip = cantilever(*props, (0, alpha * E * I / L**2, 0, 0, 0, 0), elements=elements)[-1]
        name = f"tip load P·L²/EI = {alpha:g}"
        if alpha == 1.0:
            name += " (Mattiasson: " + ", ".join(map(str, MATTIASSON_1)) + ")"
        out.append({"name": name, "fe": np.array([1 - tip[0] / L, tip[1] / L, tip[5]]),
                    "reference": np.array(elastica(alpha))})
    for row in out:
        row["error"] = float(np.max(np.abs(row["fe"] - row["reference"])))
    return out


def nonlinear_study(design: Design, elements: int = 8, factors=None, mesh=(4, 8, 16)) -> dict:
    """Large deformation at Table 2 case 4: the linear model against the corotational FE.

    Returns:
        dict with ``cantilever`` (:func:`cantilever_checks`), ``linear_limit`` (relative
        errors of the nonlinear model at 1e-6 of the load against the analytic model),
        ``sweep`` (:func:`pmstiff.fea.paper.load_sweep` at the case 3/4 pose),
        ``thresholds`` {0.01: factor, 0.05: factor} where the linear error passes 1 % and
        5 % (None if never), ``case4`` (linear and nonlinear (6,) at the full load, errors,
        ``converged``, ``reached``), ``mesh`` (full-load results per mesh size) and
        ``time`` (s) of one full nonlinear solve.

    Raises:
        ImportError: openseespy is missing. UnreachablePoseError: the case 4 pose is out
        of reach for this design.
    """
    case = table2_poses()[3]
    pose = (case["z"], case["beta"], case["gamma"], case["wrench"])
    out = {"cantilever": cantilever_checks(design), "pose": case}
    small = nl.deformation_path(design, *pose, (1e-6,), elements)
    out["linear_limit"] = relative_errors(small["D"][0] / 1e-6, deformation(design, *pose))
    t0 = time.perf_counter()
    out["sweep"] = sweep = nl.load_sweep(design, *pose, factors=factors, elements=elements)
    out["time"] = time.perf_counter() - t0
    out["thresholds"] = sweep["thresholds"]
    last = int(np.argmax(sweep["factors"]))
    out["case4"] = {"linear": sweep["linear"][last], "nonlinear": sweep["nonlinear"][last],
                    "err_translation": float(sweep["err_translation"][last]),
                    "err_rotation": float(sweep["err_rotation"][last]),
                    "converged": sweep["converged"], "reached": sweep["reached"]}
    out["mesh"] = []
    for n in mesh:
        path = (nl.deformation_path(design, *pose, (1.0,), n) if n != elements else
                {"D": sweep["nonlinear"][sweep["factors"] == 1.0], "converged": sweep["converged"]})
        D = path["D"][-1] if len(path["D"]) else np.full(6, np.nan)
        et, er = relative_errors(deformation(design, *pose), D)
        out["mesh"].append({"elements": int(n), "nonlinear": D, "err_translation": et,
                            "err_rotation": er, "converged": bool(path["converged"])})
    return out


def _fmt(v) -> str:
    return ", ".join(f"{x:.5g}" for x in v)


def _linear_lines(design: Design, count: int, seed: int) -> tuple[list[str], list[str]]:
    # The paper's Table 2 poses and ANSYS values belong to its Table 1 design.
    cases = linear_table(design, table2_poses()) if design == Design() else []
    rand = linear_table(design, random_poses(design, count, seed))
    lines = ["OpenSees frame model (ElasticTimoshenkoBeam links, 8 elements each, shear area k·A; "
             "joints as zeroLength elements with stiff springs on the constrained directions only; "
             "rigid platform by rigidLink with the Transformation handler) against the "
             "strain-energy model. Loads at o, base axes, in N and N·m; deformations in mm and rad. "
             "Relative errors are ‖ΔD‖/‖D‖ of the translation and the rotation parts separately; "
             "the translation part is taken relative to max(‖δt‖, l·‖δθ‖), so that a random load "
             "whose translation at o nearly cancels is not divided by almost nothing.", ""]
    rows = []
    for r in cases:
        a, f = TO_PAPER * r["analytic"], TO_PAPER * r["fea"]
        rows += [(r["case"], comp, f"{a[j]:.6g}", f"{f[j]:.6g}",
                  f"{r['paper_fea'][j]:.5g}" + (" ¹" if (r["case"], j) == (4, 4) else ""))
                 for j, comp in enumerate(COMPONENTS)]
    if cases:
        lines += table(("case", "component", "analytic", "FE (OpenSees)", "paper FEA (ANSYS)"), rows)
        lines += ["", "¹ Printed in the paper as 4.16e-1, a misprint for about 4.16e-2 "
                  "(see the Table 3 section).", ""]
    rows = [(name, f"{max(r['err_translation'] for r in rs):.2e}",
             f"{max(r['err_rotation'] for r in rs):.2e}", "1e-4")
            for name, rs in (("Table 2 cases 1–4", cases),
                             (f"{len(rand)} random reachable poses", rand)) if rs]
    lines += table(("poses", "largest translation error", "largest rotation error", "bound"), rows)
    probe = cases[2] if cases else rand[0]
    conv = convergence_study(design, *[probe[k] for k in ("z", "beta", "gamma", "wrench")])
    coeff = np.median([max(m["err_translation"], m["err_rotation"]) * m["penalty"]
                       for m in conv["penalty"] if m["penalty"] <= 1e5])
    lines += ["", f"Convergence at {'case 3' if cases else probe['label']} (relative errors). ElasticTimoshenkoBeam is exact for "
              "end-loaded beams, so the mesh does not matter; the joint springs give an error "
              f"≈ {coeff:.2g}/penalty until round-off takes over:", ""]
    lines += table(("elements per link", "translation", "rotation"),
                    [(m["elements"], f"{m['err_translation']:.2e}", f"{m['err_rotation']:.2e}")
                     for m in conv["mesh"]])
    lines.append("")
    lines += table(("joint penalty (× link stiffness)", "translation", "rotation"),
                    [(f"{m['penalty']:.0e}", f"{m['err_translation']:.2e}",
                      f"{m['err_rotation']:.2e}") for m in conv["penalty"]])
    allr = cases + rand
    t_fe = np.median([r["time_fea"] for r in allr])
    t_an = np.median([r["time_analytic"] for r in allr])
    lines += ["", f"Time per pose (median of {len(allr)}): FE {1e3 * t_fe:.2f} ms, analytic "
              f"{1e3 * t_an:.3f} ms (single-pose calls; the analytic model also runs in batches)."]
    worst = max(max(r["err_translation"], r["err_rotation"]) for r in allr)
    summary = [f"FE vs analytic (linear): largest relative error {worst:.2e} over {len(allr)} "
               f"poses ({'Table 2 + ' if cases else ''}random); FE {1e3 * t_fe:.2f} ms/pose, analytic "
               f"{1e3 * t_an:.3f} ms/pose"]
    return lines, summary


def _nonlinear_lines(design: Design) -> tuple[list[str], list[str]]:
    st = nonlinear_study(design)
    c4, sw, th = st["case4"], st["sweep"], st["thresholds"]
    w = st["pose"]["wrench"]
    lines = ["Geometrically nonlinear model: corotational forceBeamColumn links (8 elements, "
             "elastic Timoshenko section), each free joint rotation a short corotational beam soft in "
             "torsion about the joint axis and stiff otherwise (a U joint's second axis turns with "
             "its first), platform and cross pieces as stiff beams; the model of any described "
             "machine (pmstiff.fea.corotational), built from the 2UPR–2PRU's description. Dead "
             "loads; Newton, load steps ≤ 2 %.", "",
             "Element check on a cantilever of the link's section (16 elements, inextensible):", ""]
    lines += table(("test", "FE (x/L or u/L, y/L or v/L, rad)", "reference", "largest difference"),
                    [(c["name"], _fmt(c["fe"]), _fmt(c["reference"]), f"{c['error']:.1e}")
                     for c in st["cantilever"]])
    et, er = st["linear_limit"]
    reached = ("reached" if c4["converged"] else
               f"NOT reached: the solve stopped at load factor {c4['reached']:.3g}")
    lines += ["", f"In the linear limit (1e-6 of the case 4 load) the nonlinear model agrees with "
              f"the analytic model to {et:.1e} (translation) and {er:.1e} (rotation).", "",
              f"Table 2 case 4 (z = 600 mm, β = γ = 30°, F = ({_fmt(w[:3] / 1e3)}) kN, "
              f"M = ({_fmt(w[3:] / 1e3)}) kN·m), full load {reached}:", ""]
    paper = np.array(data.table3("fea_ansys_beam188")[4])
    corrected = paper * np.array([data.MISPRINTS.get(("table3", 4, c), 1.0) for c in
                                  ("dx_mm", "dy_mm", "dz_mm", "dtheta_rad", "dphi_rad", "dpsi_rad")])
    lin, nonl = TO_PAPER * c4["linear"], TO_PAPER * c4["nonlinear"]
    lines += table(("component", "linear model", "nonlinear FE", "paper FEA (ANSYS)"),
                    [(comp, f"{lin[j]:.5g}", f"{nonl[j]:.5g}",
                      f"{paper[j]:.5g}" + (" ¹" if corrected[j] != paper[j] else ""))
                     for j, comp in enumerate(COMPONENTS)])
    gap_lin = relative_errors(corrected / TO_PAPER, c4["linear"])
    gap_nl = relative_errors(corrected / TO_PAPER, c4["nonlinear"])
    lines += ["", f"¹ misprint, about {corrected[4]:.3g}. The paper's ANSYS values differ from the "
              f"linear model by {100 * gap_lin[0]:.1f} % / {100 * gap_lin[1]:.1f} % (translation / "
              f"rotation) and from the nonlinear FE by {100 * gap_nl[0]:.1f} % / "
              f"{100 * gap_nl[1]:.1f} %, so its case 4 run was most likely geometrically linear.", "",
              f"Relative error of the linear model at the full load: "
              f"{100 * c4['err_translation']:.2f} % (translation), "
              f"{100 * c4['err_rotation']:.2f} % (rotation); the nonlinear rotation is the "
              "platform's rotation vector.", ""]
    lines += table(("load factor", "Fx (N)", "translation error", "rotation error"),
                    [(f"{lam:.3g}", f"{lam * w[0]:.4g}", f"{100 * a:.3f} %", f"{100 * b:.3f} %")
                     for lam, a, b in zip(sw["factors"], sw["err_translation"], sw["err_rotation"])])

    def say(v):
        return ("never (within the sweep)" if v is None else
                f"at load factor {v:.3g} (Fx = {v * w[0]:.4g} N, Mz = {v * w[5]:.4g} N·m)")
    lines += ["", f"The larger of the two errors passes 1 % {say(th[0.01])} and 5 % "
              f"{say(th[0.05])}.", "", "Mesh check of the nonlinear model at the full case 4 load:", ""]
    rows = []
    for m in st["mesh"]:
        d = TO_PAPER * m["nonlinear"]
        rows.append((m["elements"], _fmt(d[:3]), _fmt(d[3:]),
                     f"{100 * m['err_translation']:.2f} % / {100 * m['err_rotation']:.2f} %"))
    lines += table(("elements per link", "δx, δy, δz (mm)", "rotation (rad)",
                     "linear-model error t / r"), rows)
    lines += ["", f"One nonlinear sweep ({len(sw['factors'])} recorded factors, to the full "
              f"load): {st['time']:.2f} s."]
    summary = [f"nonlinear FE, case 4: linear-model error {100 * c4['err_translation']:.1f} % "
               f"(translation), {100 * c4['err_rotation']:.1f} % (rotation); 1 % {say(th[0.01])}, "
               f"5 % {say(th[0.05])}"]
    return lines, summary


def sections(design: Design, fea: bool = True, nonlinear: bool = False, count: int = 20,
             seed: int = 0) -> list:
    """Report sections (:class:`pmstiff.io.markdown.ReportSection`) of the FE checks, paper units.

    With openseespy missing, one section that says so and gives the install hint.

    Raises:
        UnreachablePoseError: a Table 2 pose is out of reach for ``design``.
    """
    if not (fea or nonlinear):
        return []
    try:
        opensees()
    except ImportError as exc:
        return [ReportSection("Finite-element checks (skipped)", [f"Skipped: {exc}"],
                        [f"FE checks skipped: openseespy missing ({INSTALL_HINT})"])]
    out = []
    if fea:
        lines, summary = _linear_lines(design, count, seed)
        out.append(ReportSection("Finite-element check of the linear model (OpenSees)", lines, summary))
    if nonlinear:
        lines, summary = _nonlinear_lines(design)
        out.append(ReportSection("Large deformation: nonlinear FE against the linear model", lines, summary))
    return out
