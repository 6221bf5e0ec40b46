"""The report's "Design exploration" section: a small NSGA-II run of :func:`pmstiff.explore.optimize`
(seconds), its Pareto figure and what it found."""

from __future__ import annotations

from pathlib import Path

from ..explore.optimize import VARIABLES, optimize
from ..io.markdown import ReportSection


def exploration_section(out_dir: str | Path, generations: int = 4, population: int = 12, seed: int = 1,
                        step_deg: float = 20.0, heights=(0.45, 0.60, 0.75), scheduler=None) -> ReportSection:
    """Run a small optimisation and return the "Design exploration" section; its figure ``pareto.png``
    (and ``pareto.csv``) is written into ``out_dir``.

    Raises:
        ImportError: the ``explore`` extra (pymoo) is not installed.
    """
    res = optimize(generations, population, seed, step_deg, heights, scheduler=scheduler)
    paths = res.write(out_dir)
    zmm = ", ".join(f"{1e3 * z:g}" for z in res.heights)
    found = list(res.summary())
    lines = [
        "NSGA-II dimensional synthesis of l1, l2, l3, l4, l and d (bounds in mm: "
        + ", ".join(f"{n} {1e3 * a:g}–{1e3 * b:g}" for n, a, b in zip(VARIABLES, res.bounds.lower, res.bounds.upper))
        + f"), objectives over z = {zmm} mm and |β|, |γ| ≤ 40° in {step_deg:g}° steps: maximise the worst-case κ "
        "over the poses and the paper's loads (Fig. 8 a–g, Table 2, each scaled to |W_M| = 100), maximise the "
        "reachable fraction, minimise the limb mass (steel).",
        f"Seed {res.seed}, {res.generations} generations of {res.population}: {res.evaluations} design "
        f"evaluations in {res.seconds:.1f} s. A coarse grid, so the numbers rank designs rather than "
        "certify them; `pmstiff optimize --step 1` runs the full grid.",
        "",
        *[f"- {line}" for line in found],
        "",
        f"![Pareto front]({Path(paths[0]).name})",
    ]
    return ReportSection("Design exploration", lines, [f"design exploration: {'; '.join(found)}"],
                         [Path(f) for f in paths])
