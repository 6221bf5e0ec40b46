"""The ``pmstiff`` command. Paper units on the command line (mm, degrees, N, N·m).

Errors print one line ``pmstiff: error: ...`` in the command line's units and exit
with status 2; warnings of the library (:class:`~pmstiff.errors.PmStiffWarning`)
print one ``pmstiff: warning: ...`` line each after a successful run; after a failed one, the first
of them joins the error's line (a unit slip that led to the error stays in sight). Nothing else
reaches stderr: numpy's floating-point warnings are handled where they arise, and
OpenSees's farewell line at interpreter exit is discarded.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import sys
import warnings
from pathlib import Path

import numpy as np

from .. import __version__, units
from ..atomic import atomic_write
from ..core.description.sidecar import digest
from ..errors import InputError, PmStiffError, PmStiffWarning
from ..fea.opensees import quiet_exit
from ..io import mapfile, outputs
from ..machines.upr_pru import urdf, workspace
from ..machines.upr_pru.design import Design
from ..machines.upr_pru.kinematics import check_pose_arrays, warn_outside_z_range
from ..machines.upr_pru.stiffness import as_manipulator, evaluate
from ..machines.upr_pru.task import task_of
from ..report import paper as report
from ..units import TO_PAPER
from . import args as cli_args
from . import explore, identify, loads, machine, modes, toolpath, validate, view
from .args import (
    WRENCH_HELP,
    WarningLines,
    add_design,
    add_pose,
    add_progress,
    deg_to_rad,
    finite_float,
    mm_to_m,
    parse_wrench,
    positive_float,
    show_progress,
)
from .document import deform_document, deformation_lines, kappa_line, matrix_lines
from .machine import add_machine_argument, cmd_deform, cmd_urdf
from .task_map import cmd_map

__all__ = ["main", "build_parser", "parse_wrench"]



class _ArgumentError(Exception):
    """argparse refused the command line (its message, one line)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (main catches it)
        raise _ArgumentError(message)


def _design(args) -> Design:
    return Design() if getattr(args, "design", None) is None else Design.from_toml(args.design)


def _finite(payload, what: str) -> None:
    """Refuse to print a non-finite number (the library should have raised already)."""
    values = np.asarray(payload, float)
    if not np.isfinite(values).all():
        raise InputError(f"the {what} at this pose is not a finite number: expected a pose "
                         "and load with a representable result")


def _cmd_report(args) -> int:
    _, summary = report.build(args.out, _design(args))
    print("\n".join(summary))
    return 0


def _cmd_urdf(args) -> int:
    if args.machine:
        return cmd_urdf(args)
    design = _design(args)
    texts = urdf.generate(design)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / urdf.URDF_NAME, out / urdf.CLOSURES_NAME]
    for path, text in zip(paths, texts):
        atomic_write(path, text)
    for p in paths:
        print(f"wrote {p}")
    return 0


def _require_pose(args) -> None:
    """The 2UPR–2PRU pose options, required unless ``--machine`` names another machine."""
    missing = [f"--{n}" for n in ("z", "beta", "gamma") if getattr(args, n, 0.0) is None]
    if missing:
        raise InputError(f"{', '.join(missing)}: required for the paper's 2UPR-2PRU (mm, deg); "
                         "another machine takes --machine NAME|FILE.yaml --task ...")
    if getattr(args, "task", None) is not None:
        raise InputError("--task goes with --machine; the 2UPR-2PRU takes --z, --beta, --gamma")


