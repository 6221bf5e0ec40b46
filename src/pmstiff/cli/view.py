"""``pmstiff view``: the 2UPR–2PRU (mm, deg) or any described machine (``--machine``)."""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..machines import gallery
from ..machines.upr_pru.design import Design
from ..machines.upr_pru.task import TASK
from ..view import paper
from .args import DeprecatedFlag, parse_wrench, print_warnings
from .machine import add_machine_argument, assemble_task, load, task_named
from .toolpath import with_tool

#: ``view --wrench`` unless given: the paper's Table 2 case 3 (N, N·m).
DEFAULT_WRENCH = "100,100,100,100,100,100"


def _wrench(args):
    return parse_wrench(DEFAULT_WRENCH if args.wrench is None else args.wrench)


def _no_load_with_mode(args) -> None:
    """``view --mode`` animates a natural mode: a load, its limb wrenches or the helix have no place in it."""
    given = [f"--{n.replace('_', '-')}" for n in ("wrench", "member_wrenches", "trajectory")
             if getattr(args, n, None) not in (None, False)]
    if given:
        raise InputError(f"view --mode animates a natural mode, which carries no load: expected no "
                         f"{', '.join(given)} (without --mode, view draws the deformation under --wrench)")


def register(subparsers) -> None:
    """Add ``view`` to the ``pmstiff`` sub-commands (units: mm, deg, N, N·m)."""
    p = subparsers.add_parser("view", help="meshcat 3-D view of a deformed pose (or the helix)")
    p.add_argument("--design", metavar="FILE.toml", help="design file (SI units); default: paper Table 1")
    p.add_argument("--z", type=float, help="height of o (mm)")
    p.add_argument("--beta", type=float, help="rotation β about y (deg)")
    p.add_argument("--gamma", type=float, help="rotation γ about u (deg)")
    p.add_argument("--wrench", help="Fx,Fy,Fz,Mx,My,Mz at o, base axes (N and N·m); default: Table 2 case 3, "
                   f"{DEFAULT_WRENCH} (not with --mode: a natural mode has no load)")
    p.add_argument("--scale", type=float, help="magnification of displacements (2000 for the 2UPR-2PRU; "
                   "automatic for --machine)")
    p.add_argument("--html", metavar="FILE", help="write a self-contained page instead of serving")
    p.add_argument("--trajectory", choices=("helix",), help="animate the prototype on paper Eq. 5")
    p.add_argument("--member-wrenches", action="store_true", help="draw each flexible member's force "
                   "and moment at its `to` end (at A_i for the 2UPR-2PRU)")
    p.add_argument("--limb-wrenches", action=DeprecatedFlag, dest="member_wrenches", new="--member-wrenches",
                   help=argparse.SUPPRESS)             # 0.3's name, until 0.5
    p.add_argument("--mode", type=int, metavar="K", help="animate natural mode K (1: the lowest) instead of a "
                   "deformation (--scale: its peak magnification of the mass-normalised shape)")
    p.add_argument("--path", metavar="PATH.csv", help="with --machine: animate the machine along a tool path CSV "
                   "(docs/path.md 2: mm, deg, optional wrench columns; else --wrench at the tool), its deformation "
                   "magnified, with the nominal and the loaded tool traces")
    p.add_argument("--tool", metavar="X,Y,Z", help="with --path: the tool point in the platform frame (mm; default: "
                   "the YAML's `tool`, else o)")
    add_arguments(p)                                   # --machine FILE.yaml | NAME, --task
    p.set_defaults(func=_cmd_view)


def _cmd_view(args) -> int:
    if getattr(args, "machine", None) is not None:     # any described machine
        return cmd_view(args)
    if getattr(args, "task", None) is not None:
        raise InputError("view --task needs --machine FILE.yaml; the built-in 2UPR-2PRU takes --z, --beta, --gamma")
    if getattr(args, "path", None) is not None:
        raise InputError("view --path needs --machine NAME|FILE.yaml (the machine to move along it)")
    if getattr(args, "tool", None) is not None:
        raise InputError("view --tool belongs to --path (with --machine)")
    from ..machines.upr_pru.model import Manipulator  # deferred: pinocchio
    design = Design.from_toml(args.design) if args.design else None
    if args.mode is not None:
        return _paper_mode(args, design)
    if args.trajectory == "helix":
        viewer = paper.animate_helix(args.html, design)
    elif None in (args.z, args.beta, args.gamma):
        raise InputError("view needs --z (mm), --beta and --gamma (deg), or --trajectory helix")
    else:
        pose = (args.z / 1e3, np.radians(args.beta), np.radians(args.gamma))
        scale = 2000.0 if args.scale is None else args.scale
        viewer = paper.show(Manipulator(design), pose, _wrench(args), scale, args.html,
                      member_wrenches=args.member_wrenches)
    return serve_or_report(viewer, args.html)


