"""``pmstiff path --machine NAME|FILE.yaml --path path.csv --out result.csv``: the tool's elastic error along a
path, and with ``--compensate`` the commands that cancel it (docs/path.md).

Command-line units: the path CSV in mm and degrees (wrench columns fx..mz in N, N·m, or ``--wrench``),
``--tool x,y,z`` in mm in the platform frame. The result CSV has one row per point: the nominal task values
(mm, deg), the wrench, ``valid``, the tool's error (loaded − nominal, mm and deg, base axes), κ (J⁻¹), the
actuator loads (N | N·m); with ``--compensate`` the commanded task values (mm, deg), actuator values
(mm | deg) and the error left on every coordinate of the tool (mm, deg; the controlled ones ≈ 0). It is
written completely or not at all.
"""

from __future__ import annotations

import csv
import io
import math
import sys
import warnings

import numpy as np

from ..atomic import atomic_write
from ..core.description.sidecar import TASK_COORDINATES
from ..core.machining import milling, path_input
from ..core.spatial.screws import wrench_rows
from ..errors import InputError, PmStiffWarning, UnreachablePoseError
from ..io import outputs, plots
from ..machines.gallery import resolve
from . import loads
from .args import parse_wrench, with_tool

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

_LENGTHS = ("x", "y", "z")


def register(sub) -> None:
    """Add ``pmstiff path`` to the sub-command parsers ``sub``."""
    p = sub.add_parser("path", help="the tool's elastic error along a path CSV, and the compensating commands")
    p.add_argument("--machine", required=True, metavar="NAME|FILE.yaml", help="a gallery id or a description")
    p.add_argument("--path", required=True, metavar="FILE.csv",
                   help="header: the task coordinates (mm, deg), optionally fx,fy,fz,mx,my,mz (N, N·m)")
    p.add_argument("--tool", metavar="X,Y,Z", help="the tool point in the platform frame (mm; default: the YAML's "
                   "`tool`, else o)")
    p.add_argument("--wrench", metavar="FX,FY,FZ,MX,MY,MZ",
                   help="one wrench at the tool for every point, base axes (N, N·m), if the CSV has none")
    p.add_argument("--milling", metavar="FILE.toml",
                   help="the mean milling wrench from cutting data (docs/path.md 4; N/mm², N/mm, mm), along the "
                   "feed of each segment, instead of --wrench")
    p.add_argument("--gravity", nargs="?", const="standard", metavar="GX,GY,GZ",
                   help="include the machine's own weight: 9.81 m/s² along -z, or the given vector (m/s²)")
    p.add_argument("--nonlinear", action="store_true", help="the nonlinear equilibrium at each point")
    p.add_argument("--compensate", action="store_true", help="also the commands that cancel the error")
    p.add_argument("--place", metavar="C=LO:HI,...",
                   help="first move the whole path to the placement with the least worst tool error, searching "
                   "these offsets of its task coordinates (mm, deg), e.g. rx=-5:5,ry=-5:5")
    p.add_argument("--out", required=True, metavar="FILE.csv", help="the result table to write")
    p.add_argument("--plot", metavar="FILE.png", help="also a figure of the tool error along the path (.png, .pdf, "
                   ".svg): the translation before and, with --compensate, after on the controlled and the other "
                   "coordinates")
    p.set_defaults(func=cmd_path)


#: ``--milling`` TOML keys and their factor to SI (N/mm² → N/m², N/mm → N/m, mm → m); ``mode`` and ``axis`` too.
MILLING_KEYS = {"K_tc": 1e6, "K_rc": 1e6, "K_ac": 1e6, "K_te": 1e3, "K_re": 1e3, "K_ae": 1e3, "teeth": None,
                "feed_per_tooth": 1e-3, "axial_depth": 1e-3, "radial_depth": 1e-3, "diameter": 1e-3}
_MILLING_UNITS = {1e6: "N/mm²", 1e3: "N/mm"}


#: --milling lengths (mm) that look like metres: a cutter under 0.1 mm across, a feed under 1 µm a tooth
SMALL_MM = {"diameter": 0.1, "feed_per_tooth": 1e-3}


