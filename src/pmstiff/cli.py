"""The ``pmstiff`` command. Paper units on the command line (mm, degrees, N, N·m)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from . import __version__
from .machines.upr_pru.design import Design
from .errors import InputError, PmStiffError

WRENCH_HELP = "Fx,Fy,Fz,Mx,My,Mz at o, base axes (N and N·m)"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2
        self.exit(2, f"pmstiff: error: {message}\n")


def parse_wrench(text: str) -> np.ndarray:
    """``"Fx,Fy,Fz,Mx,My,Mz"`` (N, N·m) → array of 6 floats.

    Raises:
        InputError: not six comma-separated finite numbers.
    """
    parts = [p for p in text.replace(" ", "").split(",")]
    try:
        values = np.array([float(p) for p in parts])
    except ValueError:
        values = None
    if values is None or values.size != 6 or not np.isfinite(values).all():
        raise InputError(f"wrench {text!r}: expected six comma-separated numbers {WRENCH_HELP}")
    return values


def _design(args) -> Design:
    return Design.from_toml(args.design) if getattr(args, "design", None) else Design()


def _add_design(p) -> None:
    p.add_argument("--design", metavar="FILE.toml", help="design file (SI units); default: paper Table 1")


def _add_pose(p) -> None:
    p.add_argument("--z", type=float, required=True, help="height of o (mm)")
    p.add_argument("--beta", type=float, required=True, help="rotation β about y (deg)")
    p.add_argument("--gamma", type=float, required=True, help="rotation γ about u (deg)")


def _cmd_report(args) -> int:
    from . import report
    _, summary = report.build(args.out, _design(args))
    print("\n".join(summary))
    return 0


def _cmd_urdf(args) -> int:
    from .machines.upr_pru import urdf
    paths = urdf.write(_design(args), args.out)
    for p in paths:
        print(f"wrote {p}")
    return 0


def _cmd_deform(args) -> int:
    from .machines.upr_pru.stiffness import kappa_and_deformation, stiffness
    design = _design(args)
    w = parse_wrench(args.wrench)
    z, b, g = args.z / 1e3, np.radians(args.beta), np.radians(args.gamma)
    manip = design
    if args.method == "pinocchio":
        from .machines.upr_pru.model import Manipulator
        manip = Manipulator(design)
    kappa, D = kappa_and_deformation(manip, z, b, g, w, args.method)
    kappa, condition = float(kappa), float(np.linalg.cond(stiffness(manip, z, b, g, args.method)))
    paper = D * np.array([1e3, 1e3, 1e3, 1, 1, 1])
    if args.json:
        print(json.dumps({
            "design": design.name, "method": args.method,
            "pose": {"z_mm": args.z, "beta_deg": args.beta, "gamma_deg": args.gamma},
            "wrench": {"force_N": w[:3].tolist(), "moment_Nm": w[3:].tolist()},
            "deformation": {"translation_mm": paper[:3].tolist(), "rotation_rad": paper[3:].tolist()},
            "kappa_per_J": kappa, "condition_K_M": condition}, indent=2))
        return 0
    print(f"pose: z = {args.z:g} mm, beta = {args.beta:g} deg, gamma = {args.gamma:g} deg; "
          f"method: {args.method}")
    print(f"load: F = ({', '.join(f'{v:g}' for v in w[:3])}) N, M = ({', '.join(f'{v:g}' for v in w[3:])}) N·m")
    print("D_M:  dx = {:.6e} mm  dy = {:.6e} mm  dz = {:.6e} mm".format(*paper[:3]))
    print("      dtheta = {:.6e} rad  dphi = {:.6e} rad  dpsi = {:.6e} rad".format(*paper[3:]))
    print(f"kappa = {kappa:.6g} J^-1   (cond K_M = {condition:.3g})")
    return 0


def _cmd_map(args) -> int:
    from . import plots
    from .machines.upr_pru import workspace
    design = _design(args)
    w = parse_wrench(args.wrench)
    if args.method == "pinocchio":
        from .machines.upr_pru.model import Manipulator
        manip = Manipulator(design)
    else:
        manip = design
    out = Path(args.out)
    if not out.parent.is_dir():
        raise InputError(f"--out {str(out)!r}: folder {str(out.parent)!r} does not exist")
    grid = workspace.orientation_grid(manip, args.z / 1e3, w, args.step, args.limit, args.method,
                                      progress=not args.quiet)
    if not np.isfinite(grid.kappa).any():
        raise InputError(f"z = {args.z:g} mm: no pose of the grid is reachable")
    plots.kappa_map(grid, out)
    sb = ", ".join(f"{np.degrees(b):+.3f}" for b in grid.singular_beta
                   if abs(b) <= np.radians(args.limit) + np.radians(args.step))
    print(f"kappa at z = {args.z:g} mm over beta, gamma in [-{args.limit:g}, {args.limit:g}] deg "
          f"(step {args.step:g} deg, {args.method}): min {np.nanmin(grid.kappa):.5g}, "
          f"max {np.nanmax(grid.kappa):.5g}, mean {np.nanmean(grid.kappa):.5g} J^-1")
    print(f"out of reach: {int((~grid.reachable).sum())} of {grid.kappa.size} poses; "
          f"singular beta: {sb or 'none in range'} deg")
    print(f"wrote {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="pmstiff", description="Elastostatic stiffness of the 2UPR-2PRU "
                     "parallel manipulator. Command-line units: mm, degrees, N, N·m.")
    parser.add_argument("--version", action="version", version=f"pmstiff {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("report", help="reproduce the paper's checks into DIR/report.md")
    _add_design(p)
    p.add_argument("--out", default="out", metavar="DIR", help="output folder (default: out)")
    p.set_defaults(func=_cmd_report)

    p = sub.add_parser("urdf", help="write the URDF and its closure YAML")
    _add_design(p)
    p.add_argument("--out", default="urdf", metavar="DIR", help="output folder (default: urdf)")
    p.set_defaults(func=_cmd_urdf)

    p = sub.add_parser("deform", help="platform deformation D_M and stiffness index κ at a pose")
    _add_design(p)
    _add_pose(p)
    p.add_argument("--wrench", required=True, help=WRENCH_HELP)
    p.add_argument("--method", choices=("analytic", "pinocchio"), default="analytic")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_cmd_deform)

    p = sub.add_parser("map", help="heat map of κ over the orientation workspace at one height")
    _add_design(p)
    p.add_argument("--z", type=float, required=True, help="height of o (mm)")
    p.add_argument("--wrench", required=True, help=WRENCH_HELP)
    p.add_argument("--out", default="kappa_map.png", metavar="FILE.png", help="figure to write")
    p.add_argument("--step", type=float, default=1.0, help="grid step (deg, default 1)")
    p.add_argument("--limit", type=float, default=40.0, help="grid half-range (deg, default 40)")
    p.add_argument("--method", choices=("analytic", "pinocchio"), default="analytic")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_map)

    from . import validate, viewer
    validate.register(sub)
    viewer.register(sub)
    from . import cli_machine
    cli_machine.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (2 on bad input, one line on stderr)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except PmStiffError as exc:
        print(f"pmstiff: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pmstiff: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
