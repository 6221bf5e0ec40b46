"""Command-line pieces for any described machine (``--machine FILE.yaml``, ``pmstiff check``).

Command-line units: mm for lengths, degrees for angles, N and N·m for loads. ``register``
adds ``pmstiff check``; the other functions are what ``deform``, ``map``, ``urdf`` and ``view``
call when they get ``--machine FILE.yaml`` (see :func:`add_machine_argument`).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from .errors import InputError

_ANGLES = ("rx", "ry", "rz")


def add_machine_argument(p) -> None:
    """``--machine FILE.yaml`` (and ``--urdf FILE.urdf`` when the YAML does not name its URDF)."""
    p.add_argument("--machine", metavar="FILE.yaml", help="a machine description (docs/format.md) instead "
                   "of the built-in 2UPR-2PRU")
    p.add_argument("--machine-urdf", metavar="FILE.urdf", help="its URDF, when the YAML has no `urdf` key")


def load(path: str, urdf: str | None = None):
    """The :class:`pmstiff.Mechanism` of a description file. Raises InputError."""
    from .core.mechanism import Mechanism
    return Mechanism.load(path) if urdf is None else Mechanism.load(urdf, path)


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
        out[name] = np.radians(x) if name in _ANGLES else x / 1e3
    expected = list(mech.task_coordinates)
    if set(out) != set(expected):
        raise InputError(f"--task {text!r}: expected a value for each of {expected} "
                         f"(mm for x, y, z; deg for rx, ry, rz), e.g. "
                         + ",".join(f"{c}={0 if c in _ANGLES else 500}" for c in expected))
    return out


def task_in_cli_units(values: dict[str, float]) -> dict[str, float]:
    """``{name: SI}`` → ``{name: mm | deg}`` (plain floats)."""
    return {k: float(np.degrees(v) if k in _ANGLES else v * 1e3) for k, v in values.items()}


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


def kappa_grid(mech, fixed: dict[str, float], axes: tuple[str, str], limit: float, step: float, wrench):
    """κ over two angular task coordinates (rad, ±``limit`` by ``step``), the others ``fixed`` (SI).

    Poses that do not assemble or are singular get NaN. Neighbouring poses start from each
    other (a serpentine walk), so assembly stays on one branch.

    Returns:
        (a, b, kappa): ``(na,)``, ``(nb,)`` rad and ``(na, nb)`` J⁻¹.

    Raises:
        InputError: ``axes`` and ``fixed`` do not cover the task coordinates exactly.
    """
    from .errors import PmStiffError
    if set(fixed) | set(axes) != set(mech.task_coordinates) or set(fixed) & set(axes):
        raise InputError(f"map axes {list(axes)} and fixed {sorted(fixed)}: expected together the task "
                         f"coordinates {list(mech.task_coordinates)}")
    a = np.arange(-limit, limit + step / 2, step)
    b = np.arange(-limit, limit + step / 2, step)
    kappa = np.full((a.size, b.size), np.nan)
    qs, where = [], []
    q0 = None
    for i, ai in enumerate(a):
        for j in (range(b.size) if i % 2 == 0 else reversed(range(b.size))):
            target = dict(fixed, **{axes[0]: ai, axes[1]: b[j]})
            try:
                q0 = mech.assemble(task=target, q0=q0)
            except PmStiffError:
                q0 = None
                continue
            qs.append(q0)
            where.append((i, j))
    if qs:
        k = mech.stiffness_index(np.array(qs), wrench, on_invalid="nan")
        for (i, j), v in zip(where, k):
            kappa[i, j] = v
    return a, b, kappa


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
    mech = load(args.file, args.urdf)
    print(mech.summary(), end="")
    return 0


def register(sub) -> None:
    """Add ``pmstiff check FILE.yaml``."""
    p = sub.add_parser("check", help="load a machine description and print what it means")
    p.add_argument("file", metavar="FILE.yaml", help="the YAML sidecar (docs/format.md)")
    p.add_argument("--urdf", metavar="FILE.urdf", help="the URDF, when the YAML has no `urdf` key")
    p.set_defaults(func=_cmd_check)