def _paper_mode(args, design) -> int:
    """``pmstiff view --z --beta --gamma --mode K``: the 2UPR–2PRU as its gallery machine (assumed masses)."""

    _no_load_with_mode(args)
    if None in (args.z, args.beta, args.gamma):
        raise InputError("view --mode needs --z (mm), --beta and --gamma (deg) for the 2UPR-2PRU")
    values = {} if design is None else {f.name: getattr(design, f.name) for f in dataclasses.fields(design)}
    mech = gallery.build("2upr-2pru", **values)
    task = ",".join(f"{k}={v:.17g}" for k, v in zip(TASK, (args.z, args.beta, args.gamma)))    # mm, deg
    q = assemble_task(mech, task)
    with task_named(task, mech):
        viewer = _animate(mech, q, args)
    return serve_or_report(viewer, args.html)


def _animate(mech, q, args):
    """:func:`pmstiff.view.modes.animate` of ``--mode K``, its errors naming the option."""
    from ..view import modes  # deferred: pinocchio
    try:
        return modes.animate(mech, q, args.mode, args.scale, args.html)
    except InputError as exc:
        text = str(exc)
        if text.startswith("mode = "):
            raise InputError("--mode " + text[len("mode = "):]) from None
        raise


def serve_or_report(viewer, html) -> int:
    """The end of ``pmstiff view``: name the written page, or serve until Ctrl-C (exit code 0)."""
    if html:
        print(f"wrote {html}")
        return 0
    print_warnings()                      # now, not after Ctrl-C: they are about what is on the page
    try:                                  # the print too: Ctrl-C may come the moment it is read
        print(f"meshcat viewer at {viewer.url} (Ctrl-C to stop)", flush=True)
        while not viewer.closed:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        viewer.close()
    return 0


def load_machine(text: str, urdf: str | None = None):
    """``--machine``: a description file (docs/format.md), or a gallery machine's name.

    Raises:
        InputError: neither a readable description nor a gallery name.
    """
    if not Path(text).exists() and text in gallery.names():
        return gallery.build(text)
    return load(text, urdf)


def add_arguments(p) -> None:
    """``--machine`` and ``--task`` on ``pmstiff view`` (without ``--task``: the machine's home pose)."""
    add_machine_argument(p)


def cmd_view(args) -> int:
    """``pmstiff view --machine …``: serve the scene (Ctrl-C stops), or write ``--html``."""
    from ..view import mechanism  # deferred: pinocchio (the generic viewer's deformed shape)
    for opt in ("z", "beta", "gamma", "trajectory", "design"):
        if getattr(args, opt, None) is not None:
            raise InputError(f"view --machine: --{opt} belongs to the built-in 2UPR-2PRU; expected --task "
                             "for the pose of a described machine")
    member_wrenches = getattr(args, "member_wrenches", False)
    if getattr(args, "mode", None) is not None:
        _no_load_with_mode(args)
    mech = load_machine(args.machine, getattr(args, "machine_urdf", None))
    if getattr(args, "tool", None) is not None and getattr(args, "path", None) is None:
        raise InputError("view --tool belongs to --path: expected --path PATH.csv with it")
    if getattr(args, "path", None) is not None:
        return serve_or_report(_path_view(mech, args), args.html)
    q = mech.home if args.task is None else assemble_task(mech, args.task)
    with task_named(args.task, mech):
        if getattr(args, "mode", None) is not None:
            viewer = _animate(mech, q, args)
        else:
            viewer = mechanism.show(mech, q, _wrench(args), args.scale, args.html,
                                    member_wrenches=member_wrenches)
    return serve_or_report(viewer, args.html)


def _path_view(mech, args):
    """``view --machine … --path PATH.csv``: :func:`pmstiff.view.path.animate_path` (``--wrench`` at the tool
    for every point, else the CSV's wrench columns)."""
    from ..view import path as path_view  # deferred: pinocchio
    for opt in ("task", "mode"):
        if getattr(args, opt, None) is not None:
            raise InputError(f"view --path: expected no --{opt} (the path sets the poses, and carries loads)")
    if getattr(args, "member_wrenches", False):
        raise InputError("view --path: expected no --member-wrenches (one pose's member wrenches)")
    wrench = None if args.wrench is None else parse_wrench(args.wrench)
    return path_view.animate_path(with_tool(mech, args.tool), args.path, wrench, args.scale, args.html)
