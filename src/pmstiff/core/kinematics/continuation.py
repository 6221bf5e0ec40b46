"""The continuation's schedule: which poses of a batch to solve next, and from which solved pose.

Poses are taken in waves by their distance to the poses already solved (the task or actuator values
scaled by the machine's size, angles as they are), each starting from its nearest solved pose (the
first wave from the start configuration): a small step from a solved neighbour keeps the assembly
branch (docs/format.md section 4). :func:`pmstiff.core.kinematics.batch_assembly.assemble_batch`
closes each wave's loops.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.spatial import cKDTree

WAVE_REACH = 1.5          # a wave: the unsolved poses within this factor of the nearest distance


class _Front:
    """The distance of every unsolved pose to its nearest solved one, kept exact where it matters.

    A wave needs the exact distance only of the poses within ``reach`` × the smallest distance of
    a solved pose; far poses may keep a larger one. So a newly solved pose updates only its
    neighbours within ``radius`` (pairs found once by a k-d tree): every distance up to ``radius``
    is then exact, and a wave that would reach beyond it first recomputes all distances (and
    widens ``radius``). This gives the waves of updating every pose after every wave, in time
    proportional to the poses rather than to poses × waves.
    """

    def __init__(self, Y: np.ndarray, d: np.ndarray, src: np.ndarray, reach: float) -> None:
        self.Y, self.d, self.src = np.ascontiguousarray(Y), d, src
        self.tree = cKDTree(Y)
        nn = self.tree.query(Y[:256], k=2)[0][:, 1] if len(Y) > 1 else np.zeros(1)
        apart = nn[nn > 0]
        self.step = float(np.median(apart)) if apart.size else np.inf   # the spacing of distinct poses
        self._neighbours(1.6 * reach * float(np.median(nn)))     # a grid's wave: within reach × its step

    def _neighbours(self, radius: float) -> None:
        self.radius = radius
        pairs = self.tree.query_pairs(radius, output_type="ndarray") if radius > 0 else np.zeros((0, 2), int)
        self.first, self.nbr = _neighbour_lists(np.ascontiguousarray(pairs, np.int64), len(self.Y))

    def wave(self, left: np.ndarray, reach: float, solved: np.ndarray) -> np.ndarray:
        """The next wave among the unsolved poses ``left``: those within ``reach`` × the smallest distance and
        within that distance + (``reach`` − 1) × the poses' spacing (a gap in the poses), the nearest only
        (and its ties) before any is solved (a start far from the poses: they start from the nearest)."""
        dmin = self.d[left].min()
        if dmin * reach + 1e-12 >= self.radius and solved.any():
            solved_idx = np.flatnonzero(solved)
            dn, kn = cKDTree(self.Y[solved_idx]).query(self.Y[left])
            closer = dn < self.d[left]
            self.d[left[closer]], self.src[left[closer]] = dn[closer], solved_idx[kn[closer]]
            dmin = self.d[left].min()
            if dmin * reach + 1e-12 >= self.radius:
                self._neighbours(2.0 * (dmin * reach + 1e-12))
        band = min(dmin * reach, dmin + (reach - 1.0) * self.step) if solved.any() else dmin * (1.0 + 1e-9)
        return left[self.d[left] <= band + 1e-12]

    def update(self, new: np.ndarray, done: np.ndarray) -> None:
        """Newly solved poses ``new`` (ascending) update their unsolved neighbours."""
        _update_front(self.Y, new.astype(np.int64), self.first, self.nbr, done, self.d, self.src)


@numba.njit(cache=True)
def _neighbour_lists(pairs, n):
    """(first ``(n + 1,)``, neighbours): each pose's neighbours from the pairs ``(P, 2)``, both ways."""
    first = np.zeros(n + 1, np.int64)
    for k in range(pairs.shape[0]):
        first[pairs[k, 0] + 1] += 1
        first[pairs[k, 1] + 1] += 1
    for i in range(n):
        first[i + 1] += first[i]
    fill = first[:-1].copy()
    nbr = np.empty(2 * pairs.shape[0], np.int64)
    for k in range(pairs.shape[0]):
        a, b = pairs[k, 0], pairs[k, 1]
        nbr[fill[a]] = b
        fill[a] += 1
        nbr[fill[b]] = a
        fill[b] += 1
    return first, nbr


