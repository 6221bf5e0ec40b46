"""Where to put the path (docs/path.md 5): :func:`place_path` behind ``Mechanism.place_path``.

A placement is a rigid move of the whole path: an offset added to some of its task coordinates, each
within given bounds. Its cost is the worst (or the mean) tool translation error along the path
(:func:`pmstiff.core.machining.path.path_error`, linear); a placement with a point out of reach or singular is not
allowed. The search evaluates a grid over the bounds in one batch, then refines the best grid point by a
compass search (steps along each offset, halved when no step improves) inside the bounds.
"""

from __future__ import annotations

import numbers
import warnings
from dataclasses import dataclass

import numpy as np

from ...errors import InputError, PmStiffWarning, UnreachablePoseError
from . import path_input
from .path import PathError, check_finite, path_error

MEASURES = ("max", "mean")
#: Most placements of the grid (each is a whole path through the batched assembly).
MAX_GRID = 10000


@dataclass(frozen=True)
class Placement:
    """The best placement found and what it gives.

    Attributes:
        offset: ``{coordinate: value}`` the offset of each searched task coordinate (m | rad).
        error: the cost there (m): the worst or mean tool translation error along the path.
        measure: ``"max"`` or ``"mean"``.
        table: the :class:`pmstiff.core.machining.path.PathError` of the path at that placement.
        grid: ``{coordinate: (n,)}`` the grid's values of each offset.
        grid_error: ``(n, n, ...)`` the cost at each grid placement (one axis per coordinate, in the order
            of ``grid``; NaN where a point is out of reach or singular): the error against placement.
        evaluations: placements evaluated in all.
    """

    offset: dict
    error: float
    measure: str
    table: PathError
    grid: dict
    grid_error: np.ndarray
    evaluations: int


def _bounds(mech, over) -> dict:
    if not isinstance(over, dict) or not over:
        raise InputError(f"over = {over!r}: expected {{task coordinate: (low, high)}} offsets (m | rad) for some of "
                         f"{list(mech.task_coordinates)}")
    out = {}
    for c, b in over.items():
        if c not in mech.task_coordinates:
            raise InputError(f"over: {c!r} is not a task coordinate; expected some of {list(mech.task_coordinates)}")
        # a str iterates to characters ('01' -> 0, 1) and bools are ints: neither is a pair of offsets
        pair = list(b) if isinstance(b, (tuple, list, np.ndarray)) else []
        if len(pair) != 2 or any(isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real) for v in pair):
            raise InputError(f"over[{c!r}] = {b!r}: expected (low, high) offsets, two numbers (m | rad)")
        lo, hi = (float(v) for v in pair)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            raise InputError(f"over[{c!r}] = {b!r}: expected finite low <= high")
        out[c] = (lo, hi)
    return out


def place_path(mech, path, wrenches, over, gravity=None, at: str = "tool", measure: str = "max",
               grid: int = 5, refine: int = 6) -> Placement:
    """:meth:`pmstiff.Mechanism.place_path`."""
    if measure not in MEASURES:
        raise InputError(f"measure = {measure!r}: expected 'max' or 'mean'")
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 2:
        raise InputError(f"grid = {grid!r}: expected an integer >= 2 (values per offset)")
    if isinstance(refine, bool) or not isinstance(refine, (int, np.integer)) or refine < 0:
        raise InputError(f"refine = {refine!r}: expected an integer >= 0 (halvings of the local search's step)")
    bounds = _bounds(mech, over)
    if grid ** len(bounds) > MAX_GRID:
        raise InputError(f"grid = {grid} over {len(bounds)} offsets is {grid ** len(bounds)} placements; expected at "
                         f"most {MAX_GRID} (fewer values per offset: the local search refines the best)")
    task, w = path_input.read(mech, path, wrenches)
    check_finite(mech, task)
    n = len(w)
    names = list(bounds)

    def costs(offsets: np.ndarray) -> np.ndarray:
        """``(P,)`` the cost of each placement ``(P, len(names))`` in one batch."""
        moved = {c: np.tile(task[c], len(offsets)) for c in task}
        for k, c in enumerate(names):
            moved[c] = moved[c] + np.repeat(offsets[:, k], n)
        with warnings.catch_warnings():      # a trial placement's words (joints past their limits, ...): the
            warnings.simplefilter("ignore", PmStiffWarning)       # placement found says its own at the end
            e = path_error(mech, moved, np.tile(w, (len(offsets), 1)), gravity, False, at, "nan")
        err = np.linalg.norm(e.translation, axis=1).reshape(len(offsets), n)
        ok = e.valid.reshape(len(offsets), n).all(1)
        c = err.max(1) if measure == "max" else err.mean(1)
        return np.where(ok, c, np.nan)

    axes = {c: np.linspace(lo, hi, grid) for c, (lo, hi) in bounds.items()}
    mesh = np.stack(np.meshgrid(*axes.values(), indexing="ij"), -1).reshape(-1, len(names))
    grid_cost = costs(mesh)
    evaluations = len(mesh)
    if np.isnan(grid_cost).all():
        raise UnreachablePoseError(f"{mech.name}: no placement of the grid over {bounds} keeps every path point "
                                   "reachable and away from singularities; expected bounds inside the workspace")
    best = int(np.nanargmin(grid_cost))
    x, fx = mesh[best].copy(), float(grid_cost[best])
    lo = np.array([b[0] for b in bounds.values()])
    hi = np.array([b[1] for b in bounds.values()])
    step = (hi - lo) / (grid - 1)
    for _ in range(refine + 1):
        while True:
            trial = []
            for k in range(len(names)):
                for s in (-1.0, 1.0):
                    t = x.copy()
                    t[k] = np.clip(t[k] + s * step[k], lo[k], hi[k])
                    if t[k] != x[k]:
                        trial.append(t)
            if not trial:
                break
            trial = np.array(trial)
            tc = costs(trial)
            evaluations += len(trial)
            if np.isnan(tc).all() or np.nanmin(tc) >= fx:
                break
            k = int(np.nanargmin(tc))
            x, fx = trial[k], float(tc[k])
        step = step / 2
    offset = {c: float(x[k]) for k, c in enumerate(names)}
    moved = {c: task[c] + offset.get(c, 0.0) for c in task}
    table = path_error(mech, moved, w, gravity, False, at, "nan")
    return Placement(offset, fx, measure, table, axes, grid_cost.reshape((grid,) * len(names)), evaluations)
