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
ORDER = 3                 # an extrapolated start: a polynomial through up to this many solved poses of its chain,
COLLINEAR = 1e-3          # those on the chain's line within this fraction of a step, spaced 0.5-2 times apart,
FAR = 2.0                 # for a pose at most this many steps on (farther: the secant of the last two)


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

    def wave(self, done: np.ndarray, solved: np.ndarray, reach: float) -> np.ndarray:
        """The next wave (ascending) among the unsolved poses (not ``done``): those within ``reach`` × the
        smallest distance and within that distance + (``reach`` − 1) × the poses' spacing (a gap in the
        poses), the nearest only (and its ties) before any is solved (a start far from the poses: they
        start from the nearest)."""
        any_solved = bool(solved.any())
        wave, exact = _next_wave(self.d, done, any_solved, reach, self.radius, self.step)
        if exact:
            return wave
        left, solved_idx = np.flatnonzero(~done), np.flatnonzero(solved)       # beyond the exact distances
        dn, kn = cKDTree(self.Y[solved_idx]).query(self.Y[left])
        closer = dn < self.d[left]
        self.d[left[closer]], self.src[left[closer]] = dn[closer], solved_idx[kn[closer]]
        dmin = self.d[left].min()
        if dmin * reach + 1e-12 >= self.radius:
            self._neighbours(1.25 * (dmin * reach + 1e-12))
        return _next_wave(self.d, done, any_solved, reach, np.inf, self.step)[0]

    def update(self, new: np.ndarray, done: np.ndarray) -> None:
        """Newly solved poses ``new`` (ascending) update their unsolved neighbours."""
        _update_front(self.Y, new.astype(np.int64), self.first, self.nbr, done, self.d, self.src)


@numba.njit(cache=True)
def _next_wave(d, done, any_solved, reach, radius, step):
    """(the wave of :meth:`_Front.wave`, True), or (no poses, False) where that wave would reach
    ``radius`` (the distances beyond it are not exact yet)."""
    dmin = np.inf
    for i in range(len(d)):
        if not done[i] and d[i] < dmin:
            dmin = d[i]
    if any_solved:
        if dmin * reach + 1e-12 >= radius:
            return np.zeros(0, np.int64), False
        band = min(dmin * reach, dmin + (reach - 1.0) * step)
    else:
        band = dmin * (1.0 + 1e-9)
    n = 0
    for i in range(len(d)):
        if not done[i] and d[i] <= band + 1e-12:
            n += 1
    wave = np.empty(n, np.int64)
    n = 0
    for i in range(len(d)):
        if not done[i] and d[i] <= band + 1e-12:
            wave[n] = i
            n += 1
    return wave, True


@numba.njit(cache=True)
def _straight(Y, wave, src):
    """(positions in ``wave``, α): the poses whose source s continues its own source's step in a straight
    line, α times as far (Y_i − Y_s within a tenth of its length of α·(Y_s − Y_ss), α > 0)."""
    k = np.empty(len(wave), np.int64)
    alpha = np.empty(len(wave))
    n = 0
    for t in range(len(wave)):
        i = wave[t]
        s = src[i]
        if s < 0 or src[s] < 0:
            continue
        ss = src[s]
        so = st = 0.0
        for c in range(Y.shape[1]):
            step, off = Y[s, c] - Y[ss, c], Y[i, c] - Y[s, c]
            so += off * step
            st += step * step
        a = so / max(st, 1e-300)
        if not a > 0:
            continue
        r2 = o2 = 0.0
        for c in range(Y.shape[1]):
            step, off = Y[s, c] - Y[ss, c], Y[i, c] - Y[s, c]
            e = off - a * step
            r2 += e * e
            o2 += off * off
        if np.sqrt(r2) <= 0.1 * np.sqrt(o2):
            k[n], alpha[n] = t, a
            n += 1
    return k[:n], alpha[:n]


