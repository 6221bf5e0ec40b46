"""The continuation's schedule (:func:`pmstiff.core.kinematics.continuation.continuation`) on a stand-in solver
whose configurations are a known function of the pose: which poses each wave takes, from where, and the
extrapolated start of a pose that continues its source's step (the secant, or the polynomial through the
poses before it on the line)."""

from __future__ import annotations

import numpy as np

from pmstiff.core.kinematics.continuation import continuation

A = np.array([[2.0, -1.0], [0.5, 3.0], [1.0, 1.0]])       # q = A·x: a linkage whose loops are linear


def _run(X, start_x, reach, linear=True, q_of=lambda x: x @ A.T):
    waves = []

    def solve_wave(idx, Q0):
        waves.append((idx.copy(), Q0.copy()))
        return q_of(X[idx]), np.ones(len(idx), bool)

    Q, solved, src = continuation(X, q_of(start_x[None])[0], start_x, np.ones(X.shape[1]), solve_wave, linear,
                                  reach=reach)
    return Q, solved, src, waves


def test_a_start_far_from_a_path_solves_its_nearest_pose_first():
    """A path on a circle around the start: every pose is about as far from it; the first wave is the nearest
    pose only (it was every pose within 1.5 × its distance: all of them, each from the start)."""
    t = np.linspace(0.0, 2 * np.pi, 400, endpoint=False)
    X = np.column_stack([np.cos(t), np.sin(t)]) * (1.0 + 0.01 * np.cos(3 * t))[:, None]
    Q, solved, src, waves = _run(X, np.zeros(2), reach=1.5, linear=False)
    assert solved.all()
    first = waves[0][0]
    d = np.linalg.norm(X, axis=1)
    assert list(first) == [int(np.argmin(d))]
    assert (src[first] == -1).all() and (src >= 0).sum() == len(X) - 1          # the rest from solved poses


def test_ties_at_the_nearest_distance_share_the_first_wave():
    g = np.linspace(-1.0, 1.0, 4)
    X = np.array([(a, b) for a in g for b in g])                             # no pose at the start (0, 0)
    waves = _run(X, np.zeros(2), reach=1.5, linear=False)[3]
    assert sorted(waves[0][0].tolist()) == sorted(np.flatnonzero(np.isclose(np.abs(X).max(1), 1 / 3)).tolist())


def test_a_pose_along_its_sources_step_starts_from_the_secant():
    """On a straight path, poses k spacings beyond the solved ones start from q_s + α·(q_s − q_ss) with α the
    ratio of the steps: exact for configurations linear in the pose, whatever α."""
    h = 0.01
    X = (np.arange(200) * h)[:, None] * np.array([[1.0, 0.5]])
    Q, solved, src, waves = _run(X, X[0] - np.array([h, h / 2]), reach=10.0)
    extrapolated = beyond = 0
    for idx, Q0 in waves[1:]:
        exact = X[idx] @ A.T
        hit = np.abs(Q0 - exact).max(1) <= 1e-12
        extrapolated += hit.sum()
        two_back = src[src[idx]] >= 0                  # a source with a solved source of its own
        far = np.linalg.norm(X[idx] - X[src[idx]], axis=1) > 1.5 * h
        assert hit[two_back].all()
        beyond += (two_back & far).sum()
    assert extrapolated >= 0.9 * len(X) and beyond >= 0.5 * len(X)              # α ≠ 1 too


def test_a_grids_line_extrapolates_a_cubic_exactly():
    """Poses along a line spaced unevenly (each step 1.1 × the last): where a pose at most two of its source's
    steps on has three solved poses before it on the line, its start is the cubic through them and its
    source, exact for configurations cubic in the pose (the secant's error is of order h²)."""
    s = np.cumsum(0.01 * 1.1 ** np.arange(40))
    X = s[:, None] * np.array([[1.0, -0.5]])

    def cubic(x):
        return np.column_stack([x[:, 0] ** 3, x[:, 0] ** 2 - x[:, 1], 2.0 * x[:, 0] + x[:, 1] ** 3])

    Q, solved, src, waves = _run(X, X[0], reach=1.5, q_of=cubic)
    four_back = 0
    for idx, Q0 in waves[1:]:
        chain = [idx]
        for _ in range(4):
            chain.append(np.where(chain[-1] >= 0, src[np.maximum(chain[-1], 0)], -1))
        s, ss = chain[1], chain[2]
        near = np.linalg.norm(X[idx] - X[s], axis=1) <= 2.0 * np.linalg.norm(X[s] - X[ss], axis=1)
        deep = (chain[4] >= 0) & near
        err = np.abs(Q0 - cubic(X[idx])).max(1)
        assert (err[deep] <= 1e-13 * np.abs(Q).max()).all()
        four_back += deep.sum()
    assert four_back >= len(X) - 6


def test_a_pose_off_its_sources_line_starts_from_the_source():
    """Where the path turns (a right angle), the pose after the corner starts from its source's configuration."""
    h = 0.01
    leg = np.arange(1, 11) * h
    X = np.vstack([np.column_stack([leg, 0 * leg]), np.column_stack([leg[-1] + 0 * leg, leg])])
    Q, solved, src, waves = _run(X, np.zeros(2), reach=1.5)
    corner = 10                                       # the first pose of the second leg
    for idx, Q0 in waves:
        if corner in idx:
            k = int(np.flatnonzero(idx == corner)[0])
            assert np.array_equal(Q0[k], Q[src[corner]])


def test_repeated_poses_do_not_shrink_the_waves():
    """A path whose every point is there three times (a dwell): the spacing that bounds a wave is that of
    distinct poses, so it takes no more waves than the path once (a zero spacing made a wave of each
    distance from the solved poses)."""
    h = 0.01
    X = (np.arange(120) * h)[:, None] * np.array([[1.0, 0.5]])
    once = _run(X, X[0], reach=10.0)[3]
    thrice = _run(np.repeat(X, 3, axis=0), X[0], reach=10.0)
    assert thrice[1].all() and len(thrice[3]) <= len(once)
