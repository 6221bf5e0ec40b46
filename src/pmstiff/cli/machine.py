"""Command-line pieces for any described machine (``--machine FILE.yaml``, ``pmstiff check``).

Command-line units: mm for lengths, degrees for angles, N and N·m for loads. ``register``
adds ``pmstiff check``; the other functions are what ``deform``, ``map``, ``urdf`` and ``view``
call when they get ``--machine FILE.yaml`` (see :func:`add_machine_argument`).
"""

from __future__ import annotations

import contextlib
import json
import shutil
import warnings
from pathlib import Path

import numpy as np

from ..core.kinematics import tool
from ..core.stiffness.conditioning import balanced_condition
from ..errors import ConvergenceError, InputError, PmStiffError, PmStiffWarning, SingularPoseError
from ..machines import gallery
from ..machines.gallery import resolve
from . import loads
from .args import with_tool
from .document import deform_document, deformation_lines, kappa_line

_ANGLES = ("rx", "ry", "rz")


def task_units(mech) -> str:
    """``"(mm, deg)"``, or ``"(mm)"`` | ``"(deg)"`` where the task coordinates are all lengths | all angles."""
    found = {unit_of(c) for c in (mech.task.coordinates if mech.task is not None else ())} or {"mm", "deg"}
    return f"({', '.join(u for u in ('mm', 'deg') if u in found)})"




def add_machine_argument(p, task: bool = True) -> None:
    """``--machine NAME|FILE.yaml`` and, with ``task``, ``--task name=value,...`` (mm, deg)."""
    p.add_argument("--machine", metavar="NAME|FILE.yaml",
                   help="a gallery machine id or a description (docs/format.md; the YAML names its URDF) "
                   "instead of the paper's 2UPR-2PRU design")
    if task:
        p.add_argument("--task", metavar="z=600,ry=10,...",
                       help="with --machine: the pose in the machine's task coordinates (mm, deg); "
                       "default: its home pose")


def load(path: str, urdf: str | None = None):
    """The :class:`pmstiff.Mechanism` of a description file. Raises InputError."""
    from ..core.mechanism import Mechanism  # deferred: pinocchio
    return Mechanism.load(path) if urdf is None else Mechanism.load(path, urdf=urdf)


def parse_task(text: str, mech) -> dict[str, float]:
    """``"z=620,rx=5,ry=0"`` (mm, deg) → ``{name: SI value}`` for every task coordinate of ``mech``.

    Raises:
        InputError: malformed text, unknown or missing coordinates.
    """
    out = {}
    for part in (p for p in text.replace(" ", "").split(",") if p):
        name, _, value = part.partition("=")
        try:
            x = float(value)
        except ValueError:
            raise InputError(f"--task {text!r}: {part!r} is not name=number (mm or deg)") from None
        if not np.isfinite(x):
            raise InputError(f"--task {text!r}: {part!r}: expected a finite number")
        if name in out:
            raise InputError(f"--task {text!r}: {name} is given twice; expected each coordinate once")
        out[name] = np.radians(x) if name in _ANGLES else x / 1e3
    expected = list(mech.task_coordinates)
    if set(out) != set(expected):
        example = example_task(mech)
        unknown, missing = [k for k in out if k not in expected], [k for k in expected if k not in out]
        said = ([f"{', '.join(unknown)} {'is not a task coordinate' if len(unknown) == 1 else 'are not task coordinates'}"
                 f" of {mech.name}"] if unknown else []) + ([f"no value for {', '.join(missing)}"] if missing else [])
        raise InputError(f"--task {text!r}: {'; '.join(said)}; expected a value for each of {expected} "
                         "(mm for x, y, z; deg for rx, ry, rz)" + (f", e.g. {example} (its home pose)" if example else ""))
    doubt = task_doubt(mech, out)
    if doubt:
        warnings.warn(f"--task {text}: {doubt}", PmStiffWarning, stacklevel=2)
    return out


