"""The report's natural frequencies of the 2UPR–2PRU with assumed masses: the lowest modes at Table 2's
poses, a map of the lowest frequency over (β, γ) at z = 600 mm, and the FE check at one pose.

The masses are the 2UPR–2PRU generator's (docs/format.md 3.7): the four links steel bars of the
design's diameter, the platform a solid steel plate 2·l3 × 2·l1 × d/2, everything else massless;
actuators locked. The links weigh over 2 % of the moving mass, so ``Mechanism.modes`` carries their
mass along them (springs in a row, refined until the frequencies settle: docs/loads.md, section 7)
and has their own bending modes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import data, fea
from ..core.spatial.screws import describe_twist
from ..errors import PmStiffError
from ..io import plots
from ..machines import gallery
from ..machines.upr_pru import workspace
from ..machines.upr_pru.design import Design
from ..machines.upr_pru.task import task_of
from .section import ReportSection, masses

NAME = "2upr-2pru"
MAP_Z = 0.6               # m: the height of the frequency map (paper Fig. 8's)
MAP_STEP = 10.0           # deg: a coarse grid, 9 × 9 poses over ±40°
LIGHT = 0.10              # members lighter than this share of the moving mass: the engine should match the FE


def _poses() -> list[tuple[list[int], float, float, float]]:
    """Table 2's distinct poses: (cases, z (m), β, γ (rad))."""
    out: list = []
    for c in data.paper_tables()["table2_cases"]:
        pose = (c["z"] / 1e3, float(c["beta"]), float(c["gamma"]))
        same = next((p for p in out if np.allclose(p[1:], pose, atol=1e-12)), None)
        if same is None:
            out.append(([c["case"]], *pose))
        else:
            same[0].append(c["case"])
    return out


def first_member_mode(engine: np.ndarray, fe: np.ndarray) -> float | None:
    """The lowest FE frequency (Hz) that no engine mode accounts for: each engine frequency up to 1.1 ×
    the FE's highest takes its nearest FE frequency; the lowest one left is a member's own mode."""
    left = list(np.sort(fe))
    for f in np.sort(engine):
        if f > 1.1 * fe.max() or not left:
            break
        left.pop(int(np.argmin(np.abs(np.array(left) - f))))
    return float(min(left)) if left else None


def frequency_grid(step_deg: float = MAP_STEP, limit_deg: float = 40.0, z: float = MAP_Z) -> tuple:
    """(the :class:`~pmstiff.machines.upr_pru.workspace.OrientationGrid` at ``z`` for reach and singular
    lines, the lowest natural frequency ``(nb, ng)`` Hz on it, NaN where out of reach or singular)."""
    from ..explore.gallery_sweep import gallery_evaluator  # deferred: pinocchio
    w = np.array(data.paper_tables()["table4_kappa"]["wrench"], float)
    grid = workspace.orientation_grid(Design(), z, w, step_deg, limit_deg)
    ev = gallery_evaluator(NAME, frequency=True)
    *_, freq = ev.evaluate(gallery.params(NAME), np.array([z]), grid.beta, grid.gamma, w)
    return grid, freq[0]


