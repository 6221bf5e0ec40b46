"""``pmstiff identify --machine NAME|FILE.yaml --measurements data.csv --parameters ... --out fitted.yaml``.

The measurements file is in SI units (m, rad, N, N·m; docs/identify.md 2), as a data file of the
library; the command line's own numbers are in mm (``--noise``). Prints the estimates ± σ, what the
records cannot tell and the residual against the noise; ``--out`` writes the fitted YAML and its URDF
beside it, both whole or neither, and only after the fit succeeded; ``--figure`` draws measured against
predicted displacements per target, before and after the fit.
"""

from __future__ import annotations

import json

from ..errors import InputError
from ..identification import identify, read_records
from ..io import plots
from ..machines.gallery import resolve
from .args import positive_float


def parameter_list(text: str) -> list:
    """``"a,b+c"`` → ``["a", ["b", "c"]]``: commas separate parameters, ``+`` joins a group sharing one value."""
    items = [t.strip() for t in str(text).split(",")]
    if not all(items):
        raise InputError(f"--parameters {text!r}: expected names separated by commas (actuator:JOINT, "
                         "joint:JOINT:AXIS, member:NAME:E, ...; '+' joins names that share one value)")
    return [t if "+" not in t else [s.strip() for s in t.split("+")] for t in items]


def cmd_identify(args) -> int:
    if args.machine is None:
        raise InputError("pmstiff identify: expected --machine NAME|FILE.yaml (a gallery id or a description)")
    params = parameter_list(args.parameters)
    mech = resolve(args.machine)
    recs = read_records(mech, args.measurements)
    noise = None if args.noise is None else args.noise * 1e-3
    res = identify(mech, recs, params, noise=noise)
    written = res.write(args.out) if args.out else None
    if args.figure:
        T = recs.targets.shape[1]
        mm = lambda y: 1e3 * y[:, :3 * T].reshape(len(recs), T, 3)
        plots.measured_predicted(f"{mech.name}: target displacements, measured and predicted (base axes)",
                                 1e3 * recs.displacement, mm(res.prediction_start), mm(res.prediction), args.figure)
    if args.json:
        print(json.dumps({
            "machine": mech.name, "records": len(recs),
            "parameters": [{"name": n, "unit": u, "start": float(s), "estimate": float(e),
                            "sigma": None if sd == float("inf") else float(sd), "determined": bool(d)}
                           for n, u, s, e, sd, d in zip(res.parameters, res.units, res.start, res.estimate,
                                                        res.std_error, res.determined)],
            "undetermined": list(res.undetermined), "rms_mm": res.rms * 1e3,
            "noise_mm": None if noise is None else noise * 1e3, "adequate": res.adequate,
            "condition": res.condition if res.condition != float("inf") else None,
            "written": None if written is None else [str(p) for p in written]}, allow_nan=False))
        return 0
    print(f"{mech.name}: {len(recs)} records, {len(res.parameters)} parameters")
    print(res.table())
    print(f"residual RMS {res.rms * 1e3:.4g} mm" + ("" if noise is None else f" against the noise {args.noise:g} mm")
          + f"; condition number {res.condition:.3g}")
    if written:
        print(f"wrote {written[0]} and {written[1]}")
    if args.figure:
        print(f"wrote {args.figure}")
    return 0


def register(sub) -> None:
    """Add ``pmstiff identify``."""
    p = sub.add_parser("identify", help="fit elastic values of a machine to measured displacements")
    p.add_argument("--machine", metavar="NAME|FILE.yaml", help="a gallery machine id or a description")
    p.add_argument("--measurements", required=True, metavar="FILE.csv",
                   help="the records, SI units (docs/identify.md: record, pose, fx..mz, px..pz, dx..dz)")
    p.add_argument("--parameters", required=True, metavar="NAME,NAME+NAME,...",
                   help="the values to fit: actuator:JOINT, joint:JOINT:AXIS, joint:JOINT, member:NAME:E|G, "
                        "material:NAME:E|G; '+' joins names that share one value")
    p.add_argument("--noise", type=positive_float, metavar="MM",
                   help="the measurements' standard deviation (mm); default: estimated from the residual")
    p.add_argument("--out", metavar="FILE.yaml", help="write the fitted description (and FILE.urdf beside it)")
    p.add_argument("--figure", metavar="FILE.png",
                   help="measured against predicted displacements per target, before and after the fit")
    p.add_argument("--json", action="store_true", help="print JSON instead of the table")
    p.set_defaults(func=cmd_identify)