def example_task(mech) -> str | None:
    """``--task`` text (mm, deg) of the machine's home pose, e.g. ``"x=0,y=0,z=2000,rx=0,ry=0,rz=0"``: a pose
    that assembles, checked to be regular; None when the home pose is singular or has no task values."""
    try:
        values = task_in_cli_units(mech.task_values(mech.home))
        mech.stiffness(mech.home)
    except PmStiffError:
        return None
    return ",".join(f"{k}={v:.6g}" for k, v in values.items())


def pose_words(mech, task: str | None) -> str:
    """How the command line names the pose of ``--task`` (mm, deg): the text given, or the home pose's values."""
    if task is not None:
        return task
    example = example_task(mech)
    return "the home pose" + (f" ({example})" if example else "")


#: A task position whose non-zero lengths are all under this (m) looks like metres typed as mm.
TINY_TASK = 1e-3
#: A task position farther than this many machine sizes from the home pose looks like a unit slip.
FAR_TASK = 10.0


def task_doubt(mech, task: dict[str, float]) -> str | None:
    """Why a task pose (SI) looks like a unit slip, or None: every non-zero length under 1 mm (metres
    given where the command line takes mm), or a position more than :data:`FAR_TASK` machine sizes
    from the home pose's."""
    lengths = {k: v for k, v in task.items() if k not in _ANGLES}
    given = [abs(v) for v in lengths.values() if v != 0.0]
    if given and max(given) < TINY_TASK:
        meant = ",".join(f"{k}={np.degrees(v):g}" if k in _ANGLES else f"{k}={1e6 * v:g}" for k, v in task.items())
        return (f"{', '.join(f'{k} = {1e3 * v:g} mm' for k, v in lengths.items())} is under 1 mm: the "
                f"command line takes mm (for those values in m, write --task {meant})")
    try:
        home = mech.task_values(mech.home)
    except PmStiffError:
        return None
    far = np.sqrt(sum((v - home[k]) ** 2 for k, v in lengths.items()))
    size = mech.length_scale
    if far > FAR_TASK * size:
        return (f"the position is {1e3 * far:.4g} mm from the home pose's ("
                + ", ".join(f"{k} = {1e3 * home[k]:.4g} mm" for k in lengths)
                + f"), over {FAR_TASK:g} × the machine's size {1e3 * size:.4g} mm; the command line takes mm")
    return None


def assemble_task(mech, text: str):
    """The configuration of ``--task`` ``text`` (mm, deg), with a convergence failure worded in
    the command line's units.

    Raises:
        InputError: malformed text, or the loops do not close at that pose.
    """
    try:
        return mech.assemble(task=parse_task(text, mech))
    except ConvergenceError as exc:
        doubt = task_doubt(mech, parse_task(text, mech))
        limb = getattr(exc, "limb", "")
        raise InputError(f"--task {text} {task_units(mech)}: {mech.name} does not assemble there (the loops do "
                         "not close" + (f": {limb}" if limb else "") + "); expected a pose inside its workspace"
                         + (f" ({doubt})" if doubt else "")) from None


def task_in_cli_units(values: dict[str, float]) -> dict[str, float]:
    """``{name: SI}`` → ``{name: mm | deg}`` (plain floats)."""
    # Rounded to 1e-9 mm | deg: assembly leaves round-off (2e-13 mm) that reads as noise.
    return {k: round(float(np.degrees(v) if k in _ANGLES else v * 1e3), 9) + 0.0 for k, v in values.items()}


def deform(mech, task: dict[str, float], wrench) -> dict:
    """D_M and κ at the pose of the task coordinates ``task`` (SI) under ``wrench`` (N, N·m).

    Returns:
        ``{"pose": {name: mm | deg}, "D_mm_rad": [6 floats] (δx, δy, δz mm; δθ, δφ, δψ rad),
        "kappa": J⁻¹, "residual": m | rad}``.

    Raises:
        ConvergenceError, SingularPoseError, InputError.
    """
    q = mech.assemble(task=task)
    D = mech.deformation(q, wrench)
    return {"pose": task_in_cli_units(mech.task_values(q)),
            "D_mm_rad": [float(v) for v in np.concatenate([D[:3] * 1e3, D[3:]])],
            "kappa": float(mech.stiffness_index(q, wrench)), "residual": mech.closure_residual(q)}