def modes_section(out: str | Path, fe: bool = True) -> ReportSection:
    """The report section: assumed masses, the first six modes at Table 2's poses, the map of the
    lowest frequency at z = 600 mm (``out``/modes_z600.png) and, with ``fe`` and OpenSees, the FE
    frequencies at case 3 beside the engine's."""
    mech = gallery.build(NAME)
    d = Design()
    sec = ReportSection("Natural frequencies with assumed masses")
    rows, engine3, q3 = [], None, None
    for cases, z, b, g in _poses():
        q = mech.assemble(task=task_of(z, b, g))
        modes = mech.modes(q, 6)
        where = [describe_twist(s, mech.length_scale) for s in modes.shapes[:3]]
        rows.append(f"| {', '.join(map(str, cases))} | {1e3 * z:g} | {np.degrees(b):g} | {np.degrees(g):g} | "
                    + " | ".join(f"{f:.4g}" for f in modes.frequencies) + " | "
                    + "; ".join(f"{w['kind'][:5]}. {w['axis']}" for w in where) + " | "
                    + ", ".join(name or "platform" for name in modes.member[3:]) + " |")
        if 3 in cases:
            engine3, q3 = modes, q
    links, members = masses(mech, q3)
    plate = links.get("platform", 0.0)
    rho = mech.members[0].material.density
    total = sum(members.values()) + plate
    share = sum(members.values()) / total
    sec.lines += [
        f"Assumed masses (the 2UPR–2PRU generator, docs/format.md 3.7): the four links are steel bars "
        f"(ρ = {rho:g} kg/m³, d = {1e3 * d.d:g} mm) of {', '.join(f'{k} {v:.3g} kg' for k, v in members.items())} "
        f"at case 3 (the UPR links' length is their stroke), each carried along its length by "
        f"{engine3.elements} springs in a row (the default refinement: the six frequencies change by at most "
        f"{100 * engine3.error.max():.2g} % from {engine3.elements // 2} springs); the platform is a solid steel "
        f"plate {2e3 * d.l3:g} × {2e3 * d.l1:g} × {0.5e3 * d.d:g} mm of {plate:.4g} kg; joints, sliders and the "
        f"base carry no mass. Moving mass {total:.4g} kg, {100 * share:.0f} % of it in the links. Actuators "
        "locked; undamped natural frequencies.", "",
        "| case(s) | z (mm) | β (deg) | γ (deg) | f1 | f2 | f3 | f4 | f5 | f6 (Hz) | modes 1–3 move the platform | "
        "modes 4–6: the member that moves most |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|", *rows, "",
        "At β = γ = 0, modes 1–3 move the platform along y, x and about z (its constrained directions, held by "
        "the links' bending); modes 4–6 are the links' own bending modes (the link with the largest share of the "
        "mode's kinetic energy; `Modes.member`), and the platform's modes along z and about y and x (its task "
        "directions z, β, γ, held by the locked actuators through the links' axial stiffness) come near 1 kHz. "
        "transl./rotat.: the dominant part of the mode's platform twist at o (rotation × the machine's size), "
        "along the base axis given."]
    grid, freq = frequency_grid()
    path = plots.frequency_map(grid, freq, Path(out) / "modes_z600.png",
                               f"Lowest natural frequency at z = {1e3 * MAP_Z:g} mm (assumed masses)",
                               f"{MAP_STEP:g}° steps; actuators locked; steel links, steel plate platform; "
                               "linear colour scale")
    sec.files.append(path)
    ok = np.isfinite(freq)
    sec.lines += ["", f"The lowest natural frequency over β, γ ∈ [−40°, 40°] at z = {1e3 * MAP_Z:g} mm, a coarse "
                  f"grid in {MAP_STEP:g}° steps ({freq.size} poses): from {np.nanmin(freq):.4g} to "
                  f"{np.nanmax(freq):.4g} Hz over the {int(ok.sum())} valid poses; hatched: out of reach; "
                  "dashed: the singular lines.", "", f"![lowest natural frequency]({path.name})"]
    sec.summary.append(f"modes: f1 at case 3 {engine3.frequencies[0]:.4g} Hz; map at z = 600 mm {np.nanmin(freq):.4g}–"
                       f"{np.nanmax(freq):.4g} Hz")
    if fe:
        sec.lines += ["", _fe_line(mech, q3, engine3, share)]
    return sec


def _fe_line(mech, q, engine, share: float) -> str:
    """The FE check at case 3: the FE's frequencies beside the engine's ``engine`` (:class:`Modes`)."""
    try:
        fe = fea.modes(mech, q, 12)
    except ImportError as exc:
        return f"FE check skipped: OpenSees is not installed ({exc}; pip install 'pmstiff[fea]')."
    except PmStiffError as exc:                       # the report still builds; the line says why
        return f"FE check at case 3 not available: {exc}"
    f_fe, f_e = fe.frequencies, engine.frequencies
    gap = [f"{100 * (e / f_fe[k] - 1):+.1f} %" for k, e in enumerate(f_e[:3])]
    member = next((f for f, p in zip(f_fe, fe.platform_share) if p < 0.5), None)
    light = share <= LIGHT
    return (f"FE check at case 3 (`pmstiff.fea.modes`: the frame model, consistent beam mass, "
            f"{len(f_fe)} modes): {', '.join(f'{f:.4g}' for f in f_fe[:len(f_e) + 2])} Hz against the engine's "
            f"{', '.join(f'{f:.4g}' for f in f_e)} Hz (engine − FE: {', '.join(gap)}; at most "
            f"{100 * np.abs(f_e / f_fe[:len(f_e)] - 1).max():.2g} % over the six). "
            + ("The links are light (≤ 10 % of the moving mass)." if light else
               f"The links are not light ({100 * share:.0f} % of the moving mass): both models carry their mass "
               f"along them (the engine with {engine.elements} springs per link) and have their own modes")
            + (f"; the first member mode is at {member:.4g} Hz (FE; the platform has under half of its kinetic "
               "energy)." if member is not None and not light else "."))
