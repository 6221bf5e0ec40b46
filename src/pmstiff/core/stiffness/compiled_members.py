"""A member's Timoshenko compliance at one pose, compiled: :func:`pmstiff.core.elasticity.elastic.section_axes`
and :func:`pmstiff.core.elasticity.elastic.member_compliance` for one member, on arrays laid out once.

:class:`Members` holds per member its frames, its principal-axis rule (``section_y`` or the ``from``
frame's x axis) and its segments (length, or NaN for "the rest"; the six section flexibilities
1/EA, 1/G·ky·A, 1/G·kz·A and 1/GJ, 1/EIy, 1/EIz; whether the section is round with ky = kz), so
that the compliance is the same two-point Gauss–Legendre sum per segment as the numpy path's.
A member whose frames coincide, or whose segments do not fit, is left to the numpy path (which
raises the error that names it).
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

_G = 1.0 / np.sqrt(3.0)


class Members(NamedTuple):
    """``a``, ``b`` ``(M,)`` positions of each member's ``from`` and ``to`` frames among the evaluated
    frames; ``y`` ``(M, 3)`` its ``section_y`` (in the ``from`` frame) where ``has_y``; ``first``
    ``(M + 1,)`` its segments' range in ``length`` ``(S,)`` (NaN: the rest), ``df``, ``dm`` ``(S, 3)``
    and ``round`` ``(S,)``."""

    a: np.ndarray
    b: np.ndarray
    y: np.ndarray
    has_y: np.ndarray
    first: np.ndarray
    length: np.ndarray
    df: np.ndarray
    dm: np.ndarray
    round: np.ndarray


def members(mech, position: dict) -> Members:
    """The arrays of ``mech.members``; ``position``: frame id → index among the evaluated frames."""
    a, b, y, has_y, first = [], [], [], [], [0]
    length, df, dm, rnd = [], [], [], []
    for m in mech.members:
        a.append(position[mech.frame_id(m.from_frame)])
        b.append(position[mech.frame_id(m.to_frame)])
        has_y.append(m.section_y is not None)
        y.append(m.section_y if m.section_y is not None else (0.0, 0.0, 0.0))
        mat = m.material
        for seg_len, sec in m.segments:
            ky, kz = sec.shear_coefficients(mat.nu)
            length.append(np.nan if seg_len is None else seg_len)
            df.append((1 / (mat.E * sec.A), 1 / (mat.G * ky * sec.A), 1 / (mat.G * kz * sec.A)))
            dm.append((1 / (mat.G * sec.J), 1 / (mat.E * sec.Iy), 1 / (mat.E * sec.Iz)))
            rnd.append(bool(sec.round and ky == kz))
        first.append(len(length))
    i64 = lambda v: np.array(v, np.int64)
    return Members(i64(a), i64(b), np.array(y, float).reshape(-1, 3), np.array(has_y, np.bool_), i64(first),
                   np.array(length, float), np.array(df, float).reshape(-1, 3), np.array(dm, float).reshape(-1, 3),
                   np.array(rnd, np.bool_))


@numba.njit(cache=True, inline="always")
def axes(M, j, pa, pb, R_from, use_R, scale, out):
    """Principal axes (columns x = axis, y, z) of member ``j`` from ``pa`` to ``pb`` into ``out`` (3, 3):
    the ``section_y`` in the ``from`` frame ``R_from``, else its x axis (y where nearly along the member);
    ``use_R`` False: base x (base y where nearly along), for round members. False where the ends
    coincide (within 1e-12 × ``scale``)."""
    sx, sy, sz = pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]
    L = np.sqrt(sx * sx + sy * sy + sz * sz)
    if L <= 1e-12 * scale:
        return False
    if not use_R:
        along = abs(sx) > 0.99 * L
        hx, hy, hz = (0.0, 1.0, 0.0) if along else (1.0, 0.0, 0.0)
    elif M.has_y[j]:
        v = M.y[j]
        hx = R_from[0, 0] * v[0] + R_from[0, 1] * v[1] + R_from[0, 2] * v[2]
        hy = R_from[1, 0] * v[0] + R_from[1, 1] * v[1] + R_from[1, 2] * v[2]
        hz = R_from[2, 0] * v[0] + R_from[2, 1] * v[1] + R_from[2, 2] * v[2]
    else:
        along = abs(R_from[0, 0] * sx + R_from[1, 0] * sy + R_from[2, 0] * sz) > 0.99 * L
        c = 1 if along else 0
        hx, hy, hz = R_from[0, c], R_from[1, c], R_from[2, c]
    sx, sy, sz = sx / L, sy / L, sz / L
    d = hx * sx + hy * sy + hz * sz
    hx, hy, hz = hx - d * sx, hy - d * sy, hz - d * sz
    n = np.sqrt(hx * hx + hy * hy + hz * hz)
    hx, hy, hz = hx / n, hy / n, hz / n
    out[0, 0], out[1, 0], out[2, 0] = sx, sy, sz
    out[0, 1], out[1, 1], out[2, 1] = hx, hy, hz
    out[0, 2], out[1, 2], out[2, 2] = sy * hz - sz * hy, sz * hx - sx * hz, sx * hy - sy * hx
    return True


@numba.njit(cache=True)
def scratch():
    """Work arrays of :func:`compliance` (one set per thread)."""
    return np.empty((6, 3, 3)), np.empty(3)


@numba.njit(cache=True)
def compliance(M, j, pa, pb, point, R, C, S):
    """The 6 × 6 compliance ``C`` (m/N, 1/N, rad/(N·m)) of member ``j`` clamped at ``pa``, for a wrench at
    ``point``, base axes (principal axes ``R``; ``S`` from :func:`scratch`). False where its segments do
    not fit its length."""
    sx, sy, sz = R[0, 0], R[1, 0], R[2, 0]
    L = np.sqrt((pb[0] - pa[0]) ** 2 + (pb[1] - pa[1]) ** 2 + (pb[2] - pa[2]) ** 2)
    W, s = S
    Cff, Cmf, Cmm, Mf, Mm, MS = W[0], W[1], W[2], W[3], W[4], W[5]
    Cff[:, :] = 0.0
    Cmf[:, :] = 0.0
    Cmm[:, :] = 0.0
    s[0], s[1], s[2] = sx, sy, sz
    start = 0.0
    n_seg = M.first[j + 1] - M.first[j]
    for k in range(n_seg):
        g = M.first[j] + k
        seg = M.length[g]
        end = L if (np.isnan(seg) or k == n_seg - 1) else start + seg
        if not np.isnan(seg) and start + seg > L * (1 + 1e-12):
            return False
        df, dm = M.df[g], M.dm[g]
        half = (end - start) / 2
        rnd = M.round[g]
        for a in range(3):
            for b in range(3):
                if rnd:
                    e = 1.0 if a == b else 0.0
                    Mf[a, b] = df[1] * e + (df[0] - df[1]) * s[a] * s[b]
                    Mm[a, b] = dm[1] * e + (dm[0] - dm[1]) * s[a] * s[b]
                else:
                    Mf[a, b] = R[a, 0] * df[0] * R[b, 0] + R[a, 1] * df[1] * R[b, 1] + R[a, 2] * df[2] * R[b, 2]
                    Mm[a, b] = R[a, 0] * dm[0] * R[b, 0] + R[a, 1] * dm[1] * R[b, 1] + R[a, 2] * dm[2] * R[b, 2]
        for xg in (-_G, _G):
            v = start + half * (1 + xg)
            rx, ry, rz = point[0] - (pa[0] + v * sx), point[1] - (pa[1] + v * sy), point[2] - (pa[2] + v * sz)
            w = half
            if rnd:
                cx, cy, cz = sy * rz - sz * ry, sz * rx - sx * rz, sx * ry - sy * rx      # s × r
                rr = rx * rx + ry * ry + rz * rz
                r = (rx, ry, rz)
                c = (cx, cy, cz)
                k1 = dm[0] - dm[1]
                MS[0, 0], MS[0, 1], MS[0, 2] = k1 * sx * cx, -dm[1] * rz + k1 * sx * cy, dm[1] * ry + k1 * sx * cz
                MS[1, 0], MS[1, 1], MS[1, 2] = dm[1] * rz + k1 * sy * cx, k1 * sy * cy, -dm[1] * rx + k1 * sy * cz
                MS[2, 0], MS[2, 1], MS[2, 2] = -dm[1] * ry + k1 * sz * cx, dm[1] * rx + k1 * sz * cy, k1 * sz * cz
                for a in range(3):
                    for b in range(3):
                        e = rr if a == b else 0.0
                        Cff[a, b] += w * (Mf[a, b] + (dm[1] * (e - r[a] * r[b]) + k1 * c[a] * c[b]))
            else:
                # MS = Mm·S, S = [r]×; StMS = Sᵀ·MS
                for a in range(3):
                    MS[a, 0] = Mm[a, 1] * rz - Mm[a, 2] * ry
                    MS[a, 1] = Mm[a, 2] * rx - Mm[a, 0] * rz
                    MS[a, 2] = Mm[a, 0] * ry - Mm[a, 1] * rx
                for b in range(3):
                    t0 = rz * MS[1, b] - ry * MS[2, b]                     # (Sᵀ·MS)[0, b], Sᵀ = −S
                    t1 = -rz * MS[0, b] + rx * MS[2, b]
                    t2 = ry * MS[0, b] - rx * MS[1, b]
                    Cff[0, b] += w * (Mf[0, b] + t0)
                    Cff[1, b] += w * (Mf[1, b] + t1)
                    Cff[2, b] += w * (Mf[2, b] + t2)
            for a in range(3):
                for b in range(3):
                    Cmf[a, b] += w * MS[a, b]
                    Cmm[a, b] += w * Mm[a, b]
        start = end
    for a in range(3):
        for b in range(3):
            C[a, b] = (Cff[a, b] + Cff[b, a]) / 2
            C[3 + a, b] = Cmf[a, b]
            C[a, 3 + b] = Cmf[b, a]
            C[3 + a, 3 + b] = (Cmm[a, b] + Cmm[b, a]) / 2
    return True
