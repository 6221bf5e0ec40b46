"""The paper's idealisation error: what realistic joint and actuator compliances do to the 2UPR–2PRU.

The paper takes every joint and actuator as rigid. :mod:`pmstiff.machines.upr_pru.catalogue`
gives them catalogue-style stiffness (ball-screw drives, bearing pairs, U-joint crosses, linear
guides; assumed values in docs/compliance.md). This module adds them to the machine's own
description (its URDF and YAML, with ``elastic: {joints, actuators}``), loads it as a
:class:`pmstiff.Mechanism` and compares:

* D_M at the paper's Table 2 cases (from :func:`pmstiff.data.paper_tables`), rigid joints and
  actuators against actuators only, joints only and both;
* κ over the Fig. 8 map (z = 600 mm, its seven loads). The map uses the closed-form screw view
  (:mod:`pmstiff.machines.upr_pru.joint_compliance`, vectorised); the generic engine is run at sample
  poses of the map and the largest difference between the two is reported.
"""

from __future__ import annotations

import copy
import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from .. import data
from ..core.stiffness.conditioning import is_singular
from ..io.plots import agg_pyplot
from ..machines.upr_pru import joint_compliance as compliant
from ..machines.upr_pru.catalogue import (
    Compliances,
    actuator_stiffness,
    elastic_block,
    joint_stiffness,
    stroke_range_note,
)
from ..machines.upr_pru.kinematics import assemble
from ..machines.upr_pru.urdf import joint_limits
from .section import ReportSection, table

VARIANTS = ("ideal", "actuators", "joints", "both")
_LABEL = {"ideal": "paper (rigid joints and actuators)", "actuators": "compliant actuators",
          "joints": "compliant joints", "both": "both"}
_UNITS = ("mm", "mm", "mm", "rad", "rad", "rad")
_NAMES = ("δx", "δy", "δz", "δθ", "δφ", "δψ")


def compliant_mechanism(manip, pose, c: Compliances = Compliances(), joints: bool = True,
                        actuators: bool = True):
    """The machine's description with ``elastic: {joints, actuators}`` at ``pose`` = (z, β, γ).

    The actuator stiffness depends on the stroke, so the description is for one pose.

    Returns:
        (:class:`pmstiff.Mechanism`, q) with q the pose's configuration.
    """
    from ..core.mechanism import Mechanism  # deferred: pinocchio
    z, beta, gamma = pose
    asm = assemble(manip.design, z, beta, gamma)
    sidecar = copy.deepcopy(_sidecar(manip.closures_text))
    block = elastic_block(manip.design, asm.q, c, joints=joints, actuators=actuators,
                          pru_stroke=_stroke(manip))
    if block:
        sidecar["elastic"] = block
    text = yaml.dump(sidecar, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), sort_keys=False)
    mech = Mechanism.from_texts(manip.urdf_text, text, source="2upr2pru + realistic compliances")
    return mech, manip.configuration(z, beta, gamma)


@functools.lru_cache(maxsize=4)
def _sidecar(text: str) -> dict:
    return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def _cleaned(D: np.ndarray, length: float) -> np.ndarray:
    """D_M with round-off zeros set to 0: below 1e-9 of the largest term, rotations taken
    times ``length`` (m) to compare with translations (case 1 of Table 2 is pure δz)."""
    size = max(np.max(np.abs(D[:3])), length * np.max(np.abs(D[3:])))
    scaled = np.concatenate([np.abs(D[:3]), length * np.abs(D[3:])])
    return np.where(scaled < 1e-9 * size, 0.0, D)


def _stroke(manip) -> tuple[float, float]:
    return _pru_stroke(manip.design)


@functools.lru_cache(maxsize=8)
def _pru_stroke(design) -> tuple[float, float]:
    """The PRU sliders' range (m): the URDF's limits of ``pru3_p`` (the rail the screw spans)."""
    return joint_limits(design)["pru3_p"]


