"""Wrenches and twists: unit line and couple wrenches, reciprocal complements, load checks.

One 6-vector order throughout pmstiff, Pinocchio's: linear part first.
A twist is (v; ω), a wrench (f; m), both at one point with base axes; their
reciprocal product is f·v + m·ω = wᵀ·t.
"""

from __future__ import annotations

import warnings

import numpy as np

from ...errors import InputError, PmStiffWarning


def skew(v) -> np.ndarray:
    """``(..., 3, 3)`` cross-product matrices: skew(v)·u = v × u."""
    v = np.asarray(v, float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def twist_transport(r) -> np.ndarray:
    """``(..., 6, 6)`` X with t_p = X·t_c for a twist moved by r = p − c: v_p = v_c + ω × r."""
    r = np.asarray(r, float)
    X = np.zeros(r.shape[:-1] + (6, 6))
    X[..., :3, :3] = np.eye(3)
    X[..., 3:, 3:] = np.eye(3)
    X[..., :3, 3:] = -skew(r)
    return X


def line_wrench(direction, point, origin) -> np.ndarray:
    """Unit force along ``direction`` through ``point``, as a wrench at ``origin``.

    Shapes ``(..., 3)`` each, result ``(..., 6)``: (s; (point − origin) × s).
    """
    direction = np.asarray(direction, float)
    point, origin = np.asarray(point, float), np.asarray(origin, float)
    return np.concatenate([direction, np.cross(point - origin, direction)], -1)


def couple_wrench(direction) -> np.ndarray:
    """Unit couple about ``direction``: (0; n), shape ``(..., 6)``."""
    direction = np.asarray(direction, float)
    return np.concatenate([np.zeros_like(direction), direction], -1)


def reciprocal_wrenches(J, tol: float = 1e-9) -> np.ndarray:
    """An orthonormal basis of the wrenches reciprocal to every twist column of ``J``.

    Args:
        J: ``(6, k)`` twists (v; ω) at one point, same axes as the wanted wrenches.
        tol: singular values below ``tol``·max(1, σ_max) count as zero.

    Returns:
        ``(6, 6 - rank J)`` orthonormal columns w with wᵀ·J = 0; ``(6, 0)`` when J
        spans every twist.

    Raises:
        InputError: J is not a finite ``(6, k)`` array.
    """
    J = np.asarray(J, float)
    if J.ndim != 2 or J.shape[0] != 6 or not np.isfinite(J).all():
        raise InputError(f"twist matrix of shape {J.shape}: expected a finite (6, k) array")
    if J.shape[1] == 0:
        return np.eye(6)
    u, sigma, _ = np.linalg.svd(J, full_matrices=True)
    rank = int((sigma > tol * max(1.0, sigma[0])).sum())
    return u[:, rank:]


#: Smallest and largest magnitude (N | N·m) of a nonzero wrench component. Inside this range
#: κ = 1/(W_Mᵀ·C_M·W_M) and D_M = C_M·W_M stay representable for every design pmstiff accepts
#: (compliances within about 1e-40…1e40 in SI); outside it they under- or overflow.
WRENCH_RANGE = (1e-100, 1e100)
_WRENCH_NAMES = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")


def check_wrench(wrench, nonzero: bool = False) -> np.ndarray:
    """Validate an external load W_M = (F; M) at o, base axes (N, N·m): ``(..., 6)`` floats.

    Args:
        wrench: real numbers, last axis of length 6.
        nonzero: refuse a wrench whose six components are all zero (κ needs a load).

    Raises:
        InputError: ``None`` (a wrench is always given: zeros for no load), not real numbers
            (strings, booleans and complex numbers are refused, not converted), last axis not 6, not finite, a nonzero component whose magnitude is
            outside :data:`WRENCH_RANGE`, or an all-zero wrench with ``nonzero``.
    """
    expected = "expected 6 real numbers (Fx, Fy, Fz, Mx, My, Mz) in N and N·m"
    if wrench is None:
        raise InputError("wrench None: expected a wrench (6,) in N, N·m; pass zeros for none")
    try:
        raw = np.asarray(wrench)
    except (TypeError, ValueError):
        raise InputError(f"wrench {_short(wrench)}: {expected}") from None
    if raw.dtype.kind == "O":                       # ragged or mixed: try element by element
        try:
            raw = np.array(raw.tolist(), dtype=float) if all(
                isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
                for v in np.ravel(raw)) else None
        except (TypeError, ValueError):
            raw = None
        if raw is None:
            raise InputError(f"wrench {_short(wrench)}: {expected}")
    if raw.dtype.kind == "c":
        raise InputError(f"wrench {_short(wrench)}: complex numbers are not a load; {expected}")
    if raw.dtype.kind not in "iuf":
        raise InputError(f"wrench {_short(wrench)} ({raw.dtype.name} values): {expected}")
    w = raw.astype(float)
    if w.ndim == 0 or w.shape[-1] != 6:
        raise InputError(f"wrench of shape {w.shape}: {expected} on the last axis")
    if not np.isfinite(w).all():
        raise InputError(f"wrench {_short(w)}: expected finite numbers")
    mag = np.abs(w)
    bad = (mag != 0) & ((mag < WRENCH_RANGE[0]) | (mag > WRENCH_RANGE[1]))
    if bad.any():
        k = tuple(np.argwhere(bad)[0])
        raise InputError(
            f"wrench component {_WRENCH_NAMES[k[-1]]} = {float(w[k]):.6g} {'N' if k[-1] < 3 else 'N·m'}: "
            f"expected 0 or a magnitude in [{WRENCH_RANGE[0]:g}, {WRENCH_RANGE[1]:g}] (beyond it the "
            "stiffness index and the deformation are not representable)")
    if nonzero and not np.any(w, axis=-1).all():
        raise InputError("wrench = (0, 0, 0, 0, 0, 0): expected a non-zero load (the stiffness "
                         "index kappa = 1/(W_M^T C_M W_M) needs one)")
    return w


def wrench_rows(wrench, n: int) -> np.ndarray:
    """``(n, 6)`` wrenches (N, N·m) for ``n`` configurations: one wrench ``(6,)`` for all, or one per row.

    Raises:
        InputError: as :func:`check_wrench`, or a batch of wrenches whose length is not ``n`` (the
            message names both lengths).
    """
    w = check_wrench(wrench)
    if w.ndim == 1:
        return np.broadcast_to(w, (n, 6))
    poses = f"{n} configuration{'s' if n != 1 else ''}"
    if w.ndim != 2:
        raise InputError(f"wrench of shape {w.shape} for {poses}: expected one wrench (6,) or ({n}, 6)")
    if len(w) != n:
        raise InputError(f"{len(w)} wrench{'es' if len(w) != 1 else ''} (shape {w.shape}) for {poses}: expected "
                         f"one wrench (6,) or one per configuration ({n}, 6)")
    return w


def _short(value) -> str:
    """A short, plain rendering of a received value for a message."""
    try:
        a = np.asarray(value)
        if a.dtype.kind in "biufc" and a.size <= 12:
            return "(" + ", ".join(f"{v:.6g}" if not isinstance(v, bool) else str(v)
                                   for v in a.ravel().tolist()) + ")"
        if a.dtype.kind in "biufc":
            return f"array of shape {a.shape}"
    except Exception:
        pass
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


_AXES = ("x", "y", "z")


def describe_twist(shape: np.ndarray, length: float) -> dict:
    """Where a mode moves the platform: ``{"kind", "axis", "direction", "share"}``.

    ``shape`` ``(6,)``: the platform twist at o (m, rad, any scale). Translation and rotation are
    compared as |v| against |ω|·``length`` (m). ``share``: the dominant part's fraction of the
    twist's squared (length-scaled) norm; ``direction`` the unit vector of that part (base axes);
    ``axis`` the base axis nearest to it, signed.
    """
    v, w = np.asarray(shape[:3], float), np.asarray(shape[3:], float) * length
    tv, tw = float(v @ v), float(w @ w)
    kind, part = ("translation", v) if tv >= tw else ("rotation", w)
    total = tv + tw
    d = part / np.linalg.norm(part) if np.linalg.norm(part) > 0 else np.zeros(3)
    k = int(np.argmax(np.abs(d)))
    return {"kind": kind, "axis": ("+" if d[k] >= 0 else "-") + _AXES[k], "direction": d.tolist(),
            "share": float(max(tv, tw) / total) if total > 0 else 0.0}


#: A direction within this cosine of a base axis (about 5°) is named by that axis.
AXIS_COSINE = 0.996
#: A twist whose dominant part (translation or rotation × length) holds less than this share of its
#: squared norm is "mostly" that part "with" the other.
MOSTLY = 0.99


def direction_words(d) -> str:
    """A unit direction ``(3,)`` (base axes) as the signed base axis within about 5° of it (``"+x"``,
    ``"−z"``), else its components to two decimals (``"(0.72, −0.69, 0)"``)."""
    d = np.asarray(d, float)
    k = int(np.argmax(np.abs(d)))
    if abs(d[k]) >= AXIS_COSINE:
        return ("+" if d[k] > 0 else "−") + _AXES[k]
    return "(" + ", ".join(f"{round(float(v), 2) + 0.0:g}".replace("-", "−") for v in d) + ")"


def twist_words(shape, length: float) -> str:
    """Where a platform twist ``(6,)`` at o (m, rad, base axes, any scale) goes, in words.

    Translation and rotation compare as |v| against |ω|·``length`` (m), as in :func:`describe_twist`:
    ``"translation along −z"``, ``"rotation about (0.72, −0.69, 0)"``, or, when the smaller part holds
    over 1 % of the squared norm, ``"mostly translation along −z with rotation about (0.72, −0.69, 0)"``.
    """
    v, w = np.asarray(shape[:3], float), np.asarray(shape[3:], float)
    tv, tw = float(v @ v), float(w @ w) * length**2
    if tv + tw == 0:
        return "no motion"
    parts = {"translation": (tv, v, "along"), "rotation": (tw, w, "about")}
    (big, (nb, vb, pb)), (small, (ns, vs, ps)) = sorted(parts.items(), key=lambda kv: -kv[1][0])
    text = f"{big} {pb} {direction_words(vb / np.linalg.norm(vb))}"
    if nb / (nb + ns) >= MOSTLY:
        return text
    return f"mostly {text} with {small} {ps} {direction_words(vs / np.linalg.norm(vs))}"


#: Largest gravity magnitude (m/s²) taken without a warning: 100 m/s², about 10 times Earth's. Above
#: it the value is likely in other units (9810 is Earth's gravity in mm/s²) or a slip of the exponent.
GRAVITY_MAX = 100.0


def check_gravity(gravity, warn: bool = True, stacklevel: int = 3) -> np.ndarray:
    """``(3,)`` gravity (m/s², base axes) from ``None`` (no weight) or three finite numbers.

    Raises:
        InputError: anything else.

    Warns:
        PmStiffWarning: (with ``warn``) a magnitude above :data:`GRAVITY_MAX` (100 m/s²).
    """
    if gravity is None:
        return np.zeros(3)
    try:
        g = np.asarray(gravity, dtype=float)
    except (TypeError, ValueError):
        g = None
    if g is None or g.shape != (3,) or not np.isfinite(g).all():
        raise InputError(f"gravity = {_short(gravity)}: expected None or three finite numbers (m/s², base axes), "
                         "e.g. (0, 0, -9.81)")
    size = float(np.linalg.norm(g))
    if warn and size > GRAVITY_MAX:
        warnings.warn(f"gravity = {_short(g)}, |g| = {size:g} m/s², is over {GRAVITY_MAX:g} m/s² (10 times "
                      "Earth's); gravity is in m/s² (9810 would be Earth's in mm/s²)", PmStiffWarning, stacklevel=stacklevel)
    return g


# -- carrying twists and wrenches between points (base axes, linear first) ---------------------------
def _cross_matrix(r: np.ndarray) -> np.ndarray:
    """``(..., 3, 3)`` [r]× with [r]×·v = r × v."""
    z = np.zeros(r.shape[:-1])
    return np.stack([np.stack([z, -r[..., 2], r[..., 1]], -1),
                     np.stack([r[..., 2], z, -r[..., 0]], -1),
                     np.stack([-r[..., 1], r[..., 0], z], -1)], -2)


def twist_shift_matrix(r) -> np.ndarray:
    """``(..., 6, 6)`` T with T·t_a = t_b, a twist at a carried to b = a + ``r`` (m), base axes.

    v_b = v_a + ω × r, ω_b = ω_a: T = [[I, −[r]×], [0, I]]. A wrench goes the other way by Tᵀ:
    w_a = Tᵀ·w_b (f_a = f_b, m_a = m_b + r × f_b), so that w_aᵀ·t_a = w_bᵀ·t_b; a stiffness carries as
    K_b = T⁻ᵀ·K_a·T⁻¹ and a compliance as C_b = T·C_a·Tᵀ.
    """
    r = np.asarray(r, float)
    T = np.broadcast_to(np.eye(6), r.shape[:-1] + (6, 6)).copy()
    T[..., :3, 3:] = -_cross_matrix(r)
    return T


def shift_twist(twist, r) -> np.ndarray:
    """A twist ``(..., 6)`` (m | rad, or m/s | rad/s) at a carried to b = a + ``r`` ``(..., 3)`` (m): (v + ω × r; ω)."""
    t, r = np.asarray(twist, float), np.asarray(r, float)
    shape = np.broadcast_shapes(t.shape[:-1], r.shape[:-1])
    t, r = np.broadcast_to(t, shape + (6,)), np.broadcast_to(r, shape + (3,))
    return np.concatenate([t[..., :3] + np.cross(t[..., 3:], r), t[..., 3:]], -1)


def shift_wrench(wrench, r) -> np.ndarray:
    """A wrench ``(..., 6)`` (N, N·m) at a carried to b = a + ``r`` ``(..., 3)`` (m): (f; m − r × f)."""
    w, r = np.asarray(wrench, float), np.asarray(r, float)
    shape = np.broadcast_shapes(w.shape[:-1], r.shape[:-1])
    w, r = np.broadcast_to(w, shape + (6,)), np.broadcast_to(r, shape + (3,))
    return np.concatenate([w[..., :3], w[..., 3:] - np.cross(r, w[..., :3])], -1)