def _to_si(name: str, value: float) -> float:
    return float(np.radians(value) if name in _ANGLES else value / 1e3)


def unit_of(name: str) -> str:
    """The command line's unit of a task coordinate: ``"deg"`` for rx, ry, rz, ``"mm"`` for x, y, z."""
    return "deg" if name in _ANGLES else "mm"


_unit = unit_of


def _only_machine_options(args) -> None:
    """Refuse the 2UPR–2PRU's own options next to ``--machine``."""
    pose = [f"--{n}" for n in ("z", "beta", "gamma") if getattr(args, n, None) is not None]
    given = [f"--{n}" for n in ("design", "method") if getattr(args, n, None) is not None] + pose
    if given:
        raise InputError(f"{', '.join(given)}: options of the paper's 2UPR-2PRU, not of --machine "
                         f"{args.machine}" + (" (its pose is --task, in mm and deg)" if pose else ""))


@contextlib.contextmanager
def task_named(task: str | None, mech=None):
    """Name a singular pose by its ``--task`` (in :func:`task_units` of ``mech``) in the error raised inside."""
    try:
        yield
    except SingularPoseError as exc:
        where = f"--task {task} {task_units(mech) if mech is not None else '(mm, deg)'}" if task else "the home pose"
        raise SingularPoseError(f"{where} is a singular pose: {exc}") from None


def cmd_deform(args) -> int:
    """``pmstiff deform --machine SPEC [--task ...] --wrench ...`` (mm, deg, N, N·m; default pose: home)."""
    _only_machine_options(args)

    mech, at = tool_of(resolve(args.machine), args.tool)
    gravity, nonlinear = loads.options(args)
    w = loads.wrench_of(args.wrench, gravity)                   # κ needs a load, the weight alone not
    q = mech.home if args.task is None else assemble_task(mech, args.task)
    with task_named(args.task, mech):
        K = mech.stiffness(q, at=at)
        D = np.linalg.solve(K, w)
        kappa = 1.0 / float(w @ D) if w.any() else None  # of the wrench alone, as without the options
        C = np.linalg.inv(K)
        to_cli = np.array([1e3, 1e3, 1e3, 1.0, 1.0, 1.0])
        K_cli, C_cli, D_cli = K / to_cli[None, :], (C + C.T) / 2 * to_cli[:, None], D * to_cli
        extra, nl = {}, None
        if at == "tool":
            extra["at"], extra["tool_mm"] = "tool", [float(v) * 1e3 for v in tool.local_pose(mech)[0]]
        if gravity is not None:
            D_cli = loads.linear_cli(mech, q, w, gravity, at)
            extra["gravity_m_s2"] = [float(v) for v in gravity]
        if nonlinear is not None:
            nl = extra["nonlinear"] = loads.nonlinear_document(mech, q, w, gravity, *nonlinear, D_cli, at)
    condition = float(balanced_condition(K))
    pose = task_in_cli_units(mech.task_values(q)) if mech.task is not None else {}
    if not np.isfinite(np.concatenate([K_cli.ravel(), C_cli.ravel(), D_cli, [1.0 if kappa is None else kappa]])).all():
        raise InputError("the deformation at this pose is not a finite number: expected a regular pose")
    if args.json:
        d = mech.description
        files = {"name": mech.name, "digest": d.digest(), "urdf": d.urdf_source, "yaml": d.source}
        print(json.dumps(deform_document(mech.name, files, None, "auto", {f"{k}_{_unit(k)}": v for k, v in pose.items()},
                                         w, D_cli, kappa, condition, K_cli, C_cli, extra), indent=2, allow_nan=False))
        return 0
    print(f"machine: {mech.name}")
    print("pose: " + (", ".join(f"{k} = {v:.6g} {_unit(k)}" for k, v in pose.items()) or "home (no task coordinates)"))
    if at == "tool":
        print("at the tool: ({}) mm in the platform frame; the load acts there, and D_M, K_M, C_M and kappa are "
              "the tool's (base axes)".format(", ".join(f"{v:g}" for v in extra["tool_mm"])))
    print("\n".join(deformation_lines(w, D_cli)))
    for line in loads.lines(gravity, D_cli, nl):
        print(line)
    print(kappa_line(kappa, condition))
    for name, M, units in (("K_M", K_cli, "N/mm | N/rad, N·m/mm | N·m/rad"),
                           ("C_M", C_cli, "mm/N | mm/(N·m), rad/N | rad/(N·m)")):
        print(f"{name} (blocks: {units}):")
        print("\n".join("  " + " ".join(f"{v:13.6e}" for v in row) for row in M))
    return 0