@numba.njit(cache=True)
def _update_front(Y, new, first, nbr, done, d, src):
    """d[i], src[i] of each unsolved neighbour i of a new pose j that is closer (on a tie: the first j)."""
    for a in range(len(new)):
        j = new[a]
        for t in range(first[j], first[j + 1]):
            i = nbr[t]
            if done[i]:
                continue
            s = 0.0
            for c in range(Y.shape[1]):
                e = Y[i, c] - Y[j, c]
                s += e * e
            v = np.sqrt(s)
            if v < d[i]:
                d[i], src[i] = v, j


def continuation(X: np.ndarray, start_q: np.ndarray, start_x: np.ndarray, weights: np.ndarray, solve_wave,
                 linear: bool = False, on_wave=None, reach: float = WAVE_REACH):
    """Solve the poses ``X`` ``(N, d)`` in waves from ``start_q`` ``(nq,)``, whose values are ``start_x``.

    ``solve_wave(idx, Q0)`` closes the loops of poses ``idx`` from ``Q0`` ``(len(idx), nq)`` and
    returns (Q, converged). ``linear``: a pose that continues its source's own step in a straight line,
    α times as far, starts from the extrapolation q_s + α·(q_s − q_ss) (an error of order h² instead of
    h: one Newton iteration fewer); ``True`` where configurations add (nq = nv), else a function
    ``(Q_s, Q_ss, α)`` → the extrapolated configurations (on the joints' groups, q_s ⊕ α·(q_s ⊖ q_ss));
    ``False``: each pose starts from its source. Returns (Q ``(N, nq)``, solved ``(N,)``,
    source ``(N,)``: the pose each started from, −1 for the start configuration). ``on_wave(done, N)``
    runs after each wave (poses tried so far, solved or not): a progress bar. ``reach``: a wave is the
    unsolved poses within ``reach`` × the nearest unsolved pose's distance to a solved one.
    """
    N = len(X)
    Y = X * weights
    Q = np.full((N, len(start_q)), np.nan)
    solved, done = np.zeros(N, bool), np.zeros(N, bool)
    d = np.linalg.norm(Y - start_x * weights, axis=1)
    src = np.full(N, -1)
    front = _Front(Y, d, src, reach)
    while not done.all():
        wave = front.wave(np.flatnonzero(~done), reach, solved)
        starts = src[wave]
        Q0 = np.where((starts < 0)[:, None], start_q[None], Q[np.maximum(starts, 0)])
        if linear:
            back = np.where(starts >= 0, src[np.maximum(starts, 0)], -1)
            two = np.flatnonzero(back >= 0)
            if two.size:
                i, s_, ss = wave[two], starts[two], back[two]
                step, off = Y[s_] - Y[ss], Y[i] - Y[s_]
                a = np.einsum("ij,ij->i", off, step) / np.maximum(np.einsum("ij,ij->i", step, step), 1e-300)
                straight = (a > 0) & (np.linalg.norm(off - a[:, None] * step, axis=1)
                                      <= 0.1 * np.linalg.norm(off, axis=1))
                k = two[straight]
                Qs, Qss, a = Q[s_[straight]], Q[ss[straight]], a[straight]
                Q0[k] = Qs + a[:, None] * (Qs - Qss) if linear is True else linear(Qs, Qss, a)
        Qw, ok = solve_wave(wave, Q0)
        Q[wave[ok]] = Qw[ok]
        solved[wave[ok]], done[wave] = True, True
        if on_wave is not None:
            on_wave(int(done.sum()), N)
        if ok.any() and not done.all():
            front.update(wave[ok], done)
    return Q, solved, src
