"""``pmstiff validate``: the paper machine's FE checks, or one gallery machine's."""

from __future__ import annotations

from ..errors import InputError
from ..fea.opensees import INSTALL_HINT, opensees
from ..machines.gallery import names
from ..machines.upr_pru.design import Design
from ..report.checks import MAX_POSES, sections
from ..report.gallery_checks import machine_lines
from .args import int_in


def _run(args) -> int:
    # Options and design first: a bad input costs no OpenSees start (argparse's int_in bounds --poses and --seed).
    if getattr(args, "machine", None) and args.design:
        raise InputError(f"--design {args.design} with --machine {args.machine}: expected one "
                         "of the two (--design is the 2UPR–2PRU of the paper's tables)")
    design = Design() if args.design is None else Design.from_toml(args.design)
    try:
        opensees()
    except ImportError:
        raise InputError(f"the FE checks need openseespy: {INSTALL_HINT}") from None
    if getattr(args, "machine", None):
        for title, lines in machine_lines(args.machine, min(args.poses, 5), args.seed,
                                          fea=args.fea or not args.nonlinear,
                                          nonlinear=args.nonlinear):
            print(f"## {title}\n")
            print("\n".join(lines) + "\n")
        return 0
    for sec in sections(design, fea=args.fea or not args.nonlinear, nonlinear=args.nonlinear,
                        count=args.poses, seed=args.seed):
        print(f"## {sec.title}\n")
        print("\n".join(sec.lines) + "\n")
    return 0


def register(subparsers) -> None:
    """Add the ``validate`` sub-command (``--fea``, ``--nonlinear``) to an argparse subparsers."""
    p = subparsers.add_parser("validate", help="finite-element checks of the stiffness model "
                              "(needs openseespy: pip install 'pmstiff[fea]')")
    p.add_argument("--design", metavar="FILE.toml",
                   help="design file (SI units); default: paper Table 1")
    p.add_argument("--fea", action="store_true", help="linear FE against the analytic model (default)")
    p.add_argument("--nonlinear", action="store_true", help="large-deformation study (corotational FE)")
    p.add_argument("--poses", type=int_in(1, MAX_POSES), default=20,
                   help=f"random poses for the linear check (1 to {MAX_POSES}, default 20)")
    p.add_argument("--seed", type=int_in(0, 2**63 - 1), default=0,
                   help="seed of the random poses (a whole number >= 0, default 0)")
    p.add_argument("--machine", metavar="NAME|all|FILE.yaml",
                   help=f"a gallery machine ({', '.join(names())}), all of them, or a description "
                   "file: the FE built from its description against the generic engine, at up to "
                   "5 random poses; with --nonlinear, its load sweep")
    p.set_defaults(func=_run)
