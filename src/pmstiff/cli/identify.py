"""``pmstiff identify --machine NAME|FILE.yaml --measurements data.csv --parameters ... --out fitted.yaml`` and
``pmstiff plan-measurements --machine ... --candidates poses.csv --wrenches ... --parameters ... -n N``.

The measurements file is in SI units (m, rad, N, N·m; docs/identify.md 2), as a data file of the
library; the command line's own numbers are in mm (``--noise``). Prints the estimates ± σ, what the
records cannot tell and the residual against the noise; ``--out`` writes the fitted YAML and its URDF
beside it, both whole or neither, and only after the fit succeeded; ``--figure`` draws measured against
predicted displacements per target, before and after the fit.
"""

from __future__ import annotations

import csv
import json
import math
import warnings
from pathlib import Path

import numpy as np

from ..atomic import atomic_write
from ..errors import InputError, PmStiffWarning
from ..identification import design_experiment, identify, read_records
from ..identification.records import DISPLACEMENT, TARGET, WRENCH
from ..io import plots
from ..machines.gallery import resolve
from .args import parse_wrench, positive_float
from .document import IDENTIFY_SCHEMA
from .machine import task_in_cli_units, task_units


def parameter_list(text: str) -> list:
    """``"a,b+c"`` → ``["a", ["b", "c"]]``: commas separate parameters, ``+`` joins a group sharing one value."""
    items = [t.strip() for t in str(text).split(",")]
    if not all(items):
        raise InputError(f"--parameters {text!r}: expected names separated by commas (actuator:JOINT, "
                         "joint:JOINT:AXIS, member:NAME:E, ...; '+' joins names that share one value)")
    return [t if "+" not in t else [s.strip() for s in t.split("+")] for t in items]


def _elements(args) -> int | None:
    """``--elements N`` (springs per member of the nonlinear model), only with ``--nonlinear``; InputError else."""
    if args.elements is None:
        return None
    if not args.nonlinear:
        raise InputError(f"--elements {args.elements}: an option of --nonlinear (add --nonlinear)")
    n = int(args.elements) if args.elements.isdigit() else 0
    if not 1 <= n <= 64:
        raise InputError(f"--elements {args.elements}: expected a whole number from 1 to 64")
    return n


def cmd_identify(args) -> int:
    if args.machine is None:
        raise InputError("pmstiff identify: expected --machine NAME|FILE.yaml (a gallery id or a description)")
    params = parameter_list(args.parameters)
    mech = resolve(args.machine)
    recs = read_records(mech, args.measurements)
    noise = None if args.noise is None else _noise_m(args.noise)
    res = identify(mech, recs, params, noise=noise, nonlinear=args.nonlinear, elements=_elements(args))
    written = res.write(args.out) if args.out else None
    if args.figure:
        T = recs.targets.shape[1]
        mm = lambda y: 1e3 * y[:, :3 * T].reshape(len(recs), T, 3)
        plots.measured_predicted(f"{mech.name}: target displacements, measured and predicted (base axes)",
                                 1e3 * recs.displacement, mm(res.prediction_start), mm(res.prediction), args.figure)
    if args.json:
        print(json.dumps({
            "schema": IDENTIFY_SCHEMA, "machine": mech.name, "records": len(recs),
            "parameters": [{"name": n, "unit": u, "start": float(s), "estimate": float(e),
                            "sigma": None if sd == float("inf") else float(sd), "determined": bool(d)}
                           for n, u, s, e, sd, d in zip(res.parameters, res.units, res.start, res.estimate,
                                                        res.std_error, res.determined)],
            "undetermined": list(res.undetermined), "rms_mm": res.rms * 1e3, "model": res.model, "rounds": res.rounds,
            "noise_mm": None if noise is None else noise * 1e3, "adequate": res.adequate,
            "condition": res.condition if res.condition != float("inf") else None,
            "written": None if written is None else [str(p) for p in written]}, allow_nan=False))
        return 0
    print(f"{mech.name}: {len(recs)} records, {len(res.parameters)} parameters, {res.model} model"
          + (f" ({res.rounds} rounds)" if res.rounds else ""))
    print(res.table())
    print(f"residual RMS {res.rms * 1e3:.4g} mm" + ("" if noise is None else f" against the noise {args.noise:g} mm")
          + f"; condition number {res.condition:.3g}")
    if written:
        print(f"wrote {written[0]} and {written[1]}")
    if args.figure:
        print(f"wrote {args.figure}")
    return 0