def _warn_milling_units(path: str, data: dict) -> None:
    """A PmStiffWarning for --milling lengths (mm) that look like metres or like µm."""
    small = [f"{k} = {data[k]:g} mm (under {low:g} mm)" for k, low in SMALL_MM.items() if data[k] < low]
    big = [f"{k} = {data[k]:g} mm" for k in milling.LENGTHS if data[k] > 1e3 * milling.LONG]
    if small:
        warnings.warn(f"--milling {path}: {', '.join(small)}: the file's lengths are in mm (values in m?)",
                      PmStiffWarning, stacklevel=3)
    if big:
        warnings.warn(f"--milling {path}: {', '.join(big)}, over {1e3 * milling.LONG:g} mm: the file's lengths are "
                      "in mm (values in µm?)", PmStiffWarning, stacklevel=3)


def read_milling(path: str) -> tuple[milling.Cut, np.ndarray]:
    """(:class:`pmstiff.core.machining.milling.Cut` in SI, tool axis ``(3,)``) of a ``--milling`` TOML file (CLI units).

    Raises:
        InputError: unreadable, not TOML, unknown or missing keys, bad values (as :class:`Cut`).
    """
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except OSError as exc:
        raise InputError(f"--milling {path}: cannot read it ({exc.strerror}); expected a TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"--milling {path}: not TOML ({exc})") from None
    allowed = set(MILLING_KEYS) | {"mode", "axis"}
    unknown = sorted(set(data) - allowed)
    missing = sorted(set(MILLING_KEYS) - set(data))
    if unknown or missing:
        raise InputError(f"--milling {path}: unknown keys {unknown}, missing {missing}; expected {sorted(MILLING_KEYS)} "
                         "(N/mm², N/mm, mm), and optionally mode ('up' | 'down') and axis [x, y, z]")
    values = {}
    for k, f in MILLING_KEYS.items():
        v = data[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputError(f"--milling {path}: {k} = {v!r}: expected a number")
        # checked here in the file's units (Cut's own checks speak m)
        if k == "teeth" and not (isinstance(v, int) and v >= 1):
            raise InputError(f"--milling {path}: teeth = {v!r}: expected a positive whole number")
        if k in milling.LENGTHS and not 0 < v < math.inf:
            raise InputError(f"--milling {path}: {k} = {v:g} mm: expected a positive length (mm)")
        if f in _MILLING_UNITS and not math.isfinite(v):
            raise InputError(f"--milling {path}: {k} = {v:g}: expected a finite number ({_MILLING_UNITS[f]})")
        values[k] = v if f is None else float(v) * f
    if data["radial_depth"] > data["diameter"]:
        raise InputError(f"--milling {path}: radial_depth = {data['radial_depth']:g} mm is over the diameter "
                         f"{data['diameter']:g} mm; expected 0 < radial_depth <= diameter (mm)")
    _warn_milling_units(path, data)
    try:
        with warnings.catch_warnings():                 # its unit warning speaks m; the file's said above
            warnings.simplefilter("ignore", PmStiffWarning)
            cut = milling.Cut(**values, mode=data.get("mode", "up"))
    except InputError as exc:
        raise InputError(f"--milling {path}: {exc}") from None
    axis = data.get("axis", [0.0, 0.0, 1.0])
    if not isinstance(axis, list) or len(axis) != 3 or not all(isinstance(a, (int, float)) for a in axis):
        raise InputError(f"--milling {path}: axis = {axis!r}: expected [x, y, z] (base axes)")
    return cut, np.array(axis, float)


def _cli(name: str, values: np.ndarray) -> np.ndarray:
    return values * 1e3 if name in _LENGTHS else np.degrees(values)


def _prismatic(mech, actuator: str) -> bool:
    """Whether ``actuator`` slides (its columns in mm and N) or turns (deg and N·m)."""
    return "P" in mech.model.joints[mech.model.getJointId(actuator)].shortname()


def parse_place(text: str, mech) -> dict:
    """``"rx=-5:5,ry=-5:5"`` (mm | deg) → ``{coordinate: (low, high)}`` in SI for ``place_path``.

    Raises:
        InputError: not ``name=low:high`` pairs of numbers; a name that is not a task coordinate, or given
            twice; bounds not finite or low > high (in the CLI's units).
    """
    out = {}
    for part in (p for p in text.replace(" ", "").split(",") if p):
        name, _, rng = part.partition("=")
        lo, _, hi = rng.partition(":")
        try:
            a, b = float(lo), float(hi)
        except ValueError:
            raise InputError(f"--place {text!r}: {part!r} is not name=low:high (mm or deg)") from None
        if name not in mech.task_coordinates:
            raise InputError(f"--place {text!r}: {name!r} is not a task coordinate of {mech.name}; expected some "
                             f"of {list(mech.task_coordinates)}")
        if name in out:
            raise InputError(f"--place {text!r}: {name} is given twice; expected each coordinate once")
        if not (math.isfinite(a) and math.isfinite(b) and a <= b):
            raise InputError(f"--place {text!r}: {name}={lo}:{hi} ({_unit(name)}): expected finite low <= high")
        f = 1e-3 if name in _LENGTHS else np.pi / 180
        out[name] = (a * f, b * f)
    if not out:
        raise InputError(f"--place {text!r}: expected name=low:high offsets, e.g. "
                         + ",".join(f"{c}=-5:5" for c in mech.task_coordinates[:2]))
    return out


def _unit(name: str) -> str:
    return "mm" if name in _LENGTHS else "deg"


def _wrenches(mech, path: str, wrench, milling_file) -> tuple[dict, np.ndarray]:
    """(task, ``(N, 6)`` wrenches) of ``--path`` with ``--wrench`` (``(6,)`` or None) or ``--milling`` (zeros here;
    the caller replaces them), in the CLI's words.

    Raises:
        InputError: the file's wrench columns and ``--wrench`` | ``--milling`` both, or none of the three.
    """
    task, in_file = path_input.poses(mech, path)
    given = "--wrench" if wrench is not None else "--milling" if milling_file is not None else None
    cols = ",".join(path_input.WRENCH_COLUMNS)
    if in_file is not None and given is not None:
        raise InputError(f"--path {path}: the file has the wrench columns {cols} and {given} was given too; "
                         "expected one of them")
    if in_file is None and given is None:
        raise InputError(f"--path {path}: no wrench columns {cols} (N, N·m) in the file; expected them, or "
                         "--wrench FX,FY,FZ,MX,MY,MZ (N, N·m at the tool, base axes) or --milling FILE.toml")
    n = len(next(iter(task.values())))
    w = in_file if in_file is not None else np.zeros(6) if wrench is None else wrench
    return task, np.array(wrench_rows(w, n), float)


def cmd_path(args) -> int:
    """Run ``pmstiff path``; prints a summary and writes ``--out`` (and ``--plot``)."""
    if args.plot is not None:
        outputs.check_file(args.plot, outputs.FIGURE_EXTENSIONS, "--plot")
    mech = with_tool(resolve(args.machine), args.tool)
    gravity = loads.parse_gravity(args.gravity)
    wrench = None if args.wrench is None else parse_wrench(args.wrench)
    if args.milling is not None and wrench is not None:
        raise InputError("--milling and --wrench: expected one of them")
    task, w = _wrenches(mech, args.path, wrench, args.milling)
    if args.milling is not None:
        cut, axis = read_milling(args.milling)
        unloaded = mech.path_error(task, np.zeros(6), on_invalid="nan")
        if not unloaded.valid.all():
            bad = int(np.flatnonzero(~unloaded.valid)[0])
            raise InputError(f"--milling: path point {bad} is out of reach; the feed directions need every point")
        w = milling.wrenches(unloaded.position, cut, axis)
    lines = []
    if args.place is not None:
        over = parse_place(args.place, mech)
        try:
            placed = mech.place_path(task, w, over=over, gravity=gravity)
        except UnreachablePoseError:           # its message speaks SI and the keyword `over`
            raise UnreachablePoseError(f"--place {args.place!r}: at no placement of the grid over these offsets "
                                       "is every path point reachable and away from singularities; expected "
                                       f"offsets (mm, deg) that keep the path in {mech.name}'s workspace") from None
        task = {c: v + placed.offset.get(c, 0.0) for c, v in task.items()}
        lines.append("placement: " + ", ".join(f"{c} {_cli(c, np.array(v)):+.6g} {'mm' if c in _LENGTHS else 'deg'}"
                                              for c, v in placed.offset.items())
                     + f" (worst tool error there {placed.error * 1e3:.6g} mm, {placed.evaluations} placements tried)")
    e = mech.path_error(task, w, gravity=gravity, nonlinear=args.nonlinear, on_invalid="nan")
    if not e.valid.any():
        raise InputError(f"--path {args.path}: no point of the path is reachable and regular")
    names = mech.task_coordinates
    cols: dict[str, np.ndarray] = {"point": np.arange(len(e.valid))}
    for c in names:
        cols[f"{c}_{'mm' if c in _LENGTHS else 'deg'}"] = _cli(c, task[c])
    for k, c in enumerate(("fx_N", "fy_N", "fz_N", "mx_Nm", "my_Nm", "mz_Nm")):
        cols[c] = e.wrench[:, k]
    cols["valid"] = e.valid.astype(int)
    for k, c in enumerate(("ex_mm", "ey_mm", "ez_mm")):
        cols[c] = e.translation[:, k] * 1e3
    for k, c in enumerate(("erx_deg", "ery_deg", "erz_deg")):
        cols[c] = np.degrees(e.rotation[:, k])
    cols["kappa_per_J"] = e.kappa
    for k, a in enumerate(mech.actuators):
        cols[f"load_{a}_{'N' if _prismatic(mech, a) else 'Nm'}"] = e.actuator_forces[:, k]
    lines += [f"{mech.name}: {len(e.valid)} points ({int(e.valid.sum())} reachable), the tool's error under the load"
             + (" (nonlinear)" if args.nonlinear else "") + f": largest {np.nanmax(np.linalg.norm(e.translation, axis=1)) * 1e3:.6g} mm"]
    if args.compensate:
        if not e.valid.all():
            bad = int(np.flatnonzero(~e.valid)[0])
            raise InputError(f"--compensate: path point {bad} is out of reach or singular; expected every point "
                             "reachable")
        c = mech.compensate(task, w, gravity=gravity, nonlinear=args.nonlinear)
        for name in names:
            cols[f"cmd_{name}_{'mm' if name in _LENGTHS else 'deg'}"] = _cli(name, c.task[name])
        for k, a in enumerate(mech.actuators):
            prismatic = _prismatic(mech, a)
            cols[f"cmd_{a}_{'mm' if prismatic else 'deg'}"] = c.actuators[:, k] * 1e3 if prismatic \
                else np.degrees(c.actuators[:, k])
        for k, name in enumerate(TASK_COORDINATES):
            cols[f"after_{name}_{'mm' if name in _LENGTHS else 'deg'}"] = _cli(name, c.after[:, k])
        left = ", ".join(f"{n} {np.abs(_cli(n, c.uncorrectable[:, k])).max():.4g} {'mm' if n in _LENGTHS else 'deg'}"
                         for k, n in enumerate(c.uncontrolled))
        lines.append(f"compensated on {', '.join(c.controlled)} in {c.iterations} steps ({c.model} model); "
                     f"left, beyond the commands: {left or 'nothing'}")
    curves = {"|translation error| under the load": np.linalg.norm(e.translation, axis=1) * 1e3}
    if args.compensate:
        lengths = [TASK_COORDINATES.index(n) for n in ("x", "y", "z")]
        ctrl = [k for k in lengths if TASK_COORDINATES[k] in c.controlled]
        free = [k for k in lengths if TASK_COORDINATES[k] not in c.controlled]
        if ctrl:
            curves["after compensation, controlled " + ",".join(TASK_COORDINATES[k] for k in ctrl)] = \
                np.linalg.norm(c.after[:, ctrl], axis=1) * 1e3
        if free:
            curves["after compensation, beyond the commands " + ",".join(TASK_COORDINATES[k] for k in free)] = \
                np.linalg.norm(c.after[:, free], axis=1) * 1e3
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(list(cols))
    for i in range(len(e.valid)):
        writer.writerow([int(v[i]) if k in ("point", "valid") else f"{float(v[i]):.12g}" for k, v in cols.items()])
    if args.plot is not None:
        plots.path_errors(f"{mech.name}: tool error along the path", curves, args.plot)
    atomic_write(args.out, buf.getvalue())
    print("\n".join(lines))
    print(f"wrote {args.out}")
    return 0