@numba.njit(cache=True)
def _extrapolation(Y, idx, src, alpha):
    """(chain ``(n, ORDER)``, c ``(n, ORDER)``): the start of pose ``idx[r]``, α = ``alpha[r]`` steps on from its
    source s along the line of s's own step (:func:`_straight`), is q_s ⊕ Σ_j c_j·(q_j ⊖ q_s) over the poses
    ``chain[r]``: s's source, its source's source, … while each continues the line (within :data:`COLLINEAR`
    of a step, 0.5-2 times as long as the next), up to :data:`ORDER` of them where α ≤ :data:`FAR`. c are
    the Lagrange weights at α of the poses' positions along the line (s at 0, s's source at −1): −α for the
    secant alone, an error of order h^(k+1) through k poses. Unused entries: s itself, weight 0."""
    n = len(idx)
    chain = np.empty((n, ORDER), np.int64)
    coef = np.zeros((n, ORDER))
    pts = np.empty(ORDER + 1, np.int64)
    t = np.empty(ORDER + 1)
    for r in range(n):
        a = alpha[r]
        pts[0] = s = src[idx[r]]
        pts[1] = src[s]
        t[0], t[1] = 0.0, -1.0
        deg = 1
        while deg < ORDER and a <= FAR:
            nxt = src[pts[deg]]
            if nxt < 0:
                break
            so = st = 0.0
            for c in range(Y.shape[1]):
                step, prior = Y[pts[deg - 1], c] - Y[pts[deg], c], Y[pts[deg], c] - Y[nxt, c]
                so += prior * step
                st += step * step
            b = so / max(st, 1e-300)
            if not 0.5 < b < 2.0:
                break
            e2 = p2 = 0.0
            for c in range(Y.shape[1]):
                step, prior = Y[pts[deg - 1], c] - Y[pts[deg], c], Y[pts[deg], c] - Y[nxt, c]
                e2 += (prior - b * step) ** 2
                p2 += prior * prior
            if np.sqrt(e2) > COLLINEAR * np.sqrt(p2):
                break
            deg += 1
            pts[deg] = nxt
            t[deg] = t[deg - 1] - b * (t[deg - 2] - t[deg - 1])
        for j in range(ORDER):
            chain[r, j] = pts[j + 1] if j < deg else s
        for j in range(1, deg + 1):
            w = 1.0
            for i in range(deg + 1):
                if i != j:
                    w *= (a - t[i]) / (t[j] - t[i])
            coef[r, j - 1] = w
    return chain, coef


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
                 linear: bool = False, on_wave=None, reach: float = WAVE_REACH, far=None):
    """Solve the poses ``X`` ``(N, d)`` in waves from ``start_q`` ``(nq,)``, whose values are ``start_x``.

    ``solve_wave(idx, Q0)`` closes the loops of poses ``idx`` from ``Q0`` ``(len(idx), nq)`` and
    returns (Q, converged). ``linear``: a pose that continues its source's own step in a straight line,
    α times as far, starts from the polynomial through the solved poses of that line
    (:func:`_extrapolation`: q_s − α·(q_ss − q_s) from two, an error of order h² instead of h; through
    four on a grid's line, h⁴, where a Newton step lands below the tolerance and needs no polishing);
    ``True`` where configurations add (nq = nv), else a function ``(Q_s, Q_chain, c)`` → the extrapolated
    configurations on the joints' groups, q_s ⊕ Σ_j c_j·(q_j ⊖ q_s) (``Q_chain`` ``(n, ORDER, nq)``);
    ``False``: each pose starts from its source. Returns (Q ``(N, nq)``, solved ``(N,)``,
    source ``(N,)``: the pose each started from, −1 for the start configuration). ``on_wave(done, N)``
    runs after each wave (poses tried so far, solved or not): a progress bar. ``reach``: a wave is the
    unsolved poses within ``reach`` × the nearest unsolved pose's distance to a solved one. ``far``:
    (step, ``solve_far(idx, Q_src, X_src)`` → (Q, converged)): the poses of a wave more than ``step`` from
    their sources (the start configuration included) are solved by it from their sources' configurations
    and values (in steps along the line), not with the others: a start that far may land a pose on
    another assembly branch.
    """
    N = len(X)
    Y = X * weights
    Q = np.full((N, len(start_q)), np.nan)
    solved, done = np.zeros(N, bool), np.zeros(N, bool)
    d = np.linalg.norm(Y - start_x * weights, axis=1)
    src = np.full(N, -1, np.int64)
    front = _Front(Y, d, src, reach)
    n_done = 0
    while n_done < N:
        wave = front.wave(done, solved, reach)
        starts = src[wave]
        Q0 = np.where((starts < 0)[:, None], start_q[None], Q[np.maximum(starts, 0)])
        if linear:
            k, a = _straight(front.Y, wave, src)
            if k.size:
                chain, c = _extrapolation(front.Y, wave[k], src, a)
                Qs, Qc = Q[starts[k]], Q[chain]
                Q0[k] = Qs + np.einsum("nj,njq->nq", c, Qc - Qs[:, None]) if linear is True else linear(Qs, Qc, c)
        if far is None:
            Qw, ok = solve_wave(wave, Q0)
        else:
            Qw, ok = np.empty_like(Q0), np.zeros(len(wave), bool)
            alone = front.d[wave] > far[0]
            near, away = np.flatnonzero(~alone), np.flatnonzero(alone)
            if near.size:
                Qw[near], ok[near] = solve_wave(wave[near], Q0[near])
            if away.size:
                s = starts[away]
                Q_src = np.where((s < 0)[:, None], start_q[None], Q[np.maximum(s, 0)])
                X_src = np.where((s < 0)[:, None], start_x[None], X[np.maximum(s, 0)])
                Qw[away], ok[away] = far[1](wave[away], Q_src, X_src)
        good = wave[ok]
        Q[good] = Qw[ok]
        solved[good], done[wave] = True, True
        n_done += len(wave)
        if on_wave is not None:
            on_wave(n_done, N)
        if good.size and n_done < N:
            front.update(good, done)
    return Q, solved, src