#: A --noise under this (mm) is finer than any deflection measurement: a value in m, most likely.
FINE_NOISE_MM = 1e-4


def _noise_m(noise_mm: float) -> float:
    """--noise (mm) in m, with a PmStiffWarning when it looks like metres (under 0.1 µm)."""
    if noise_mm < FINE_NOISE_MM:
        warnings.warn(f"--noise {noise_mm:g} mm is under {FINE_NOISE_MM * 1e3:g} µm: --noise is in mm (a value in m?)",
                      PmStiffWarning, stacklevel=2)
    return noise_mm * 1e-3


def _points_mm(text: str) -> np.ndarray:
    """``"x,y,z;x,y,z"`` (mm) → ``(T, 3)`` m."""
    try:
        pts = np.array([[float(v) for v in p.split(",")] for p in str(text).split(";")]) * 1e-3
    except ValueError:
        pts = None
    if pts is None or pts.ndim != 2 or pts.shape[1] != 3 or not np.isfinite(pts).all():
        raise InputError(f"--targets {text!r}: expected points x,y,z in the platform frame (mm), separated by ';'")
    return pts


def read_poses(mech, path) -> dict:
    """A CSV of candidate poses: a header of the machine's task coordinates, SI values (m, rad)."""
    try:
        lines = [ln for ln in Path(path).read_text(encoding="utf-8").splitlines()
                 if ln.strip() and not ln.lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the candidates {str(path)!r} ({getattr(exc, 'strerror', None) or exc}); "
                         "expected a CSV text file") from None
    rows = list(csv.reader(lines))
    task = list(mech.task_coordinates) if mech.task is not None else []
    head = [h.strip() for h in rows[0]] if rows else []
    if sorted(head) != sorted(task) or len(rows) < 2:
        raise InputError(f"{path}: header {head}: expected the task coordinates {task} (SI: m, rad) and one pose "
                         "per line")
    out = {h: [] for h in head}
    for k, row in enumerate(rows[1:], start=2):
        try:
            vals = [float(v) for v in row]
        except ValueError:
            vals = []
        if len(vals) != len(head) or not all(map(math.isfinite, vals)):
            raise InputError(f"{path}: line {k}: got {row}; expected {len(head)} finite numbers (m, rad)")
        for h, v in zip(head, vals):
            out[h].append(v)
    return out


