"""``pmstiff modes --machine NAME [--task ...]``: the natural frequencies at a pose and where each mode moves.

Command-line units: mm and degrees for the pose; the table prints Hz, and each mode's platform
motion at o (or, with ``--tool``, the tool's; base axes) as mostly translation (along a direction) or mostly rotation (about an axis),
the base axis when it is within 5° of one, else the direction's components. ``--json`` prints the
``pmstiff.modes/1`` document: ``{"schema", "machine", "pose" (keyed ``z_mm``, ``rx_deg``, …),
"length_scale_m", "at" (``"o"`` or ``"tool"``), "modes": [{"mode", "frequency_Hz", "kind", "axis" (the nearest base axis),
"direction", "share", "words"}]}``.
"""

from __future__ import annotations

import json

from ..core.spatial.screws import describe_twist as describe
from ..core.spatial.screws import direction_words
from ..errors import InputError
from ..machines.gallery import resolve
from .document import MODES_SCHEMA
from .machine import add_machine_argument, assemble_task, task_in_cli_units, task_named, task_units, tool_of, unit_of


def cmd_modes(args) -> int:
    """Print the frequency table (or JSON) of ``--machine`` at ``--task`` (default: its home pose)."""
    if args.machine is None:
        raise InputError("pmstiff modes: expected --machine NAME|FILE.yaml (a gallery id or a description)")
    if isinstance(args.count, int) and args.count < 1:
        raise InputError(f"--count {args.count}: expected a positive number of modes")
    mech, at = tool_of(resolve(args.machine), args.tool)
    q = mech.home if args.task is None else assemble_task(mech, args.task)
    with task_named(args.task, mech):
        modes = mech.modes(q, args.count, elements=args.elements, at=at)
    L = mech.length_scale
    rows = []
    for k, (f, s, p, name) in enumerate(zip(modes.frequencies, modes.shapes, modes.platform_share, modes.member)):
        d = describe(s, L)
        words = f"{d['kind']} {'along' if d['kind'] == 'translation' else 'about'} {direction_words(d['direction'])}"
        rows.append(dict(mode=k + 1, frequency_Hz=float(f), **d, words=words, platform_energy_share=float(p),
                         member=name))
    pose = task_in_cli_units(mech.task_values(q)) if mech.task is not None else {}
    error = None if modes.error is None else float(modes.error.max())
    if args.json:
        print(json.dumps({"schema": MODES_SCHEMA, "machine": mech.name,
                          "pose": {f"{k}_{unit_of(k)}": v for k, v in pose.items()},
                          "length_scale_m": L, "elements": modes.elements, "discretisation_error": error,
                          "at": at, "modes": rows}))
        return 0
    other = modes.elements // 2 if args.elements is None else 2 * modes.elements
    model = ("no members (rigid links)" if not mech.members else
             "members' mass on their end frames (no member modes)" if modes.elements == 0 else
             f"each member {modes.elements} springs carrying its mass (frequencies within "
             f"{100 * error:.2g} % of {other} springs)")
    print(f"{mech.name}: undamped natural modes, actuators locked"
          + (f", at {', '.join(f'{k} = {v:g}' for k, v in pose.items())} {task_units(mech)}" if pose else ", home pose")
          + f"; {model}")
    print(f"  (translation against rotation × {L * 1e3:.4g} mm, the machine's size; platform: its share of the "
          "mode's kinetic energy)")
    print("  mode   frequency (Hz)  " + ("moves the tool" if at == "tool" else "moves the platform"))
    for r in rows:
        d = ", ".join(f"{c:+.3f}" for c in r["direction"])
        print(f"  {r['mode']:>4}   {r['frequency_Hz']:>14.6g}  {r['words']} "
              f"({100 * r['share']:.0f} %; direction {d}); platform {100 * r['platform_energy_share']:.0f} %"
              + (f"; a mode of member {r['member']}" if r["member"] else ""))
    return 0


def register(sub) -> None:
    """Add ``pmstiff modes``."""

    p = sub.add_parser("modes", help="natural frequencies and mode shapes of a machine at a pose")
    add_machine_argument(p)
    p.add_argument("--count", type=int, default=6, help="how many modes (default 6)")
    p.add_argument("--elements", type=int, default=None,
                   help="springs per member carrying its mass (1-32; 0: the members' mass on their ends; "
                        "default: chosen from the members' mass, docs/loads.md section 7)")
    p.add_argument("--tool", nargs="?", const="", metavar="X,Y,Z",
                   help="describe each mode by the tool's motion: X,Y,Z in the platform frame (mm), or alone for "
                   "the YAML's `tool` (default: the platform's, at o)")
    p.add_argument("--json", action="store_true", help="print JSON instead of the table")
    p.set_defaults(func=cmd_modes)