def tool_of(mech, text: str | None):
    """(``mech``, ``"o"``) without ``--tool``; with ``--tool X,Y,Z`` (mm, platform frame) the mechanism with
    that tool and ``"tool"``; with ``--tool`` alone, the YAML's tool and ``"tool"``.

    Raises:
        InputError: a malformed point, no platform frame, or ``--tool`` alone on a YAML without ``tool``.
    """
    if text is None:
        return mech, "o"
    if text == "":
        if mech.description.tool is None:
            raise InputError(f"--tool: {mech.description.source} has no key tool; expected --tool X,Y,Z (mm, "
                             "platform frame) or a tool: key (docs/format.md 2.4)")
        return mech, "tool"
    return with_tool(mech, text), "tool"


def cmd_urdf(args) -> int:
    """``pmstiff urdf --machine NAME [--param k=v ...]`` or ``--machine FILE.yaml``: write its files."""
    _only_machine_options(args)
    if args.machine in gallery.names():
        paths = gallery.write(args.machine, args.out, **gallery.parse_params(args.machine, args.param or []))
    else:
        if args.param:
            raise InputError(f"--param is for gallery machines ({', '.join(gallery.names())}), "
                             f"not for the file {args.machine!r}")
        paths = write_files(gallery.resolve(args.machine), args.out)
    for p in paths:
        print(f"wrote {p}")
    return 0


def write_files(mech, out_dir: str | Path) -> tuple[Path, Path]:
    """Copy a machine's URDF and YAML into ``out_dir`` (the YAML's ``urdf`` key then resolves).

    Raises:
        InputError: the description was not loaded from files.
    """
    d = mech.description
    src_yaml, src_urdf = Path(d.source), Path(d.urdf_source)
    if not (src_yaml.is_file() and src_urdf.is_file()):
        raise InputError(f"machine {mech.name!r}: its description was not loaded from files; nothing to copy")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    dst_urdf, dst_yaml = out / src_urdf.name, out / src_yaml.name
    if dst_urdf.resolve() != src_urdf.resolve():
        shutil.copyfile(src_urdf, dst_urdf)
    if dst_yaml.resolve() != src_yaml.resolve():
        shutil.copyfile(src_yaml, dst_yaml)
    return dst_urdf, dst_yaml


def _cmd_check(args) -> int:
    """Print the summary; exit status 1 when the home pose does not assemble (the summary says why)."""
    if (args.file is None) == (args.machine is None):
        raise InputError("check: expected the machine once, as FILE.yaml or --machine FILE.yaml (or a gallery id)")
    spec = args.file if args.file is not None else args.machine
    mech = load(spec, args.urdf) if args.urdf else resolve(spec)
    print(mech.summary(), end="")
    try:
        _ = mech.home                                   # cached: the summary assembled it already
    except PmStiffError:
        return 1
    return 0


def register(sub) -> None:
    """Add ``pmstiff check FILE.yaml``."""
    p = sub.add_parser("check", help="load a machine description and print what it means")
    p.add_argument("file", metavar="FILE.yaml", nargs="?",
                   help="the YAML sidecar (docs/format.md) or a gallery machine id")
    p.add_argument("--machine", metavar="FILE.yaml", help="the same, as the other commands take it")
    p.add_argument("--urdf", metavar="FILE.urdf", help="the URDF, when the YAML has no `urdf` key")
    p.set_defaults(func=_cmd_check)