def _closed_form(manip, z, beta, gamma, variant: str, c: Compliances, stroke):
    joints = joint_stiffness(c) if variant in ("joints", "both") else None
    acts = None
    if variant in ("actuators", "both"):
        acts = actuator_stiffness(manip.design, assemble(manip.design, z, beta, gamma).q, c, stroke)
    return compliant.stiffness(manip.design, z, beta, gamma, joints, acts)


@dataclass(frozen=True)
class Table2Case:
    """D_M of one Table 2 case under each variant (m, rad), by the engine and the closed form.

    Attributes:
        case: Table 2 case number. pose: (z m, β rad, γ rad). wrench: (6,) N, N·m.
        engine: ``{variant: (6,)}`` D_M from the generic engine.
        closed_form: ``{variant: (6,)}`` D_M from the screw view.
    """

    case: int
    pose: tuple[float, float, float]
    wrench: np.ndarray
    engine: dict
    closed_form: dict


def table2(manip, c: Compliances = Compliances()) -> list[Table2Case]:
    """D_M at the paper's Table 2 cases under the four variants (engine and closed form)."""
    stroke = _stroke(manip)
    out = []
    for case in data.paper_tables()["table2_cases"]:
        pose = (case["z"] / 1e3, float(case["beta"]), float(case["gamma"]))
        w = np.asarray(case["wrench"], float)
        eng, cf = {}, {}
        for v in VARIANTS:
            mech, q = compliant_mechanism(manip, pose, c, joints=v in ("joints", "both"),
                                          actuators=v in ("actuators", "both"))
            eng[v] = np.asarray(mech.deformation(q, w), float).reshape(6)
            K = _closed_form(manip, *pose, v, c, stroke)
            cf[v] = np.linalg.solve(K, w)
        out.append(Table2Case(int(case["case"]), pose, w, eng, cf))
    return out


_KINDS = {"U crosses": ("_u1", "_u2"), "R bearings": ("_r",), "PRU linear guides": ("_p",)}


def joint_breakdown(manip, cases: list[Table2Case], c: Compliances = Compliances()) -> dict:
    """``{joint kind: {case: ‖δ‖ ratio}}``: one kind of joint compliant at a time (screw view)."""
    joints = joint_stiffness(c)
    out = {}
    for kind, ends in _KINDS.items():
        sub = {k: v for k, v in joints.items() if k.endswith(ends)}
        out[kind] = {}
        for t in cases:
            K = compliant.stiffness(manip.design, *t.pose, sub, None)
            D = np.linalg.solve(K, t.wrench)
            out[kind][t.case] = float(np.linalg.norm(D[:3]) / np.linalg.norm(t.engine["ideal"][:3]))
    return out


@dataclass(frozen=True)
class KappaMaps:
    """κ over β, γ at one height for the Fig. 8 loads.

    Attributes:
        z: height (m). beta_deg, gamma_deg: ``(nb,)``, ``(ng,)`` grid axes (deg).
        loads: ``{key: (6,)}`` the paper's Fig. 8 loads (N, N·m).
        kappa: ``{variant: {key: (nb, ng)}}`` (J⁻¹), NaN where out of reach or singular.
        engine_check: largest relative difference of K_M (norm) between the engine and the
            closed form at the sample poses, per variant.
        samples: the sample poses (z, β, γ) of that check.
    """

    z: float
    beta_deg: np.ndarray
    gamma_deg: np.ndarray
    loads: dict
    kappa: dict
    engine_check: dict
    samples: tuple