def _cmd_deform(args) -> int:
    if args.machine:
        return cmd_deform(args)
    if args.tool is not None:
        raise InputError("--tool goes with --machine (the paper's 2UPR-2PRU answers at o)")
    _require_pose(args)
    gravity, nonlinear = loads.options(args)
    design = _design(args)
    w = loads.wrench_of(args.wrench, gravity)                   # κ needs a load, the weight alone not
    z, b, g = mm_to_m(args.z), deg_to_rad(args.beta), deg_to_rad(args.gamma)
    res = evaluate(design, z, b, g, args.method or "analytic")       # raises at unreachable or singular poses
    K = res.K_M
    D = np.linalg.solve(K, w)                           # D_M = K_M⁻¹·W_M, κ (paper Eq. 22)
    kappa = 1.0 / float(w @ D) if w.any() else None
    C = np.linalg.inv(K)
    C = (C + C.T) / 2
    # CLI units: D_M in mm and rad, so K_M maps (mm, rad) to (N, N·m) and C_M back.
    K_cli, C_cli = K / TO_PAPER[None, :], C * TO_PAPER[:, None]
    condition, paper = float(res.condition), D * TO_PAPER
    extra, nl = {}, None
    if loads.active(args):      # the weight and the nonlinear statics: through the generic mechanism
        mech = as_manipulator(design).mechanism         # the design's cached Manipulator (pinocchio)
        q = mech.assemble(task=task_of(z, b, g))
        paper = loads.linear_cli(mech, q, w, gravity)
        if gravity is not None:
            extra["gravity_m_s2"] = [float(v) for v in gravity]
        if nonlinear is not None:
            nl = extra["nonlinear"] = loads.nonlinear_document(mech, q, w, gravity, *nonlinear, paper)
    _finite([condition, *paper, *K_cli.ravel(), *C_cli.ravel()] + ([] if kappa is None else [kappa]),
            "deformation or stiffness")
    if args.json:
        files = {"name": design.name, "digest": digest(*urdf.generate(design)),
                 "urdf": urdf.URDF_NAME, "yaml": urdf.CLOSURES_NAME}             # as `pmstiff urdf` writes them
        print(json.dumps(deform_document(
            "2upr-2pru", files, {"name": design.name, "digest": design.digest()}, args.method or "analytic",
            {"z_mm": args.z, "beta_deg": args.beta, "gamma_deg": args.gamma}, w, paper, kappa, condition,
            K_cli, C_cli, extra), indent=2, allow_nan=False))
        return 0
    print(f"design: {design.name} ({design.digest()})")
    print(f"pose: z = {args.z:g} mm, beta = {args.beta:g} deg, gamma = {args.gamma:g} deg; "
          f"method: {args.method or 'analytic'}")
    print("\n".join(deformation_lines(w, paper)))
    for line in loads.lines(gravity, paper, nl):
        print(line)
    print(kappa_line(kappa, condition))
    print("\n".join(matrix_lines("K_M", K_cli) + matrix_lines("C_M", C_cli)))
    return 0