def cmd_plan(args) -> int:
    if args.machine is None:
        raise InputError("pmstiff plan-measurements: expected --machine NAME|FILE.yaml")
    params = parameter_list(args.parameters)
    wrenches = np.array([parse_wrench(w) for w in str(args.wrenches).split(";")])
    targets = _points_mm(args.targets)
    mech = resolve(args.machine)
    poses = read_poses(mech, args.candidates)
    plan = design_experiment(mech, poses, wrenches, params, args.n, targets=targets, noise=_noise_m(args.noise),
                             criterion=args.criterion)
    task = list(mech.task_coordinates)
    if args.out:
        lines = [",".join(["record"] + task + list(WRENCH) + list(TARGET) + list(DISPLACEMENT))]
        for i, q in enumerate(plan.records.q):
            values = mech.task_values(q)
            for t in plan.records.targets[i]:
                lines.append(",".join([str(i)] + [f"{float(values[c]):.15g}" for c in task]
                                      + [repr(float(v)) for v in (*plan.records.wrench[i], *t)] + ["", "", ""]))
        atomic_write(args.out, "\n".join(lines) + "\n")
    W = len(wrenches)
    print(f"{mech.name}: {args.n} of {len(poses[task[0]]) * W} candidate records ({args.criterion}-optimal, "
          f"noise {args.noise:g} mm)")
    print(f"  record  pose  wrench  pose {task_units(mech)}")
    for i, q in zip(plan.index, plan.records.q):
        at = ", ".join(f"{k} = {v:g}" for k, v in task_in_cli_units(mech.task_values(q)).items())
        print(f"  {i:>6}  {int(i) // W:>4}  {int(i) % W:>6}  {at}")
    print(f"{'parameter':<32} {'start':>12} {'expected sigma':>15}")
    for name, s, r in zip(plan.parameters, plan.start, plan.relative):
        print(f"{name:<32} {s:>12.5g} {('not det.' if not r < 1.0 else f'{r:.2%}'):>15}")   # identify's rule
    if args.out:
        print(f"wrote {args.out} (fill in dx, dy, dz in m, then pmstiff identify --measurements {args.out})")
    return 0


def register(sub) -> None:
    """Add ``pmstiff identify`` and ``pmstiff plan-measurements``."""
    p = sub.add_parser("plan-measurements", help="choose the records to measure (D-optimal) for an identification")
    p.add_argument("--machine", metavar="NAME|FILE.yaml", help="a gallery machine id or a description")
    p.add_argument("--candidates", required=True, metavar="FILE.csv",
                   help="candidate poses: a header of the task coordinates, SI values (m, rad)")
    p.add_argument("--wrenches", required=True, metavar="FX,..,MZ;...",
                   help="candidate loads at o, base axes (N, N·m), separated by ';'")
    p.add_argument("--parameters", required=True, metavar="NAME,NAME+NAME,...", help="as for pmstiff identify")
    p.add_argument("-n", type=int, required=True, help="how many records to choose")
    p.add_argument("--targets", default="0,0,0", metavar="X,Y,Z;...",
                   help="target points in the platform frame (mm), separated by ';' (default the origin)")
    p.add_argument("--noise", type=positive_float, default=0.01, metavar="MM", help="measurement σ (mm, default 0.01)")
    p.add_argument("--criterion", choices=("D", "O1", "O3"), default="D")
    p.add_argument("--out", metavar="FILE.csv", help="write the plan as a measurements CSV with dx, dy, dz empty")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("identify", help="fit elastic values of a machine to measured displacements")
    p.add_argument("--machine", metavar="NAME|FILE.yaml", help="a gallery machine id or a description")
    p.add_argument("--measurements", required=True, metavar="FILE.csv",
                   help="the records, SI units (docs/identify.md: record, pose, fx..mz, px..pz, dx..dz)")
    p.add_argument("--parameters", required=True, metavar="NAME,NAME+NAME,...",
                   help="the values to fit: actuator:JOINT, joint:JOINT:AXIS, joint:JOINT, member:NAME:E|G, "
                        "material:NAME:E|G; '+' joins names that share one value")
    p.add_argument("--noise", type=positive_float, metavar="MM",
                   help="the measurements' standard deviation (mm); default: estimated from the residual")
    p.add_argument("--nonlinear", action="store_true",
                   help="predict each record by the nonlinear equilibrium (loads in the nonlinear range; slower)")
    p.add_argument("--elements", metavar="N", help="with --nonlinear: springs per member (default: refined at the "
                   "described values, docs/loads.md 5)")
    p.add_argument("--out", metavar="FILE.yaml", help="write the fitted description (and FILE.urdf beside it)")
    p.add_argument("--figure", metavar="FILE.png",
                   help="measured against predicted displacements per target, before and after the fit")
    p.add_argument("--json", action="store_true", help="print JSON instead of the table")
    p.set_defaults(func=cmd_identify)
