"""The task's angles: Tait–Bryan angles of a rotation, and a target's angles written with the middle one
within ±90°.

R = R_a(α)·R_b(β)·R_c(γ) for a rotation order "abc" (intrinsic, docs/format.md): the angles of a rotation
are read with β in [−π/2, π/2] (scipy's ``as_euler``); (α + π, π − β, γ + π) is the same rotation, so a
target with |β| > π/2 is that one. At |β| = π/2 (gimbal lock) α and γ turn about one axis and the angles
do not fix the orientation.
"""

from __future__ import annotations

import numpy as np

#: A target's middle angle this close to ±π/2 (rad) is at the gimbal lock of the task's angles (closer than
#: this, the outer angles' rates are over 1e5 times the rotation's and the 1e-12 closure is out of reach).
GIMBAL = 1e-5


def tait_bryan(R: np.ndarray, i: int, j: int, k: int) -> np.ndarray:
    """``(n, 3)`` angles (a, b, c) of R ``(n, 3, 3)`` = R_i(a)·R_j(b)·R_k(c), (i, j, k) a permutation of the
    axes (what scipy's intrinsic ``as_euler`` gives, b in [−π/2, π/2], without its gimbal-lock warning)."""
    e = 1.0 if (j - i) % 3 == 1 else -1.0              # even permutation of (x, y, z)
    b = np.arctan2(e * R[:, i, k], np.hypot(R[:, i, i], R[:, i, j]))     # not arcsin: exact near ±90°
    a = np.arctan2(-e * R[:, j, k], R[:, k, k])
    c = np.arctan2(-e * R[:, i, j], R[:, i, i])
    return np.stack([a, b, c], 1)


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def canonical(names, X: np.ndarray, order: str) -> np.ndarray:
    """Task values ``X`` ``(n, len(names))`` (or ``(len(names),)``) with the middle angle of ``order`` in
    [−π/2, π/2]: where it is past ±π/2, (α + π, π − β, γ + π) on those of the three that are task
    coordinates (the same rotation; the angles the solver's residual can reach). Others unchanged."""
    names = list(names)
    mid = "r" + order[1]
    if mid not in names:
        return X
    X = np.array(X, float)
    rows = X.reshape(-1, len(names))
    b = _wrap(rows[:, names.index(mid)])
    past = np.abs(b) > np.pi / 2
    if past.any():
        rows[past] = _other(names, rows[past], order)
    return X


def _other(names, X: np.ndarray, order: str) -> np.ndarray:
    """The other triple of the same rotation, (a + π, π − b, c + π), on the rows ``X`` ``(n, len(names))``, angles
    wrapped to (−π, π] (the middle angle a task coordinate)."""
    Y = np.array(X, float)
    for axis in order:
        if "r" + axis in names:
            c = names.index("r" + axis)
            Y[:, c] = _wrap(np.pi - Y[:, c] if axis == order[1] else Y[:, c] + np.pi)
    return Y


def like(names, X: np.ndarray, ref: np.ndarray, order: str) -> np.ndarray:
    """``X`` ``(n, len(names))`` written as ``ref`` writes its angles: of X and (a + π, π − b, c + π) (where the
    middle angle is a task coordinate), the one nearer ``ref``, each angle within π of ``ref``'s."""
    names = list(names)
    X, ref = np.array(X, float), np.asarray(ref, float)
    cols = [i for i, k in enumerate(names) if k.startswith("r")]
    if "r" + order[1] in names:
        alt = _other(names, X, order)
        off = lambda Y: np.abs(_wrap(Y[:, cols] - ref[:, cols])).sum(1)
        X = np.where((off(alt) < off(X))[:, None], alt, X)
    X[:, cols] = ref[:, cols] + _wrap(X[:, cols] - ref[:, cols])
    return X


def locked(names, X: np.ndarray, order: str) -> np.ndarray:
    """``(n,)`` True on the rows of ``X`` ``(n, len(names))`` whose middle angle of ``order`` is at ±90°."""
    names = list(names)
    mid = "r" + order[1]
    if mid not in names:
        return np.zeros(len(X), bool)
    with np.errstate(invalid="ignore"):
        return np.abs(np.abs(_wrap(np.asarray(X, float)[:, names.index(mid)])) - np.pi / 2) <= GIMBAL


def gimbal_lock(names, values, order: str) -> str:
    """Words for a target whose middle angle of ``order`` is at ±90° (``values`` ``(len(names),)``), else ""."""
    names = list(names)
    mid = "r" + order[1]
    if mid not in names or not np.isfinite(values[names.index(mid)]):
        return ""
    b = _wrap(float(values[names.index(mid)]))
    if abs(abs(b) - np.pi / 2) > GIMBAL:
        return ""
    outer = " and ".join("r" + a for a in (order[0], order[2]))
    return (f"{mid} = {np.degrees(b):+.6g} deg is at the gimbal lock of the task's {order} angles (within "
            f"{GIMBAL:g} rad of ±90 deg, {outer} turn about one axis and do not fix the orientation); expected "
            f"|{mid}| ≠ 90 deg, or another rotation_order in the YAML's task")
