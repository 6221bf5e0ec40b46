"""``pmstiff sweep`` and ``pmstiff optimize`` (paper units on the command line: mm, deg, N, N·m).

Design files (``--designs``) are read by :mod:`pmstiff.io.designs`.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..errors import InputError
from ..explore import cluster
from ..explore.optimize import optimize
from ..explore.sweep import sweep
from ..io.designs import load_designs
from ..machines import gallery
from .args import WRENCH_HELP, add_progress, parse_wrench, show_progress


def parse_heights(text: str, positive: bool = True) -> np.ndarray:
    """``"450,600,750"`` or ``"450:750:50"`` (mm, both ends included) → heights in m.

    ``positive=False`` admits heights at or below 0 (a Delta hangs below its base).

    Raises:
        InputError: not numbers, a bad range, or a non-positive height (if ``positive``).
    """
    try:
        if ":" in text:
            a, b, s = (float(v) for v in text.split(":"))
            if not (np.isfinite([a, b, s]).all() and s > 0 and b >= a and (b - a) / s < 1e5):
                raise ValueError
            mm = a + s * np.arange(int(np.floor((b - a) / s + 1e-9)) + 1)
        else:
            mm = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise InputError(f"--z {text!r}: expected heights in mm as 'z1,z2,...' or 'start:stop:step'") from None
    if mm.size == 0 or not (np.isfinite(mm) & ((mm > 0) | (not positive))).all():
        raise InputError(f"--z {text!r}: expected {'positive' if positive else 'finite'} heights in mm")
    return np.round(mm, 9) / 1e3


def _cmd_sweep(args) -> int:
    evaluator = None
    if args.machine:
        from ..explore.gallery_sweep import gallery_evaluator  # deferred: pinocchio
        evaluator = gallery_evaluator(args.machine)
    designs = load_designs(args.designs, args.machine)
    out = Path(args.out)
    if out.suffix.lower() != ".nc":
        raise InputError(f"--out {str(out)!r}: expected a netCDF file name ending in .nc")
    if not out.parent.is_dir():
        raise InputError(f"--out {str(out)!r}: folder {str(out.parent)!r} does not exist")
    cluster.check_scheduler(args.scheduler)
    grid = {"step_deg": args.step, "limit_deg": args.limit}
    if evaluator is not None and evaluator.axis_unit == "m":                 # --step, --limit in mm
        grid = {"step_m": _mm("--step", args.step), "limit_m": _mm("--limit", args.limit)}
    heights = parse_heights(args.z, evaluator is None or evaluator.positive_heights)
    ds = sweep(designs, heights, parse_wrench(args.wrench), **grid, scheduler=args.scheduler,
               progress=show_progress(args), evaluator=evaluator)
    with atomic_path(out) as tmp:
        ds.to_netcdf(tmp)
    for i in range(ds.sizes["design"]):
        d = ds.isel(design=i)
        label = f" {str(d.name.values)!r}" if "name" in d.coords else ""
        print(f"design {i}{label} ({str(d.digest.values)}): kappa mean {float(d.kappa_mean):.5g}, "
              f"min {float(d.kappa_min):.5g}, max {float(d.kappa_max):.5g} J^-1; reachable "
              f"{100 * float(d.reachable_fraction):.1f}%, valid {100 * float(d.valid_fraction):.1f}%")
    a, b = list(ds.kappa.dims)[2:]
    print(f"wrote {out} ({ds.sizes['design']} designs × {ds.sizes['z']} heights × "
          f"{ds.sizes[a]} {a} × {ds.sizes[b]} {b})")
    return 0


def _mm(flag: str, value: float) -> float:
    if not (np.isfinite(value) and value > 0):
        raise InputError(f"{flag} {value:g} mm: expected a positive length in mm")
    return value / 1e3


def _cmd_optimize(args) -> int:
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {str(out)!r}: expected a folder, found a file")
    cluster.check_scheduler(args.scheduler)
    t0 = time.perf_counter()
    res = optimize(generations=args.generations, population=args.population, seed=args.seed,
                   step_deg=args.step, heights=parse_heights(args.z), scheduler=args.scheduler,
                   progress=show_progress(args), frequency=args.frequency)
    elapsed = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    paths = res.write(out)
    print(f"NSGA-II, seed {args.seed}: {res.evaluations} design evaluations in {elapsed:.1f} s; "
          f"{len(res.pareto)} Pareto designs")
    for line in res.summary():
        print(line)
    for p in paths:
        print(f"wrote {p}")
    return 0


def register(sub) -> None:
    """Add ``sweep`` and ``optimize`` to the ``pmstiff`` subcommands."""
    p = sub.add_parser("sweep", help="κ of many designs over heights and orientations, to netCDF")
    p.add_argument("--designs", required=True, metavar="FILE",
                   help="designs: .toml ([[design]] tables) or .csv (one row per design), SI units")
    p.add_argument("--machine", choices=[n for n in gallery.names() if n != "2upr-2pru"],
                   help="a gallery machine: the designs are its generator parameters, the grid its z and "
                   "two rotational task coordinates, or x and y for the Delta and the Tricept "
                   "(default: the 2UPR-2PRU's Design fields)")
    p.add_argument("--out", default="sweep.nc", metavar="FILE.nc", help="netCDF file to write")
    p.add_argument("--z", default="450:750:50", help="heights (mm): 'z1,z2,...' or 'start:stop:step' "
                   "(default 450:750:50; heights below 0 as --z=-1000,-900)")
    p.add_argument("--wrench", default="100,100,100,100,100,100", help=WRENCH_HELP + " (default: Table 4's)")
    p.add_argument("--step", type=float, default=1.0, help="grid step (deg, default 1; mm for an x, y grid)")
    p.add_argument("--limit", type=float, default=40.0,
                   help="grid half-range (deg, default 40; mm for an x, y grid)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="'local' (embedded Dask cluster) or tcp://host:port; default: this process")
    add_progress(p)
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("optimize", help="NSGA-II dimensional synthesis: Pareto front of κ, reach, mass")
    p.add_argument("--out", default="optimize", metavar="DIR", help="folder for pareto.png and pareto.csv")
    p.add_argument("--generations", type=int, default=8, help="NSGA-II generations (default 8)")
    p.add_argument("--population", type=int, default=16, help="population size (default 16)")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--step", type=float, default=10.0, help="orientation grid step (deg, default 10)")
    p.add_argument("--z", default="450:750:100", help="heights (mm, default 450:750:100)")
    p.add_argument("--frequency", action="store_true",
                   help="a fourth objective: maximise the lowest natural frequency over the workspace (Hz; the "
                   "2UPR-2PRU with assumed masses: steel links, a steel plate platform; actuators locked)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="'local' (embedded Dask cluster) or tcp://host:port; default: this process")
    add_progress(p)
    p.set_defaults(func=_cmd_optimize)
