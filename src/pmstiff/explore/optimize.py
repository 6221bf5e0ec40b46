"""Dimensional synthesis of the 2UPR–2PRU: NSGA-II (pymoo) on three objectives, through sweeps.

Variables: l1, l2, l3, l4, l, d within :class:`Bounds` (m). Objectives, over the paper's
workspace (heights z in 450–750 mm, |β|, |γ| ≤ 40°):

- maximise the worst-case κ: the smallest κ over the valid poses and the paper's loads
  (Fig. 8 a–g and Table 2, read from :func:`pmstiff.data.paper_tables`); each load is
  scaled to |W_M|₂ = 100 (the paper's 100 N / 100 N·m scale), since κ falls as 1/|W_M|²
  and Table 2 case 4 would otherwise dwarf the rest. J⁻¹.
- maximise the reachable fraction of the workspace grid (every limb reaches).
- minimise the limb mass ρ·(πd²/4)·(2·q + 2·l), steel ρ = 7850 kg/m³, with q the UPR
  link length at the top of the workspace, upright: q = √((l2 − l1)² + z_max²).
- optionally (``frequency=True``, ``pmstiff optimize --frequency``) maximise the lowest natural
  frequency over the valid poses (Hz): :meth:`pmstiff.Mechanism.modes` of the design's 2UPR–2PRU with
  the generator's assumed masses (steel links, a steel plate platform; docs/format.md 3.7), actuators
  locked, through :func:`~pmstiff.explore.gallery_sweep.gallery_evaluator`.

Every generation is one :func:`~pmstiff.explore.sweep.sweep` per load over the whole
population (the designs axis), so it runs on any scheduler, Dask included.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..atomic import atomic_path
from ..checks import flag
from ..data import paper_tables
from ..errors import InputError, PmStiffError
from ..io.plots import agg_pyplot
from ..machines.upr_pru.design import Design
from .cluster import check_scheduler, client
from .sweep import sweep

STEEL_DENSITY = 7850.0          # kg/m³
VARIABLES = ("l1", "l2", "l3", "l4", "l", "d")
#: The paper's workspace: heights (m) and orientation half-range (deg).
WORKSPACE_Z = (0.450, 0.750)
WORKSPACE_LIMIT_DEG = 40.0


@dataclass(frozen=True)
class Bounds:
    """Lower and upper bounds of l1, l2, l3, l4, l, d (m); Table 1 lies inside."""

    lower: tuple = (0.15, 0.30, 0.12, 0.22, 0.55, 0.03)
    upper: tuple = (0.35, 0.50, 0.28, 0.42, 0.80, 0.07)


def paper_loads() -> np.ndarray:
    """The distinct load directions of Fig. 8 (a–g) and Table 2, each scaled to |W|₂ = 100, ``(n, 6)``."""
    t = paper_tables()
    loads = [t["figure8_loads"][k] for k in "abcdefg"] + [c["wrench"] for c in t["table2_cases"]]
    unit = [np.asarray(w, float) / np.linalg.norm(w) for w in loads]
    out: list[np.ndarray] = []
    for u in unit:
        if not any(np.allclose(u, v, rtol=0, atol=1e-12) for v in out):
            out.append(u)
    return 100.0 * np.array(out)


def limb_mass(design) -> float:
    """ρ·A·(2·q + 2·l) (kg), q = √((l2 − l1)² + z_max²): the limbs at the top of the workspace."""
    q = np.hypot(design.l2 - design.l1, WORKSPACE_Z[1])
    return float(STEEL_DENSITY * design.area * (2 * q + 2 * design.l))


def lowest_frequency(designs, heights, step_deg: float = 10.0, scheduler=None) -> np.ndarray:
    """The lowest natural frequency (Hz) over the valid poses of each design's workspace grid ``(n,)``
    (heights × |β|, |γ| ≤ 40° in ``step_deg``): the 2UPR–2PRU with the generator's assumed masses,
    actuators locked. 0 for a design with no valid pose or that the generator cannot build."""
    from .gallery_sweep import gallery_evaluator  # deferred: pinocchio
    ev = gallery_evaluator("2upr-2pru", frequency=True)
    out = np.zeros(len(designs))
    for i, d in enumerate(designs):
        try:
            ds = sweep([d], heights, paper_loads()[0], step_deg, WORKSPACE_LIMIT_DEG, scheduler=scheduler, evaluator=ev)
        except PmStiffError:
            continue
        out[i] = np.nan_to_num(float(ds.frequency_min[0]), nan=0.0)
    return out


def objectives(designs, heights, step_deg: float = 10.0, scheduler=None, loads=None,
               frequency: bool = False) -> np.ndarray:
    """(worst-case κ J⁻¹, reachable fraction, limb mass kg[, lowest frequency Hz]) per design,
    ``(n, 3)``, or ``(n, 4)`` with ``frequency`` (:func:`lowest_frequency`).

    Worst-case κ is 0 for a design with no valid pose.
    """
    loads = paper_loads() if loads is None else np.atleast_2d(loads)
    worst = np.full(len(designs), np.inf)
    reach = None
    for w in loads:
        ds = sweep(designs, heights, w, step_deg, WORKSPACE_LIMIT_DEG, scheduler=scheduler)
        kmin = np.nan_to_num(ds.kappa_min.values, nan=0.0)
        worst = np.minimum(worst, kmin)
        reach = ds.reachable_fraction.values
    cols = [worst, reach, [limb_mass(d) for d in designs]]
    if frequency:
        cols.append(lowest_frequency(designs, heights, step_deg, scheduler))
    return np.column_stack(cols)


def _designs(X: np.ndarray) -> list:
    base = Design()
    return [base.replace(name=f"candidate {i}", **dict(zip(VARIABLES, map(float, x)))) for i, x in enumerate(X)]


@dataclass(frozen=True)
class OptimizationResult:
    """The Pareto set of a run and Table 1 on the same objectives.

    Attributes:
        X: ``(n, 6)`` Pareto designs' l1, l2, l3, l4, l, d (m).
        F: ``(n, 3)`` their worst-case κ (J⁻¹), reachable fraction, limb mass (kg); ``(n, 4)`` with
            the lowest natural frequency (Hz) when ``frequency``.
        table1: ``(3,)`` or ``(4,)`` the paper's Table 1 design on the same objectives.
        evaluations: design evaluations. seconds: wall time. seed, generations, population,
        step_deg, heights (m): the settings.
    """

    X: np.ndarray
    F: np.ndarray
    table1: np.ndarray
    evaluations: int
    seconds: float
    seed: int
    generations: int
    population: int
    step_deg: float
    heights: np.ndarray
    bounds: Bounds = field(default_factory=Bounds)
    frequency: bool = False

    @property
    def pareto(self) -> list:
        """The Pareto designs as ``Design`` objects."""
        return _designs(self.X)

    def summary(self) -> list[str]:
        """Lines: Table 1 and the Pareto designs that dominate it (paper units)."""
        t = self.table1
        hz = lambda f: f", lowest frequency {f[3]:.4g} Hz" if self.frequency else ""
        lines = [f"Table 1 design: worst-case kappa {t[0]:.4g} J^-1, reachable {100 * t[1]:.1f}%, "
                 f"limb mass {t[2]:.2f} kg" + hz(t)]
        dom = [i for i in range(len(self.F)) if _dominates(self.F[i], t)]
        lines.append(f"{len(dom)} of {len(self.F)} Pareto designs dominate Table 1")
        best = int(np.argmax(self.F[:, 0]))
        x = 1e3 * self.X[best]
        lines.append("stiffest Pareto design: " + ", ".join(f"{n} = {v:.1f} mm" for n, v in zip(VARIABLES, x))
                     + f": kappa {self.F[best, 0]:.4g} J^-1, reachable {100 * self.F[best, 1]:.1f}%, "
                     f"mass {self.F[best, 2]:.2f} kg" + hz(self.F[best]))
        if self.frequency:
            top = int(np.argmax(self.F[:, 3]))
            lines.append("highest-frequency Pareto design: " + ", ".join(
                f"{n} = {v:.1f} mm" for n, v in zip(VARIABLES, 1e3 * self.X[top])) + f": {self.F[top, 3]:.4g} Hz")
        return lines

    def write(self, out_dir: str | Path) -> list[Path]:
        """``pareto.png`` (worst-case κ against mass, colour: reachable fraction, Table 1
        starred) and ``pareto.csv`` (mm, J⁻¹, kg) in ``out_dir``; returns the paths."""
        if not isinstance(out_dir, (str, Path)) or not str(out_dir):
            raise InputError(f"write({out_dir!r:.60}): expected a folder for pareto.png and pareto.csv")
        out_dir = Path(out_dir)
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"cannot write in {str(out_dir)!r} ({exc.strerror or exc}); expected a folder that "
                             "can be made or written") from None
        png, table = out_dir / "pareto.png", out_dir / "pareto.csv"
        with atomic_path(png) as tmp:
            _plot(self, tmp)

        def csv(p: Path) -> None:
            rows = np.column_stack([1e3 * self.X, self.F])
            header = ",".join([f"{n}_mm" for n in VARIABLES] + ["worst_kappa_per_J", "reachable_fraction",
                                                              "limb_mass_kg"]
                              + (["lowest_frequency_Hz"] if self.frequency else []))
            np.savetxt(p, rows, delimiter=",", header=header, comments="", fmt="%.10g")
        with atomic_path(table) as tmp:
            csv(tmp)
        return [png, table]


_SENSE = np.array([1.0, 1.0, -1.0, 1.0])       # κ, reach, frequency up; mass down


def _dominates(a, b) -> bool:
    """a dominates b: κ and reach (and frequency) at least, mass at most, one strictly."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = _SENSE[:len(a)] * (a - b)
    return bool((d >= 0).all() and (d > 0).any())