def _cmd_map(args) -> int:
    if args.machine:
        return cmd_map(args)
    _require_pose(args)
    if args.axes is not None:
        raise InputError("--axes goes with --machine; the 2UPR-2PRU map is over beta and gamma")
    design = _design(args)
    w = parse_wrench(args.wrench)
    z = mm_to_m(args.z)
    check_pose_arrays(z, 0.0, 0.0)
    warn_outside_z_range(design, z)
    out = Path(args.out)
    grid = workspace.orientation_grid(design, z, w, args.step, args.limit, args.method or "analytic",
                                      progress=show_progress(args))
    if not np.isfinite(grid.kappa).any():
        raise InputError(f"z = {args.z:g} mm: no pose of the grid is reachable and regular "
                         "(all out of reach or singular)")
    mapfile.write_map(grid, out)
    sb = ", ".join(f"{np.degrees(b):+.3f}" for b in grid.singular_beta
                   if abs(b) <= np.radians(args.limit) + np.radians(args.step))
    print(f"kappa at z = {args.z:g} mm over beta, gamma in [-{args.limit:g}, {args.limit:g}] deg "
          f"(step {args.step:g} deg, {args.method or 'analytic'}): min {np.nanmin(grid.kappa):.5g}, "
          f"max {np.nanmax(grid.kappa):.5g}, mean {np.nanmean(grid.kappa):.5g} J^-1")
    print(f"out of reach: {int((~grid.reachable).sum())} of {grid.kappa.size} poses; "
          f"singular beta: {sb or 'none in range'} deg")
    print(f"wrote {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of every sub-command (errors raise, :func:`main` prints them)."""
    parser = _Parser(prog="pmstiff", description="Elastostatic stiffness of parallel manipulators: any "
                     "machine described by a URDF and a YAML sidecar (docs/format.md) or taken from the "
                     "gallery, with --machine NAME|FILE.yaml (see `pmstiff check`); without --machine, the "
                     "paper's 2UPR-2PRU and its checks (`pmstiff report`). Command-line units: mm, "
                     "degrees, N, N·m.")
    parser.add_argument("--version", action="version", version=f"pmstiff {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("report", help="reproduce the paper's checks into DIR/report.md")
    add_design(p)
    p.add_argument("--out", default="out", metavar="DIR", help="output folder (default: out)")
    p.set_defaults(func=_cmd_report)

    p = sub.add_parser("urdf", help="write the URDF and its closure YAML")
    add_design(p)
    add_machine_argument(p, task=False)
    p.add_argument("--param", action="append", metavar="KEY=VALUE",
                   help="with --machine NAME: a generator parameter (SI), repeatable")
    p.add_argument("--out", default="urdf", metavar="DIR", help="output folder (default: urdf)")
    p.set_defaults(func=_cmd_urdf)

    p = sub.add_parser("deform", help="platform deformation D_M, K_M, C_M and stiffness index κ at a pose")
    add_design(p)
    add_pose(p, required=False)
    add_machine_argument(p)
    p.add_argument("--wrench", required=True, help=WRENCH_HELP)
    p.add_argument("--method", choices=("analytic", "pinocchio"), default=None,
                   help="the 2UPR-2PRU's formulation (default analytic)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--tool", nargs="?", const="", metavar="X,Y,Z",
                   help="with --machine: the load at the tool point and every result there (base axes): X,Y,Z "
                   "in the platform frame (mm), or alone for the YAML's `tool` (default: at o)")
    loads.add_arguments(p)
    p.set_defaults(func=_cmd_deform)

    p = sub.add_parser("map", help="heat map of κ over the orientation workspace at one height")
    add_design(p)
    p.add_argument("--z", type=finite_float, help="height of o (mm); required without --machine")
    add_machine_argument(p)
    p.add_argument("--axes", metavar="A,B", help="with --machine: the two task coordinates of the map")
    p.add_argument("--wrench", required=True, help=WRENCH_HELP)
    p.add_argument("--out", default="kappa_map.png", metavar="FILE",
                   help=f"file to write ({', '.join(outputs.MAP_EXTENSIONS)}; with --machine "
                   f"{', '.join(outputs.MACHINE_MAP_EXTENSIONS)}; default kappa_map.png)")
    p.add_argument("--step", type=positive_float, default=1.0,
                   help="grid step (deg, default 1; with --machine: deg or mm as the axes)")
    p.add_argument("--limit", type=positive_float, default=40.0,
                   help="grid half-range (deg, default 40; with --machine: around the --task values)")
    p.add_argument("--method", choices=("analytic", "pinocchio"), default=None,
                   help="the 2UPR-2PRU's formulation (default analytic)")
    add_progress(p)
    p.set_defaults(func=_cmd_map)

    explore.register(sub)
    validate.register(sub)
    view.register(sub)
    machine.register(sub)
    modes.register(sub)
    identify.register(sub)
    toolpath.register(sub)
    return parser


#: What each command's ``--out`` names: a folder, or a file with one of these suffixes. Commands
#: registered by other modules are listed here too, so every output path is checked the same way.
OUTPUTS = {
    "report": "folder", "urdf": "folder", "optimize": "folder",
    "map": outputs.MAP_EXTENSIONS, "sweep": (".nc",), "identify": (".yaml", ".yml"),
    "plan-measurements": (".csv",), "path": (".csv",),
}


def _check_outputs(args) -> None:
    """Refuse a bad output path before any work (see :mod:`pmstiff.io.outputs`)."""
    kind = OUTPUTS.get(getattr(args, "command", None))
    if getattr(args, "command", None) == "map" and getattr(args, "machine", None):
        kind = outputs.MACHINE_MAP_EXTENSIONS
    if kind is not None and getattr(args, "out", None) is not None:
        if kind == "folder":
            outputs.check_folder(args.out, "--out")
        else:
            outputs.check_file(args.out, kind, "--out")
    if getattr(args, "html", None) is not None:
        outputs.check_file(args.html, outputs.HTML_EXTENSIONS, "--html")
    if getattr(args, "figure", None) is not None:
        outputs.check_file(args.figure, (".png", ".pdf", ".svg"), "--figure")


#: A comma-separated list of numbers whose first is negative ("-9.81,0,0"): argparse takes it for an option.
_NEGATIVE_LIST = re.compile(r"^-\.?\d[^=]*,")


def join_negative_lists(argv: list[str]) -> list[str]:
    """``--gravity -9.81,0,0`` → ``--gravity=-9.81,0,0`` (the same for ``--wrench``, any long option).

    argparse reads a token with a leading ``-`` as an option unless it is a single negative number,
    so a list of numbers starting with a negative one would be "unrecognized arguments". No option
    of pmstiff starts with ``-`` and a digit, so such a token is always the value of the long option
    before it.
    """
    out: list[str] = []
    for token in argv:
        prev = out[-1] if out else ""
        if _NEGATIVE_LIST.match(token) and prev.startswith("--") and "=" not in prev and prev != "--":
            out[-1] = f"{prev}={token}"
        else:
            out.append(token)
    return out


def _one_line(text: str) -> str:
    return cli_args.cli_words(" ".join(str(text).split()))


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (2 on bad input, one line on stderr).

    ``--help`` and ``--version`` exit through ``SystemExit(0)`` as argparse does. Set
    ``PMSTIFF_DEBUG=1`` to get the traceback of an unexpected error.
    """
    parser = build_parser()
    code, error = 0, None
    with units.display("cli"), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cli_args.RUNNING = lines = WarningLines(caught)
        try:
            args = parser.parse_args(join_negative_lists(sys.argv[1:] if argv is None else list(argv)))
            _check_outputs(args)
            with np.errstate(all="ignore"):
                code = args.func(args)
        except _ArgumentError as exc:
            code, error = 2, str(exc)
        except PmStiffError as exc:
            code, error = 2, str(exc)
        except KeyboardInterrupt:
            print("pmstiff: interrupted", file=sys.stderr)
            code = 130
        except BrokenPipeError:            # `pmstiff ... | head`: the reader left; say nothing
            # Python's documented recipe: point stdout at /dev/null so the exit flush is quiet.
            with contextlib.suppress(OSError, ValueError):
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            code = 1
        except Exception as exc:  # a bad input that escaped the checks: still one line
            if os.environ.get("PMSTIFF_DEBUG") == "1":
                raise
            code, error = 2, f"{type(exc).__name__}: {exc} (unexpected; please report it)"
        finally:
            cli_args.RUNNING = None
    if error is not None:
        # The one line also carries the first warning the run gave before it failed (a unit slip that led
        # to the error, say), which would otherwise be lost with the run.
        told = next((cli_args.cli_words(" ".join(str(w.message).split())) for w in caught
                     if issubclass(w.category, PmStiffWarning)), None)
        line = _one_line(error)
        if told and told.split(": ", 1)[-1] in line:        # the error says it already
            told = None
        print(f"pmstiff: error: {line}" + (f" (after the warning: {told})" if told else ""), file=sys.stderr)
    elif code == 0:
        lines.flush()
    if any(name.startswith("openseespy") for name in sys.modules):   # however it was loaded
        quiet_exit()
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
