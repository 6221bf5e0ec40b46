"""Design × workspace sweeps of κ: designs × heights × (β, γ) grids, in chunks, on any scheduler.

A sweep is a list of tasks, one per (design, block of heights), each small enough
(:data:`TASK_POSES`) to bound memory and to spread over a cluster. A task calls
the machine's :class:`Evaluator` and returns κ and its cause code on its block
plus the block's worst compliance; the sweep writes each block into place and
reduces per design in a fixed order, so the result is bit-identical whatever
the scheduler (:mod:`.cluster`).

Plugging in another machine: give :func:`sweep` an ``Evaluator`` whose
``evaluate(design, z, a, b, wrench)`` returns ``(kappa, cause, ct, cr)`` on the
grid ``(nz, na, nb)`` — κ (J⁻¹, NaN where not valid), cause (int8: 0 valid, 1
unreachable, 2 singular) and the largest eigenvalue of the translational (m/N)
and rotational (rad/(N·m)) compliance blocks per height ``(nz,)`` — and whose
``fields(design)`` gives the design's scalar fields. An evaluator may return a fifth array, the
lowest natural frequency (Hz, NaN where not valid) on the grid: the dataset then holds it as
``frequency`` with its per-design minimum ``frequency_min`` (``gallery_evaluator(...,
frequency=True)``). The grid axes a and b are
two orientation angles (rad; ``axes = ("beta", "gamma")``, the default) or two
horizontal offsets (m, ``axis_unit = "m"``, e.g. x and y of a translational
machine), symmetric about 0.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from .. import __version__
from ..checks import flag
from ..core.spatial.screws import check_wrench
from ..core.stiffness.conditioning import SINGULAR_CONDITION
from ..errors import InputError
from ..machines.upr_pru.design import Design
from ..machines.upr_pru.workspace import grid_axis_deg, grid_size
from .cluster import check_scheduler, run

#: Poses per task: a task's block of results is about 9 bytes per pose (~20 MB).
TASK_POSES = 2_000_000
#: Largest sweep held in memory (poses): κ (8 bytes) and cause (1 byte) each, ~1.4 GB.
MAX_SWEEP_POSES = 150_000_000
CAUSES = ("valid", "unreachable", "singular")


@dataclass(frozen=True)
class Evaluator:
    """How one machine family is evaluated on a grid; see the module docstring.

    Attributes:
        machine: a name for the dataset's attributes.
        evaluate: ``(design, z (nz,), beta (nb,), gamma (ng,), wrench (6,))`` →
            ``(kappa (nz, nb, ng), cause (nz, nb, ng) int8, ct (nz,), cr (nz,))``; SI.
        fields: ``design`` → dict of scalar fields (numbers or strings) for coordinates.
        digest: ``design`` → a short string naming the design.
        axes: the names of the two grid axes (the dataset's dimensions after z).
        axis_unit: ``"deg"`` (angles: :func:`sweep`'s ``step_deg``/``limit_deg``, passed
            to ``evaluate`` in rad) or ``"m"`` (lengths: ``step_m``/``limit_m``).
        positive_heights: heights must be above 0 (False for a machine whose platform
            hangs below its base frame's origin, such as the Delta).
    """

    machine: str
    evaluate: Callable[..., tuple]
    fields: Callable[[Any], dict]
    digest: Callable[[Any], str]
    axes: tuple[str, str] = ("beta", "gamma")
    axis_unit: str = "deg"
    positive_heights: bool = True


def _upr_pru_evaluate(design, z, beta, gamma, wrench):
    from ..machines.upr_pru import batch  # deferred: numba
    r = batch.kappa_grid(design, z, beta, gamma, wrench, compliance=True)
    return r.kappa, r.cause, _nanmax_rows(r.compliance_t), _nanmax_rows(r.compliance_r)


def _nanmax_rows(a: np.ndarray) -> np.ndarray:
    """max over all but the first axis, ignoring NaN; NaN for an all-NaN row (no warning)."""
    flat = a.reshape(a.shape[0], -1)
    ok = np.isfinite(flat).any(1)
    out = np.full(a.shape[0], np.nan)
    out[ok] = np.max(np.where(np.isfinite(flat[ok]), flat[ok], -np.inf), axis=1)
    return out


def _upr_pru_fields(design) -> dict:
    d = design.to_dict()
    d.setdefault("shear_coefficient", math.nan)
    z0, z1 = d.pop("z_range")
    d.update(z_min=z0, z_max=z1)
    return d


#: The paper's 2UPR–2PRU on its compiled closed forms (:func:`batch.kappa_grid`).
UPR_PRU = Evaluator("2UPR-2PRU", _upr_pru_evaluate, _upr_pru_fields, lambda d: d.digest())


def evaluator_for(design) -> Evaluator:
    """The evaluator of a design's machine (today: the 2UPR–2PRU ``Design``).

    Raises:
        InputError: a design of no known machine.
    """
    if isinstance(design, Design):
        return UPR_PRU
    raise InputError(f"design {design!r}: expected a pmstiff Design (or pass evaluator=)")


def _task(evaluator: Evaluator, design, z, beta, gamma, wrench):
    return evaluator.evaluate(design, z, beta, gamma, wrench)


def plan(n_designs: int, n_z: int, n_orient: int, task_poses: int = TASK_POSES) -> list[tuple[int, slice]]:
    """The sweep's tasks: (design index, slice of heights), in a fixed order."""
    per = max(1, task_poses // max(1, n_orient))
    return [(i, slice(s, min(n_z, s + per))) for i in range(n_designs) for s in range(0, n_z, per)]


def _heights(heights, positive: bool) -> np.ndarray:
    try:
        z = np.atleast_1d(np.asarray(heights, dtype=float))
    except (TypeError, ValueError):
        raise InputError(f"heights = {heights!r}: expected heights in m") from None
    if z.ndim != 1 or z.size == 0 or not (np.isfinite(z) & ((z > 0) | (not positive))).all():
        kind = "positive heights" if positive else "finite heights"
        raise InputError(f"heights = {heights!r}: expected a non-empty 1-D array of {kind} (m)")
    return z


def _grid_axis(ev: Evaluator, step_deg, limit_deg, step_m, limit_m) -> tuple[int, Callable[[], np.ndarray]]:
    """(points per axis, a function giving the axis in the evaluator's unit); nothing allocated yet."""
    if ev.axis_unit not in ("deg", "m"):
        raise InputError(f"Evaluator {ev.machine!r}: axis_unit = {ev.axis_unit!r}: expected 'deg' or 'm'")
    if ev.axis_unit == "deg":
        return grid_size(step_deg, limit_deg), lambda: grid_axis_deg(step_deg, limit_deg)
    if step_m is None or limit_m is None:
        raise InputError(f"{ev.machine}: its grid axes {ev.axes[0]}, {ev.axes[1]} are "
                         "lengths: expected step_m and limit_m (m)")
    for name, v in (("step_m", step_m), ("limit_m", limit_m)):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not (math.isfinite(v) and v > 0):
            raise InputError(f"{name} = {v!r}: expected a positive length in m")
    n = int(math.floor(limit_m / step_m + 1e-9))
    return 2 * n + 1, lambda: np.round(np.arange(-n, n + 1) * float(step_m), 12)


def sweep(designs, heights, wrench, step_deg: float = 1.0, limit_deg: float = 40.0,
          scheduler=None, progress: bool = False, evaluator: Evaluator | None = None,
          task_poses: int = TASK_POSES, step_m: float | None = None, limit_m: float | None = None):
    """κ of every design over heights × β × γ ∈ [−limit, limit]² (paper Section 4).

    Or over heights × the evaluator's two grid axes (``Evaluator.axes``): the same
    for lengths, with ``step_m``/``limit_m``.

    Args:
        designs: a sequence of designs (``Design``), or one.
        heights: heights of o (m), ``(nz,)``.
        wrench: W_M at o, base axes (N, N·m), ``(6,)``.
        step_deg, limit_deg: orientation grid step and half-range (deg).
        scheduler: None (this process, every core), ``"local"`` (an embedded Dask
            LocalCluster) or ``"tcp://host:port"`` (an existing Dask scheduler).
        progress: a tqdm bar over the tasks.
        evaluator: the machine's evaluator; default from the designs' type.
        task_poses: poses per task (the unit of distribution).
        step_m, limit_m: grid step and half-range (m) of an evaluator whose axes are lengths.

    Returns:
        ``xarray.Dataset`` with ``kappa`` (design, z, beta, gamma) in J⁻¹, NaN where
        ``cause`` (int8: 0 valid, 1 unreachable, 2 singular) is not 0; per design
        ``kappa_mean``, ``kappa_min``, ``kappa_max`` over the valid poses,
        ``compliance_t_max`` (m/N) and ``compliance_r_max`` (rad/(N·m)), the largest
        eigenvalues of C_M's translational and rotational blocks over the poses,
        ``reachable_fraction`` and ``valid_fraction``; the design fields and
        ``digest`` as coordinates on ``design``. β and γ in deg, z in m (the grid
        dimensions are named after ``Evaluator.axes``, in its ``axis_unit``). With an evaluator
        that gives it, ``frequency`` (design, z, a, b), the lowest natural frequency (Hz), and
        ``frequency_min`` per design.

    Raises:
        InputError: bad designs, heights, grid, wrench, scheduler or ``progress`` (True or False), or a sweep above
            :data:`MAX_SWEEP_POSES` poses (refused before any allocation).
    """
    designs = list(designs) if isinstance(designs, (list, tuple)) else [designs]
    if not designs:
        raise InputError("designs = []: expected at least one design")
    if evaluator is not None and not all(hasattr(evaluator, a) for a in ("evaluate", "axes", "fields", "digest")):
        raise InputError(f"evaluator = {evaluator!r:.60}: expected an Evaluator, e.g. "
                         "pmstiff.explore.gallery_sweep.gallery_evaluator(NAME) for a gallery machine")
    if isinstance(task_poses, bool) or not isinstance(task_poses, (int, np.integer)) or task_poses < 1:
        raise InputError(f"task_poses = {task_poses!r}: expected a positive integer (poses per task)")
    progress = flag(progress, "progress")
    ev = evaluator or evaluator_for(designs[0])
    if evaluator is None:
        for d in designs:
            if evaluator_for(d) is not ev:
                raise InputError(f"design {d!r}: every design of a sweep must be of one machine")
    w = check_wrench(wrench)
    if w.shape != (6,) or not np.any(w):
        raise InputError(f"wrench {w.tolist()}: expected one non-zero load of 6 numbers")
    check_scheduler(scheduler)
    z = _heights(heights, ev.positive_heights)
    n_axis, make_axis = _grid_axis(ev, step_deg, limit_deg, step_m, limit_m)
    shape = (len(designs), z.size, n_axis, n_axis)
    total = math.prod(shape)
    if total > MAX_SWEEP_POSES:
        raise InputError(f"sweep of {len(designs)} designs × {z.size} heights × {n_axis} × {n_axis} "
                         f"grid points = {float(total):.3g} poses: expected at most {MAX_SWEEP_POSES:.3g} "
                         "(fewer designs or heights, or a coarser step)")
    ang = make_axis()
    rad = np.radians(ang) if ev.axis_unit == "deg" else ang
    kappa = np.empty(shape)
    cause = np.empty(shape, np.int8)
    ct = np.empty(shape[:2])
    cr = np.empty(shape[:2])
    tasks = plan(len(designs), z.size, ang.size**2, task_poses)
    args = [(ev, designs[i], z[zs], rad, rad, w) for i, zs in tasks]
    freq = None
    for t, out in run(_task, args, scheduler, progress, desc="sweep"):
        i, zs = tasks[t]
        kappa[i, zs], cause[i, zs], ct[i, zs], cr[i, zs] = out[:4]
        if len(out) > 4:
            freq = np.full(shape, np.nan) if freq is None else freq
            freq[i, zs] = out[4]
    grid = {"step_deg": float(step_deg), "limit_deg": float(limit_deg)} if ev.axis_unit == "deg" else \
        {"step_m": float(step_m), "limit_m": float(limit_m)}
    ds = _dataset(ev, designs, z, ang, w, grid, kappa, cause, ct, cr)
    if freq is not None:
        ds["frequency"] = (ds.kappa.dims, freq, {"units": "Hz", "long_name": "lowest natural frequency",
                                                 "note": "NaN where cause != 0"})
        low = [float(np.nanmin(f)) if np.isfinite(f).any() else np.nan for f in freq]
        ds["frequency_min"] = ("design", np.array(low), {"units": "Hz"})
    return ds


def _reduce(kappa: np.ndarray, cause: np.ndarray, ct: np.ndarray, cr: np.ndarray) -> dict:
    """Per-design indices, row by row in a fixed order (bounded temporaries, same bits everywhere)."""
    nd, nz = kappa.shape[:2]
    out = {k: np.full(nd, np.nan) for k in ("kappa_mean", "kappa_min", "kappa_max", "compliance_t_max",
                                           "compliance_r_max", "reachable_fraction", "valid_fraction")}
    per_row = kappa[0, 0].size
    for i in range(nd):
        s, n, lo, hi, reach = 0.0, 0, np.inf, -np.inf, 0
        for j in range(nz):
            c = cause[i, j]
            ok = c == 0
            m = int(ok.sum())
            reach += per_row - int((c == 1).sum())
            if m:
                v = kappa[i, j][ok]
                s += float(np.sum(v))
                n += m
                lo, hi = min(lo, float(v.min())), max(hi, float(v.max()))
        if n:
            out["kappa_mean"][i], out["kappa_min"][i], out["kappa_max"][i] = s / n, lo, hi
        for key, a in (("compliance_t_max", ct), ("compliance_r_max", cr)):
            row = a[i][np.isfinite(a[i])]
            if row.size:
                out[key][i] = float(row.max())
        out["reachable_fraction"][i] = reach / (nz * per_row)
        out["valid_fraction"][i] = n / (nz * per_row)
    return out


def _dataset(ev: Evaluator, designs: Sequence, z, ang, w, grid: dict, kappa, cause, ct, cr):
    try:
        import xarray as xr  # deferred: xarray (extra)
    except ImportError as exc:  # pragma: no cover - the explore extra is installed in CI
        raise ImportError("sweeps need xarray: pip install 'pmstiff[explore]'") from exc
    a, b = ev.axes
    dims = ("design", "z", a, b)
    fields = [ev.fields(d) for d in designs]
    coords: dict = {"design": np.arange(len(designs)), "z": ("z", z, {"units": "m"}),
                    a: (a, ang, {"units": ev.axis_unit}), b: (b, ang, {"units": ev.axis_unit}),
                    "digest": ("design", [ev.digest(d) for d in designs])}
    for key in dict.fromkeys(k for f in fields for k in f):       # every design's fields, first seen first
        vals = [f.get(key) for f in fields]
        if any(isinstance(v, str) for v in vals):
            coords[key] = ("design", np.array(["" if v is None else str(v) for v in vals], dtype=str))
        else:                                        # a field a design leaves unset (None, absent): NaN
            coords[key] = ("design", np.array([np.nan if v is None else float(v) for v in vals], float))
    red = _reduce(kappa, cause, ct, cr)
    units = {"kappa_mean": "J-1", "kappa_min": "J-1", "kappa_max": "J-1", "compliance_t_max": "m/N",
             "compliance_r_max": "rad/(N m)", "reachable_fraction": "1", "valid_fraction": "1"}
    data = {"kappa": (dims, kappa, {"units": "J-1", "long_name": "stiffness index (paper Eq. 22)",
                                    "note": "NaN where cause != 0"}),
            "cause": (dims, cause, {"flag_values": np.array([0, 1, 2], np.int8),
                                    "flag_meanings": " ".join(CAUSES)}),
            "compliance_t_max_z": (("design", "z"), ct, {"units": "m/N"}),
            "compliance_r_max_z": (("design", "z"), cr, {"units": "rad/(N m)"})}
    data.update({k: ("design", v, {"units": units[k]}) for k, v in red.items()})
    return xr.Dataset(data, coords=coords, attrs={
        "machine": ev.machine, "wrench_N_Nm": w.tolist(), **grid, "singular_condition": SINGULAR_CONDITION,
        "pmstiff_version": __version__})
