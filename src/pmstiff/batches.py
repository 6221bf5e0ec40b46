"""One pose or a batch: the rule every ``Mechanism`` method follows (STYLE.md, issue 25).

A method takes ``q`` of shape ``(nq,)`` or ``(N, nq)`` and its per-pose loads of shape ``(6,)`` (the
same for every pose) or ``(N, 6)``. For one pose it returns the answer; for a batch, an array with a
leading N where the answer is one quantity, and one record of the same type whose every field has a
leading N where it is a record (:func:`stack`). Methods whose work is batched already (the stiffness
family) do not loop; the others loop over the poses here (:func:`over_poses`).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from .errors import InputError


def over_poses(one, q, *loads, where: str = "q"):
    """``one(q, *loads)`` for one pose ``(nq,)``; for a batch ``(N, nq)`` ``one`` on each row (a load
    ``(6,)`` for every pose or ``(N, 6)`` one per pose) and the answers stacked (:func:`stack`).

    Raises:
        InputError: an empty batch, a load whose rows are not N, a batch of loads for one pose (and what
            ``one`` raises).
    """
    if np.ndim(q) != 2:                                  # one pose, or something ``one`` names as wrong
        one_pose_loads(*loads)
        return one(q, *loads)
    q = np.asarray(q)
    if len(q) == 0:
        raise InputError(f"q of shape {q.shape}: expected one configuration (nq,) or a batch (N, nq) with N ≥ 1")
    n = len(q)
    rows = []
    for load in loads:
        a = None if load is None else np.asarray(load)
        if a is not None and a.ndim == 2 and len(a) != n:
            raise InputError(f"a batch of {len(a)} loads (shape {a.shape}) for {n} configurations: expected one "
                             "load (6,) for all or (N, 6), one per configuration")
        rows.append(a if a is None or a.ndim < 2 else list(a))
    told = []
    try:
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            try:
                answers = [one(q[k], *(r[k] if isinstance(r, list) else r for r in rows)) for k in range(n)]
            finally:
                told = seen[:]
    finally:                                             # told even where a pose raises
        _retell(told)
    return stack(answers)


def one_pose_loads(*loads) -> None:
    """Refuse a batch of loads ``(N, 6)`` for one configuration (a method of one pose would fail inside).

    Raises:
        InputError: a load with two or more dimensions."""
    for load in loads:
        if load is not None and not isinstance(load, str) and np.ndim(load) >= 2:
            raise InputError(f"a batch of loads (shape {np.shape(load)}) for one configuration: expected one load "
                             "(6,), or configurations (N, nq), one per load")


def _retell(told) -> None:
    """The warnings of a batch's poses, each once: one that a pose pointed at this loop (its stack level
    counts the frames of a single pose's call) points at the user's call of the method instead."""
    said = set()
    for w in told:
        key = (str(w.message), w.category, w.filename, w.lineno)
        if key in said:
            continue
        said.add(key)
        if w.filename == __file__:
            warnings.warn(w.message, w.category, stacklevel=4)     # _retell, over_poses, the method, its caller
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno, source=w.source)


def stack(answers: list):
    """The answers of N poses as one: arrays stacked along a new first axis; records (frozen dataclasses)
    as one record of the same type with every field stacked the same way (numbers and arrays as arrays,
    ``None`` where every pose has None, other values as an N-tuple); anything else as an N-tuple."""
    first = answers[0]
    if dataclasses.is_dataclass(first) and not isinstance(first, type):
        return type(first)(**{f.name: _field([getattr(a, f.name) for a in answers])
                              for f in dataclasses.fields(first)})
    return _field(answers)


def _field(values: list):
    if all(v is None for v in values):
        return None
    arrays = [np.asarray(v) for v in values if isinstance(v, (int, float, np.number, np.ndarray))
              and not isinstance(v, bool)]
    if len(arrays) == len(values) and len({a.shape for a in arrays}) == 1:
        return np.stack(arrays)
    if all(isinstance(v, (bool, np.bool_)) for v in values):
        return np.array(values, bool)
    return tuple(values)
