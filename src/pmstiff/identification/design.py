"""``design_experiment``: which records to measure, chosen greedily for a D-optimal (or O1, O3) design.

Every candidate record (a pose with a wrench) contributes Jᵢᵀ·Jᵢ to the information matrix of the
log-parameters, Jᵢ its rows of the scaled sensitivity matrix ∂(y/σ)/∂log v at the described values.
The greedy choice adds, n times, the candidate that most raises the criterion:

- ``"D"``: log det(JᵀJ), the product of the σᵢ²;
- ``"O1"``: (σ₁⋯σ_L)^(1/L)/√m (Borm and Menq). With every record giving the same number of rows, m is
  fixed by n and O1 ranks sets exactly as D does; it is offered for its name;
- ``"O3"``: σ_L, the smallest singular value (Nahvi).

A small ridge (1e-9 of the largest candidate's trace) lets the first picks be ranked before the matrix
has full rank; it does not enter the reported standard errors.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .fit import RANK_RTOL, SHARE_EXACT, Problem, _noise, observability
from .parameters import parse_parameters
from .records import Records, records

__all__ = ["ExperimentDesign", "design_experiment", "expected_std"]

CRITERIA = ("D", "O1", "O3")


@dataclass(frozen=True)
class ExperimentDesign:
    """The chosen records (a plan: no measurements) and what they promise.

    Attributes:
        index: ``(n,)`` indices into the candidate records (pose-major: pose k with wrench j is k·W + j).
        records: the chosen :class:`~pmstiff.identification.records.Records`.
        parameters: labels; ``start`` ``(L,)`` the described values (SI).
        expected_std: ``(L,)`` σ of each parameter for the chosen set at the stated noise (SI; inf if
            not determined); ``relative``: ``expected_std / start``.
        criterion: ``"D"``, ``"O1"`` or ``"O3"``; ``singular_values`` of the chosen set's scaled
            sensitivity matrix; ``observability`` O1–O5.
    """

    index: np.ndarray
    records: Records
    parameters: tuple[str, ...]
    start: np.ndarray
    expected_std: np.ndarray
    relative: np.ndarray
    criterion: str
    singular_values: np.ndarray
    observability: dict


def expected_std(J: np.ndarray, start: np.ndarray) -> np.ndarray:
    """``(L,)`` σ of the parameters (SI) from a scaled sensitivity matrix ``(rows, L)`` of log-parameters: inf for
    those with a share in a direction the records do not see at all (two springs only in series), as
    :func:`pmstiff.identify` says; the others' from the directions they do see."""
    _, sv, Vt = np.linalg.svd(J, full_matrices=False)
    exact = sv <= RANK_RTOL * max(sv[0], 1e-300)
    std = start * np.sqrt(np.sum((Vt[~exact] / sv[~exact, None]) ** 2, axis=0))
    if exact.any():
        std[np.linalg.norm(Vt[exact], axis=0) > SHARE_EXACT] = np.inf
    return std


def _score(info: np.ndarray, criterion: str) -> float:
    ev = np.linalg.eigvalsh(info)
    if criterion == "O3":
        return float(ev[0])
    return float(np.sum(np.log(np.clip(ev, 1e-300, None))))


def design_experiment(m, candidates, wrenches, parameters, n: int, *, targets=((0.0, 0.0, 0.0),),
                      noise: float = 1e-5, criterion: str = "D") -> ExperimentDesign:
    """Choose ``n`` of the records (every candidate pose with every wrench) to identify ``parameters``.

    Args:
        m: the :class:`pmstiff.Mechanism` (its described values are where the sensitivities are taken).
        candidates: poses: ``(K, nq)`` assembled configurations, or ``{task coordinate: (K,)}`` (m, rad).
        wrenches: ``(W, 6)`` or ``(6,)`` loads at o, base axes (N, N·m).
        parameters: as :func:`pmstiff.identify`.
        n: how many records to choose (at most K·W).
        targets: ``(T, 3)`` target points in the platform frame (m) measured in every record.
        noise: measurement σ (m) for the expected standard errors.
        criterion: ``"D"`` (default), ``"O1"`` or ``"O3"``.

    Raises:
        InputError: bad criterion, n, noise, parameters or poses. UnreachablePoseError: a task pose out of reach.
    """
    if criterion not in CRITERIA:
        raise InputError(f"criterion = {criterion!r}: expected one of {list(CRITERIA)}")
    noise = _noise(noise, "noise")
    if noise is None:
        raise InputError("noise = None: expected the measurements' σ (m) for the expected standard errors")
    params = parse_parameters(m, parameters)
    if isinstance(candidates, dict):
        poses = records(m, task=candidates, wrench=np.zeros(6), targets=targets).q
    elif isinstance(candidates, (str, Path)):
        raise InputError(f"candidates = {str(candidates)!r}: expected configurations (K, nq) or {{task coordinate: "
                         "(K,)}} (read a file with read_records first)")
    else:
        poses = records(m, q=candidates, wrench=np.zeros(6), targets=targets).q
    try:
        w = np.atleast_2d(np.array(wrenches, float))
    except (TypeError, ValueError):
        w = None
    if w is None or np.asarray(wrenches).dtype.kind not in "iuf":
        raise InputError(f"wrenches = {wrenches!r:.60}: expected numbers, (W, 6) or (6,) loads at o (N, N·m)")
    if w.ndim != 2 or w.shape[1] != 6:
        raise InputError(f"wrenches: got shape {w.shape}; expected (W, 6) or (6,) loads at o (N, N·m)")
    K, W = len(poses), len(w)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= K * W:
        raise InputError(f"n = {n!r}: expected an integer from 1 to the {K * W} candidate records")
    cand = records(m, q=np.repeat(poses, W, axis=0), wrench=np.tile(w, (K, 1)), targets=targets)
    prob = Problem(m, cand, params, noise, None)
    start = np.exp(prob.start)
    J = prob.predict(prob.start)[1] / prob.sigma[None, :, None]          # (K·W, rows, L)
    blocks = np.einsum("nrl,nrk->nlk", J, J)
    ridge = 1e-9 * float(np.trace(blocks, axis1=1, axis2=2).max()) * np.eye(len(params))
    info, chosen = ridge.copy(), []
    free = np.ones(len(cand), bool)
    for _ in range(n):
        scores = np.full(len(cand), -np.inf)
        for i in np.flatnonzero(free):
            scores[i] = _score(info + blocks[i], criterion)
        best = int(np.argmax(scores))
        chosen.append(best)
        free[best] = False
        info += blocks[best]
    idx = np.array(chosen)
    Jc = J[idx].reshape(-1, len(params))
    sv = np.linalg.svd(Jc, compute_uv=False)
    std = expected_std(Jc, start)
    return ExperimentDesign(idx, cand.subset(idx), tuple(p.label for p in params), start, std, std / start,
                            criterion, sv, observability(sv, Jc.shape[0]))
