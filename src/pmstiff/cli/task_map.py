"""``pmstiff map --machine``: κ over two task coordinates of a described machine (mm | deg on the command line)."""

from __future__ import annotations

import numpy as np
from tqdm import tqdm

from ..core.spatial.screws import check_wrench
from ..errors import InputError, PmStiffError
from ..io.plots import task_kappa_map
from ..machines.gallery import resolve
from .args import parse_wrench, show_progress
from .machine import (
    _only_machine_options,
    _to_si,
    _unit,
    parse_task,
    pose_words,
    task_doubt,
    task_in_cli_units,
    task_units,
)

#: Most poses of ``pmstiff map --machine`` (each is one Gauss–Newton assembly, about a millisecond).
MAX_MAP_POSES = 40000
#: Poses per batch of κ in :func:`kappa_grid` (a progress bar step; the batch cost per pose is the same).
KAPPA_CHUNK = 1000


def kappa_grid(mech, centre: dict[str, float], axes: tuple[str, str], limit: float, step: float, wrench,
               *, progress: bool = False):
    """κ over two task coordinates around ``centre`` (SI), the others held at their ``centre`` value.

    Each axis runs over centre ± ``limit`` by ``step``, both in SI (rad for rx, ry, rz; m for x, y,
    z). Poses that do not assemble or are singular get NaN. One batched assembly: each pose starts
    from its nearest solved neighbour, so the map stays on home's assembly branch. ``progress``: a
    tqdm bar on stderr over the assembly's waves, then over κ in batches of :data:`KAPPA_CHUNK`.

    Returns:
        (a, b, kappa): axis values ``(na,)``, ``(nb,)`` (SI) and ``(na, nb)`` J⁻¹.

    Raises:
        InputError: ``axes`` are not two distinct task coordinates, ``centre`` does not give every
            task coordinate, or the grid has more than :data:`MAX_MAP_POSES` poses.
    """
    from ..core.kinematics.assembly import assemble_grid  # deferred: pinocchio
    names = list(mech.task_coordinates)
    if len(axes) != 2 or axes[0] == axes[1] or not set(axes) <= set(names):
        raise InputError(f"--axes {','.join(axes)}: expected two different task coordinates of {names}")
    if set(centre) != set(names):
        raise InputError(f"--task: expected a value for each of {names}")
    if not (np.isfinite(limit) and np.isfinite(step) and limit > 0 and step > 0):
        raise InputError(f"--limit {limit:g}, --step {step:g}: expected positive numbers")
    n = int(np.floor(limit / step + 1e-9))
    if (2 * n + 1) ** 2 > MAX_MAP_POSES:
        raise InputError(f"--limit / --step: {(2 * n + 1) ** 2} poses, expected at most {MAX_MAP_POSES} "
                         "(each pose is one closed-loop assembly)")
    offsets = np.arange(-n, n + 1) * step
    a, b = centre[axes[0]] + offsets, centre[axes[1]] + offsets
    kappa = np.full((a.size, b.size), np.nan)
    bar = tqdm(total=a.size * b.size, desc=f"κ map: assembling {mech.name}", unit="pose", disable=not progress)
    with bar:
        def wave(done, _):
            bar.update(done - bar.n)
        qs, where = assemble_grid(mech.linkage, centre, axes, a, b, on_wave=wave)
        bar.reset(total=len(qs))
        bar.set_description(f"κ map: stiffness of {mech.name}")
        k = np.empty(len(qs))
        for start in range(0, len(qs), KAPPA_CHUNK):
            k[start:start + KAPPA_CHUNK] = mech.stiffness_index(qs[start:start + KAPPA_CHUNK], wrench, on_invalid="nan")
            bar.update(min(KAPPA_CHUNK, len(qs) - start))
    for (i, j), v in zip(where, k):
        kappa[i, j] = v
    return a, b, kappa




def _centre_fault(mech, centre: dict, w) -> str:
    """Why the pose ``centre`` (SI) has no κ, in the engine's words (its first line)."""
    try:
        mech.stiffness_index(mech.assemble(task=centre), w)
    except PmStiffError as exc:
        return str(exc).splitlines()[0]
    return "it has one (the grid's step or limit leaves it out)"


def cmd_map(args) -> int:
    """``pmstiff map --machine SPEC [--task ...] --axes a,b --limit L --step S`` (mm | deg; default centre: home)."""
    _only_machine_options(args)
    mech = resolve(args.machine)
    names = list(mech.task_coordinates)
    if args.axes is None:
        raise InputError(f"--machine {args.machine}: give --axes, two of {','.join(names)} (e.g. "
                         f"{names[-2]},{names[-1]}), the map's coordinates around --task (default: the home pose)")
    axes = tuple(a.strip() for a in args.axes.split(","))
    if len(axes) != 2 or not set(axes) <= set(names):
        raise InputError(f"--axes {args.axes!r}: expected two task coordinates of {names}, e.g. {names[-2]},{names[-1]}")
    if _unit(axes[0]) != _unit(axes[1]):
        raise InputError(f"--axes {args.axes!r}: expected two angles or two lengths (one --limit, one --step)")
    w = check_wrench(parse_wrench(args.wrench), nonzero=True)
    if args.task is None:       # home, in the command line's rounding (no 1e-15 deg offsets in the axes)
        centre = {k: _to_si(k, v) for k, v in task_in_cli_units(mech.task_values(mech.home)).items()}
    else:
        centre = parse_task(args.task, mech)
    a, b, kappa = kappa_grid(mech, centre, axes, _to_si(axes[0], args.limit), _to_si(axes[0], args.step), w,
                             progress=show_progress(args))
    if not np.isfinite(kappa).any():
        doubt = task_doubt(mech, centre) if args.task is not None else None
        where = f"--task {args.task}" if args.task is not None else f"around {pose_words(mech, None)}"
        raise InputError(f"{where}: no pose of the grid assembles and is regular"
                         + (f" ({doubt})" if doubt else f"; at its centre: {_centre_fault(mech, centre, w)}"))
    task_kappa_map(mech.name, axes, a, b, kappa, task_in_cli_units(centre), w, args.out)
    print(f"kappa over {axes[0]}, {axes[1]} around {pose_words(mech, args.task)} {task_units(mech)}: "
          f"min {np.nanmin(kappa):.5g}, "
          f"max {np.nanmax(kappa):.5g}, mean {np.nanmean(kappa):.5g} J^-1; "
          f"{int(np.isnan(kappa).sum())} of {kappa.size} poses do not assemble or are singular")
    print(f"wrote {args.out}")
    return 0