def _plot(res: OptimizationResult, path: Path) -> None:
    plt = agg_pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 4.4))
    sc = ax.scatter(res.F[:, 2], res.F[:, 0], c=100 * res.F[:, 1], cmap="viridis", s=28,
                    vmin=0, vmax=100, label="Pareto designs (NSGA-II)")
    ax.scatter([res.table1[2]], [res.table1[0]], marker="*", s=220, color="red", edgecolor="k",
               zorder=3, label=f"paper Table 1 (reach {100 * res.table1[1]:.0f}%)")
    fig.colorbar(sc, ax=ax).set_label("reachable fraction of the workspace (%)")
    ax.set_xlabel("limb mass (kg)")
    ax.set_ylabel("worst-case κ over the workspace and loads (J⁻¹)")
    zmm = 1e3 * np.asarray(res.heights)
    ax.set_title(f"Pareto front: z {zmm.min():g}–{zmm.max():g} mm, |β|, |γ| ≤ 40° (step {res.step_deg:g}°)\n"
                 f"seed {res.seed}, {res.generations} generations × {res.population}, "
                 f"{res.evaluations} evaluations", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)


def optimize(generations: int = 8, population: int = 16, seed: int = 1, step_deg: float = 10.0,
             heights=None, bounds: Bounds = Bounds(), scheduler=None,
             progress: bool = False, frequency: bool = False) -> OptimizationResult:
    """NSGA-II over l1…l4, l, d (see the module docstring); reproducible from ``seed``.

    Args:
        heights: heights of o (m); default 450, 550, 650, 750 mm.
        step_deg: orientation grid step (deg) over |β|, |γ| ≤ 40°.
        scheduler: None, ``"local"`` or ``"tcp://host:port"`` (see :func:`.sweep.sweep`).
        frequency: a fourth objective, maximise the lowest natural frequency (:func:`lowest_frequency`).

    Raises:
        InputError: bad counts, seed, bounds or scheduler; ``progress`` or ``frequency`` not True or False.
        ImportError: pymoo is missing (``pip install 'pmstiff[explore]'``).
    """
    for name, v, lo in (("generations", generations, 1), ("population", population, 4)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise InputError(f"{name} = {v!r}: expected an integer ≥ {lo}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**32:
        raise InputError(f"seed = {seed!r}: expected an integer in [0, 2**32)")
    progress, frequency = flag(progress, "progress"), flag(frequency, "frequency")
    try:
        lo, hi = np.asarray(bounds.lower, float), np.asarray(bounds.upper, float)
    except (AttributeError, TypeError, ValueError):
        lo = hi = np.zeros(0)
    if lo.shape != (6,) or hi.shape != (6,) or not (np.isfinite(lo).all() and np.isfinite(hi).all()
                                                    and (0 < lo).all() and (lo < hi).all()):
        raise InputError(f"bounds {bounds!r:.120}: expected Bounds(lower, upper), six finite 0 < lower < upper (m)")
    check_scheduler(scheduler)
    try:
        heights = np.linspace(*WORKSPACE_Z, 4) if heights is None else np.atleast_1d(np.asarray(heights, float))
    except (TypeError, ValueError):
        raise InputError(f"heights = {heights!r:.60}: expected positive heights (m)") from None
    if not (heights.size and (heights > 0).all() and np.isfinite(heights).all()):
        raise InputError(f"heights = {heights!r}: expected positive heights (m)")
    try:
        from pymoo.algorithms.moo.nsga2 import NSGA2  # deferred: pymoo (extra)
        from pymoo.core.problem import Problem  # deferred: pymoo (extra)
        from pymoo.optimize import minimize  # deferred: pymoo (extra)
    except ImportError as exc:  # pragma: no cover - the explore extra is installed in CI
        raise ImportError("optimisation needs pymoo: pip install 'pmstiff[explore]'") from exc

    t0 = time.perf_counter()
    loads = paper_loads()
    n_obj = 4 if frequency else 3
    sense = -_SENSE[:n_obj]                                      # pymoo minimises

    def run(address):
        class Synthesis(Problem):
            def __init__(self):
                super().__init__(n_var=6, n_obj=n_obj, xl=lo, xu=hi)

            def _evaluate(self, X, out, *args, **kwargs):
                out["F"] = objectives(_designs(X), heights, step_deg, address, loads, frequency) * sense

        bar = None
        extra = {}
        if progress:
            bar = tqdm(total=generations, desc="NSGA-II", unit="generation")
            extra["callback"] = lambda algorithm: bar.update()
        try:
            res = minimize(Synthesis(), NSGA2(pop_size=int(population)), ("n_gen", int(generations)),
                           seed=int(seed), verbose=False, **extra)
        finally:
            if bar is not None:
                bar.close()
        t1 = objectives([Design()], heights, step_deg, address, loads, frequency)[0]
        return res, t1

    if scheduler == "local":                       # one embedded cluster for the whole run
        with client("local") as c:
            res, t1 = run(c.scheduler.address)
    else:
        res, t1 = run(scheduler)
    X = np.atleast_2d(res.X)
    F = np.atleast_2d(res.F) * sense
    order = np.argsort(F[:, 2], kind="stable")
    return OptimizationResult(X=X[order], F=F[order], table1=t1, evaluations=int(res.algorithm.evaluator.n_eval),
                              seconds=time.perf_counter() - t0, seed=int(seed), generations=int(generations),
                              population=int(population), step_deg=float(step_deg), heights=heights,
                              bounds=bounds, frequency=bool(frequency))