def kappa_maps(manip, c: Compliances = Compliances(), step_deg: float = 1.0,
               limit_deg: float = 40.0, samples: int = 6) -> KappaMaps:
    """κ over the Fig. 8 map for the four variants; the engine checked at ``samples`` poses."""
    f8 = data.paper_tables()["figure8_loads"]
    z = f8["z"] / 1e3
    loads = {k: np.asarray(f8[k], float) for k in "abcdefg"}
    n = int(round(2 * limit_deg / step_deg)) + 1
    bd = gd = np.linspace(-limit_deg, limit_deg, n)
    B, G = np.meshgrid(np.radians(bd), np.radians(gd), indexing="ij")
    asm = assemble(manip.design, z, B, G, on_unreachable="nan")
    ok = asm.reachable & (asm.margin > 0).all(-1)
    stroke = _stroke(manip)
    kappa = {}
    for v in VARIANTS:
        K = np.full(B.shape + (6, 6), np.nan)
        K[ok] = _closed_form(manip, z, B[ok], G[ok], v, c, stroke)
        valid = ok.copy()
        valid[ok] = ~is_singular(K[ok])
        kappa[v] = {}
        for key, w in loads.items():
            k = np.full(B.shape, np.nan)
            D = np.linalg.solve(K[valid], np.broadcast_to(w, (int(valid.sum()), 6))[..., None])[..., 0]
            k[valid] = 1.0 / (D @ w)
            kappa[v][key] = k
    # The engine at sample poses spread over the reachable map.
    rng = np.random.default_rng(8)
    idx = np.argwhere(ok)
    picks = idx[rng.choice(len(idx), size=min(samples, len(idx)), replace=False)]
    poses = tuple((z, float(B[i, j]), float(G[i, j])) for i, j in picks)
    check = {}
    for v in VARIANTS:
        worst = 0.0
        for pose in poses:
            mech, q = compliant_mechanism(manip, pose, c, joints=v in ("joints", "both"),
                                          actuators=v in ("actuators", "both"))
            Ke = np.asarray(mech.stiffness(q), float).reshape(6, 6)
            Kc = _closed_form(manip, *pose, v, c, stroke)
            worst = max(worst, float(np.linalg.norm(Ke - Kc) / np.linalg.norm(Kc)))
        check[v] = worst
    return KappaMaps(z, bd, gd, loads, kappa, check, poses)


def ratio_figure(maps: KappaMaps, path: str | Path, load: str = "g") -> Path:
    """κ(realistic)/κ(paper) over β, γ for one Fig. 8 load: three panels (actuators, joints, both)."""
    plt = agg_pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), sharey=True)
    step = maps.beta_deg[1] - maps.beta_deg[0]
    extent = (maps.beta_deg[0] - step / 2, maps.beta_deg[-1] + step / 2,
              maps.gamma_deg[0] - step / 2, maps.gamma_deg[-1] + step / 2)
    ratios = {v: maps.kappa[v][load] / maps.kappa["ideal"][load] for v in VARIANTS[1:]}
    finite = np.concatenate([r[np.isfinite(r)] for r in ratios.values()])
    lo, hi = float(finite.min()), float(finite.max())
    for ax, v in zip(axes, VARIANTS[1:]):
        ax.set_facecolor("0.85")
        im = ax.imshow(np.ma.masked_invalid(ratios[v]).T, origin="lower", extent=extent, aspect="auto",
                       cmap="magma", vmin=lo, vmax=hi, interpolation="nearest")
        ax.set_title(f"{_LABEL[v]}", fontsize=10)
        ax.set_xlabel("β (deg)")
    axes[0].set_ylabel("γ (deg)")
    cb = fig.colorbar(im, ax=axes, shrink=0.9)
    cb.set_label("κ / κ(paper)")
    w = maps.loads[load]
    # Centred over the three panels, not over the figure (the colour bar takes its right side).
    left, right = axes[0].get_position().x0, axes[-1].get_position().x1
    fig.suptitle(f"Idealisation error at z = {1e3 * maps.z:g} mm, Fig. 8{load} load W_M = "
                 f"[{', '.join(f'{x:g}' for x in w[:3])}] N, [{', '.join(f'{x:g}' for x in w[3:])}] N·m\n"
                 "(grey: out of reach or singular)", fontsize=10, x=(left + right) / 2, ha="center",
                 y=0.96, va="bottom")
    path = Path(path)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


