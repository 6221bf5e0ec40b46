"""The rows of the energy method, compiled: closure rows (frame1 − frame2) and platform rows.

Row r of the stacked system is component ``comp[r]`` of frame ``f1[r]``'s twist minus that of
frame ``f2[r]`` (−1: none, the platform rows). A column of a joint is its LOCAL_WORLD_ALIGNED
twist at each frame, v_f = v_0 + ω × p_f from the world twist (v_0; ω) at the origin, on the
frames it supports. A column of a member's deflection (6 per member) is the twist moved from
the member's ``to`` origin b to each frame it carries, X(p_f − b) = [[I, −[p_f − b]×], [0, I]].
These are the numbers that :mod:`pmstiff.core.stiffness.cartesian` builds with numpy stacks (the same
formulas as :func:`pmstiff.core.kinematics.frames.frame_jacobians_of` and
:func:`pmstiff.core.spatial.screws.twist_transport`), without the per-frame stacks.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def joint_rows(p, Jw, mask, cols, f1, f2, comp, out, first):
    """Columns ``cols`` of the world twists ``Jw`` ``(N, 6, nv)`` into ``out[:, :, first:]``."""
    N, R = p.shape[0], len(f1)
    for n in range(N):
        for k in range(len(cols)):
            c = cols[k]
            wx, wy, wz = Jw[n, 3, c], Jw[n, 4, c], Jw[n, 5, c]
            for r in range(R):
                i = comp[r]
                val = 0.0
                for side in range(2):
                    f = f1[r] if side == 0 else f2[r]
                    if f < 0 or not mask[f, c]:
                        continue
                    if i < 3:
                        px, py, pz = p[n, f, 0], p[n, f, 1], p[n, f, 2]
                        if i == 0:
                            v = Jw[n, 0, c] + wy * pz - wz * py
                        elif i == 1:
                            v = Jw[n, 1, c] + wz * px - wx * pz
                        else:
                            v = Jw[n, 2, c] + wx * py - wy * px
                    else:
                        v = Jw[n, i, c]
                    val += v if side == 0 else -v
                out[n, r, first + k] = val


@numba.njit(cache=True)
def member_rows(p, b, carried, first, f1, f2, comp, out):
    """Member j's six deflection columns ``out[:, :, first[j]:first[j] + 6]``: b ``(N, M, 3)``,
    ``carried`` ``(M, F)`` the frames each member's deflection moves."""
    N, M, R = p.shape[0], b.shape[1], len(f1)
    for n in range(N):
        for j in range(M):
            c0 = first[j]
            for r in range(R):
                i = comp[r]
                row = np.zeros(6)
                for side in range(2):
                    f = f1[r] if side == 0 else f2[r]
                    if f < 0 or not carried[j, f]:
                        continue
                    s = 1.0 if side == 0 else -1.0
                    row[i] += s                                   # the identity blocks
                    if i < 3:                                      # −[r]× with r = p_f − b
                        rx = p[n, f, 0] - b[n, j, 0]
                        ry = p[n, f, 1] - b[n, j, 1]
                        rz = p[n, f, 2] - b[n, j, 2]
                        if i == 0:
                            row[4] += s * rz
                            row[5] -= s * ry
                        elif i == 1:
                            row[3] -= s * rz
                            row[5] += s * rx
                        else:
                            row[3] += s * ry
                            row[4] -= s * rx
                for k in range(6):
                    out[n, r, c0 + k] = row[k]


@numba.njit(cache=True)
def triangular_condition(R):
    """``(N,)`` ‖R‖_F·‖R⁻¹‖_F ≥ cond₂(R) of upper-triangular ``R`` ``(N, n, n)``; inf at a zero pivot."""
    N, n = R.shape[0], R.shape[1]
    out = np.empty(N)
    X = np.empty((n, n))
    for p in range(N):
        a = R[p]
        nR = 0.0
        for i in range(n):
            for c in range(i, n):
                nR += a[i, c] * a[i, c]
        nX = 0.0
        bad = False
        for c in range(n):
            for i in range(n - 1, -1, -1):
                if a[i, i] == 0.0:
                    bad = True
                    break
                s = 1.0 if i == c else 0.0
                for k in range(i + 1, c + 1):
                    s -= a[i, k] * X[k, c]
                X[i, c] = s / a[i, i] if i <= c else 0.0
                nX += X[i, c] * X[i, c]
            if bad:
                break
        out[p] = np.inf if bad else np.sqrt(nR * nX)
    return out