@dataclass(frozen=True)
class IdealisationStudy:
    """The numbers of the idealisation section: the Table 2 cases (:func:`table2`), the κ maps
    (:func:`kappa_maps`) and which joints matter (:func:`joint_breakdown`)."""

    cases: list
    maps: KappaMaps
    parts: dict
    step_deg: float


def idealisation_study(manip=None, c: Compliances = Compliances(), step_deg: float = 1.0,
                       samples: int = 6) -> IdealisationStudy:
    """Compute what :func:`idealisation_section` shows (``manip``: the Table 1 machine by default)."""
    from ..machines.upr_pru.model import Manipulator  # deferred: pinocchio
    manip = Manipulator() if manip is None else manip
    cases = table2(manip, c)
    return IdealisationStudy(cases, kappa_maps(manip, c, step_deg=step_deg, samples=samples),
                             joint_breakdown(manip, cases, c), step_deg)


def _assumptions(manip, c: Compliances, cases) -> list[str]:
    rv, cr = c.revolute, c.cross
    agree = max(max(np.max(np.abs(t.engine[v] - t.closed_form[v]) / np.max(np.abs(t.closed_form[v])))
                    for v in VARIANTS) for t in cases)
    return [
        "The paper takes every joint and actuator as rigid. Here each gets catalogue-style stiffness; "
        "the values are assumed (typical sizes for this machine, docs/compliance.md):", "",
        f"- drives: {stroke_range_note(manip.design, c)}; nut {c.nut / 1e6:g} N/µm, support bearings "
        f"{c.support / 1e6:g} N/µm (catalogue formula, pmstiff.core.elasticity.actuators);",
        f"- R joints: bearing pair k_r = {rv.k_radial / 1e6:g} N/µm, k_a = {rv.k_axial / 1e6:g} N/µm each, "
        f"spacing {rv.spacing * 1e3:g} mm ({rv.arrangement});",
        f"- U joints: each revolute of the cross on k_r = {cr.k_radial / 1e6:g} N/µm, thrust "
        f"{cr.k_axial / 1e6:g} N/µm ({cr.arrangement}), span {cr.spacing * 1e3:g} mm;",
        f"- PRU linear guides: 4 carriages, {c.guide_normal / 1e6:g} N/µm normal, "
        f"{c.guide_lateral / 1e6:g} N/µm lateral, rails {c.guide_rail_gap * 1e3:g} mm and carriages "
        f"{c.guide_carriage_gap * 1e3:g} mm apart.", "",
        "Computed with the generic engine on the machine's description with `elastic: {joints, actuators}` "
        "added (pmstiff.Mechanism); the closed-form screw view (machines/upr_pru/joint_compliance.py) agrees to "
        f"{agree:.1e} (relative, largest over the Table 2 D_M).", ""]


def _deformation_tables(length: float, cases, parts: dict) -> list[str]:
    rows = []
    for t in cases:
        shown = {v: _cleaned(t.engine[v], length) for v in VARIANTS}
        for i in range(6):
            scale = 1e3 if i < 3 else 1.0
            ideal = shown["ideal"][i] * scale
            cells = [f"{ideal:.4g}"]
            for v in VARIANTS[1:]:
                val = shown[v][i] * scale
                cells += [f"{val:.4g}", "/" if ideal == 0 else f"{val / ideal:.3g}"]
            rows.append([t.case, f"{_NAMES[i]} ({_UNITS[i]})", *cells])
    lines = ["**D_M at the paper's Table 2 cases** (mm and rad; ratio to the paper's rigid-joint model):", ""]
    lines += table(("case", "component", "paper model", "compliant actuators", "ratio", "compliant joints", "ratio",
                    "both", "ratio"), rows)
    lines += ["", "A negative ratio: the component changes sign (it is small against the others)."]
    norms = []
    for t in cases:
        shown = {v: _cleaned(t.engine[v], length) for v in VARIANTS}
        nt = {v: 1e3 * np.linalg.norm(shown[v][:3]) for v in VARIANTS}
        nr = {v: np.linalg.norm(shown[v][3:]) for v in VARIANTS}
        norms.append([t.case, f"{nt['ideal']:.4g}", *(f"{nt[v] / nt['ideal']:.3g}" for v in VARIANTS[1:]),
                      f"{nr['ideal']:.4g}",
                      *("/" if nr["ideal"] == 0 else f"{nr[v] / nr['ideal']:.3g}" for v in VARIANTS[1:])])
    lines += ["", "Size of the deformation, ‖(δx, δy, δz)‖ (mm) and ‖(δθ, δφ, δψ)‖ (rad), and its ratio "
              "to the paper's model:", ""]
    lines += table(("case", "paper ‖δ‖ (mm)", "actuators", "joints", "both", "paper ‖δθ‖ (rad)", "actuators",
                    "joints", "both"), norms)
    lines += ["", "Which joints: ‖δ‖ ratio with one kind of joint compliant at a time (actuators rigid):", ""]
    lines += table(("case", *parts), [[t.case, *(f"{parts[k][t.case]:.3g}" for k in parts)] for t in cases])
    return lines


def _kappa_table(maps: KappaMaps, step_deg: float) -> tuple[list[str], dict]:
    rows, both = [], {}
    for key, w in maps.loads.items():
        ideal = maps.kappa["ideal"][key]
        cells = []
        for v in VARIANTS[1:]:
            r = maps.kappa[v][key] / ideal
            r = r[np.isfinite(r)]
            cells.append(f"{np.median(r):.3g} ({r.min():.3g}–{r.max():.3g})")
            if v == "both":
                both[key] = float(np.median(r))
        rows.append([key, f"[{', '.join(f'{x:g}' for x in w)}]", f"{np.nanmedian(ideal):.4g}", *cells])
    lines = ["", f"**κ over the Fig. 8 map** (z = {1e3 * maps.z:g} mm, β, γ ∈ [−40°, 40°] in "
             f"{step_deg:g}° steps, singular and unreachable poses left out): median and range of "
             "κ/κ(paper) per load.", ""]
    lines += table(("load", "W_M (N, N·m)", "κ(paper) median (J⁻¹)", "actuators", "joints", "both"), rows)
    lines += ["", f"The engine's K_M at {len(maps.samples)} sample poses of the map against the closed "
              "form: largest relative difference " + ", ".join(f"{v} {maps.engine_check[v]:.1e}"
                                                               for v in VARIANTS) + "."]
    return lines, both


def idealisation_section(out_dir, manip=None, c: Compliances = Compliances(), step_deg: float = 1.0,
                         samples: int = 6):
    """The report section "The paper's idealisation error" (numbers and one figure).

    Args:
        out_dir: where the figure is written.
        manip: the Table 1 :class:`~pmstiff.machines.upr_pru.model.Manipulator` (default).
        c: the assumed compliances. step_deg: map grid step (deg).
        samples: poses of the map where the engine is run against the closed form.

    Returns:
        :class:`pmstiff.io.markdown.ReportSection`.
    """
    from ..machines.upr_pru.model import Manipulator  # deferred: pinocchio
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    manip = Manipulator() if manip is None else manip
    study = idealisation_study(manip, c, step_deg, samples)
    sec = ReportSection("The paper's idealisation error: joint and actuator compliances")
    fig = ratio_figure(study.maps, out / "idealisation_kappa_ratio.png")
    sec.files.append(fig)
    sec.lines += _assumptions(manip, c, study.cases)
    sec.lines += _deformation_tables(manip.design.l, study.cases, study.parts)
    kappa, both = _kappa_table(study.maps, step_deg)
    sec.lines += kappa + ["", f"![κ ratio]({fig.name})", ""]
    case1 = study.cases[0]
    dz = case1.engine["both"][2] / case1.engine["ideal"][2]
    sec.summary.append(f"Idealisation error: Table 2 case 1 δz x{dz:.3g} with realistic joints and "
                       f"drives; Fig. 8g median κ ratio {both['g']:.3g}")
    return sec
