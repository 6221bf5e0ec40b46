"""Sections, materials and the Timoshenko compliance of straight (possibly stepped) members.

A member is a straight beam from point ``a`` (its ``from`` end, clamped for the energy) to
point ``b`` (its ``to`` end). A wrench w = (f; m) given at a point P (base axes) loads the
section at p = a + v·s (s the unit axis a → b) with the wrench moved from P to p,
(f; m + (P − p) × f) — the internal forces taken from the ``to`` side. In the section's
principal axes (x along s, y, z) the strain energy density is

    N²/2EA + Vy²/2G·ky·A + Vz²/2G·kz·A + T²/2GJ + My²/2E·Iy + Mz²/2E·Iz,

and U = ½·wᵀ·C·w with C = ∫ Tᵀ·D·T dv. T is linear in v, so the integrand is quadratic and a
two-point Gauss–Legendre rule per uniform segment integrates it exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...checks import positive
from ...errors import InputError, shown
from ..spatial.screws import skew
from .polygon_section import section_from_polygon
from .section import Section

_GAUSS_X = np.array([-1.0, 1.0]) / math.sqrt(3.0)     # two-point Gauss–Legendre on [-1, 1]
_GAUSS_W = np.array([1.0, 1.0])
_EYE = np.eye(3)


@dataclass(frozen=True)
class Material:
    """An isotropic elastic material: E, G (Pa), and ν when known; ``density`` (kg/m³) or ``None``."""

    name: str
    E: float
    G: float
    nu: float
    density: float | None = None

    @staticmethod
    def from_moduli(name: str, E: float, nu: float | None = None, G: float | None = None,
                    density: float | None = None) -> "Material":
        """E with ν or G. With both, G is the shear modulus and ν only sets default shear coefficients.

        Raises:
            InputError: missing or non-physical values.
        """
        if G is None and nu is None:
            raise InputError(f"material {name!r}: expected E with nu or with G")
        if G is None:
            G = E / (2.0 * (1.0 + nu))
        if nu is None:
            nu = E / (2.0 * G) - 1.0
        return Material(name, float(E), float(G), float(nu), None if density is None else float(density))


def _rect_torsion(b: float, h: float) -> float:
    """Saint-Venant torsion constant of a solid b × h rectangle (series, 60 odd terms)."""
    a, c = max(b, h), min(b, h)
    n = np.arange(1, 120, 2, dtype=float)
    series = np.sum(np.tanh(n * math.pi * a / (2 * c)) / n**5)
    return a * c**3 / 3 * (1 - 192 / math.pi**5 * (c / a) * series)


def make_section(spec: dict, where: str) -> Section:
    """A :class:`Section` from its YAML mapping (format.md 3.2); ``where`` names file and key.

    Raises:
        InputError: unknown shape, missing, extra or non-positive sizes.
    """
    if not isinstance(spec, dict):
        raise InputError(f"{where}: got {shown(spec)!r}; expected a mapping with `shape` (format.md 3.2)")
    if spec.get("shape") == "polygon":
        return section_from_polygon(spec, where)
    spec = dict(spec)
    shape = spec.pop("shape", "explicit" if "A" in spec else None)
    k_all = spec.pop("shear_coefficient", None)
    needs = {"solid_circle": ("d",), "hollow_circle": ("d",), "solid_rectangle": ("b", "h"),
             "hollow_rectangle": ("b", "h", "t"), "explicit": ("A", "Iy", "Iz", "J")}
    optional = {"hollow_circle": ("t", "d_inner"), "explicit": ("ky", "kz")}
    if shape not in needs:
        raise InputError(f"{where}.shape: got {shown(shape)!r}; expected one of {sorted(needs) + ['polygon']}")
    allowed = set(needs[shape]) | set(optional.get(shape, ()))
    extra = sorted(set(spec) - allowed)
    if extra:
        raise InputError(f"{where}: unknown key(s) {extra} for shape {shape!r}; expected {sorted(allowed)}")
    vals = {}
    for key in sorted(allowed):
        if key in spec:
            vals[key] = positive(spec[key], f"{where}.{key}")
        elif key in needs[shape]:
            raise InputError(f"{where}: missing key `{key}` for shape {shape!r} (format.md 3.2)")
    k = None if k_all is None else positive(k_all, f"{where}.shear_coefficient")
    if shape == "solid_circle":
        d = vals["d"]
        A, I = math.pi * d**2 / 4, math.pi * d**4 / 64
        return Section(shape, A, I, I, 2 * I, k, k, (("d", d),))
    if shape == "hollow_circle":
        d = vals["d"]
        if ("t" in vals) == ("d_inner" in vals):
            raise InputError(f"{where}: expected exactly one of `t` (wall) or `d_inner` for a hollow_circle")
        di = vals.get("d_inner", d - 2 * vals.get("t", 0.0))
        if not 0 < di < d:
            raise InputError(f"{where}: inner diameter {di!r} m; expected 0 < d_inner < d = {d!r} m")
        A, I = math.pi * (d**2 - di**2) / 4, math.pi * (d**4 - di**4) / 64
        return Section(shape, A, I, I, 2 * I, k, k, (("d", d), ("d_inner", di)))
    if shape == "solid_rectangle":
        b, h = vals["b"], vals["h"]
        return Section(shape, b * h, b * h**3 / 12, h * b**3 / 12, _rect_torsion(b, h), k, k,
                       (("b", b), ("h", h)))
    if shape == "hollow_rectangle":
        b, h, t = vals["b"], vals["h"], vals["t"]
        if not 2 * t < min(b, h):
            raise InputError(f"{where}.t: got {shown(t)!r} m; expected a wall thinner than half of b and h")
        bi, hi = b - 2 * t, h - 2 * t
        # Bredt: J = 4·Am²·t / perimeter of the wall's mid-line.
        J = 2 * t * (b - t) ** 2 * (h - t) ** 2 / ((b - t) + (h - t))
        return Section(shape, b * h - bi * hi, (b * h**3 - bi * hi**3) / 12, (h * b**3 - hi * bi**3) / 12,
                       J, k, k, (("b", b), ("h", h), ("t", t)))
    ky = vals.get("ky", 1.0 if k is None else k)
    kz = vals.get("kz", 1.0 if k is None else k)
    return Section(shape, vals["A"], vals["Iy"], vals["Iz"], vals["J"], ky, kz, ())


def section_frame(a, b, y_hint) -> np.ndarray:
    """Principal axes of members a → b, ``(..., 3, 3)`` columns (x = axis, y, z), base axes.

    ``y_hint`` ``(..., 3)`` is projected normal to the axis; where it is nearly along the axis
    (|cos| > 0.99) the next basis vector of the hint's frame is not available, so the caller
    passes a fallback already (see :func:`default_y`).
    """
    a, b, y_hint = (np.asarray(v, float) for v in (a, b, y_hint))
    axis = b - a
    s = axis / np.linalg.norm(axis, axis=-1)[..., None]
    y = y_hint - np.sum(y_hint * s, -1)[..., None] * s
    y = y / np.linalg.norm(y, axis=-1)[..., None]
    return np.stack([s, y, np.cross(s, y)], -1)


def section_axes(m, a, b, R_from, length: float, source: str) -> np.ndarray:
    """``(N, 3, 3)`` principal axes of member ``m`` from ``a`` to ``b`` (docs/format.md 3.1 ``section_y``).

    ``R_from`` ``(N, 3, 3)`` is the ``from`` frame's rotation, or ``None`` when every section of
    the member is round (then any axes normal to the beam will do).

    Raises:
        InputError: the member has zero length.
    """
    s = b - a
    L = np.linalg.norm(s, axis=-1)
    if (L <= 1e-12 * length).any():
        raise InputError(f"{source}: member {m.name!r}: frames {m.from_frame!r} and {m.to_frame!r} coincide; "
                         "expected a member of positive length")
    if R_from is None:
        x = np.broadcast_to(np.array([1.0, 0.0, 0.0]), s.shape)
        along = np.abs(s[..., 0]) > 0.99 * L
        y = np.where(along[:, None], np.array([0.0, 1.0, 0.0]), x)
    elif m.section_y is not None:
        y = R_from @ np.array(m.section_y)
    else:
        x = R_from[..., 0]
        along = np.abs(np.sum(x * s, -1)) > 0.99 * L
        y = np.where(along[:, None], R_from[..., 1], x)
    return section_frame(a, b, y)


def member_compliance(a, b, point, frame, segments, material: Material, where: str = "a stepped member") -> np.ndarray:
    """Timoshenko compliance of a member clamped at ``a``, for a wrench at ``point``, base axes.

    Args:
        a, b: ``(N, 3)`` end points (m): ``from`` and ``to``.
        point: ``(N, 3)`` where the wrench is given (m).
        frame: ``(N, 3, 3)`` principal axes (columns x = axis, y, z), from :func:`section_frame`.
        segments: ``[(length | None, Section), ...]`` from ``a`` to ``b``; ``None`` takes the rest.
        material: E, G, ν.

    Returns:
        ``(N, 6, 6)`` symmetric compliance, blocks m/N, 1/N, rad/(N·m).

    Raises:
        InputError: the segments' lengths do not fit in the member at some pose.
    """
    a, b, point, R = (np.asarray(v, float) for v in (a, b, point, frame))
    L = np.linalg.norm(b - a, axis=-1)
    s = R[..., :, 0]
    Cff = np.zeros(a.shape[:-1] + (3, 3))
    Cmf = np.zeros_like(Cff)
    Cmm = np.zeros_like(Cff)
    start = np.zeros_like(L)
    for k, (length, sec) in enumerate(segments):
        end = L if (length is None or k == len(segments) - 1) else start + length
        if length is not None and (start + length > L * (1 + 1e-12)).any():
            raise InputError(f"{where}: segment {k}: the segments' lengths add up to more than the member's "
                             f"length {float(L.min()):.6g} m at some configuration; expected lengths that fit it")
        ky, kz = sec.shear_coefficients(material.nu)
        df = np.array([1 / (material.E * sec.A), 1 / (material.G * ky * sec.A), 1 / (material.G * kz * sec.A)])
        dm = np.array([1 / (material.G * sec.J), 1 / (material.E * sec.Iy), 1 / (material.E * sec.Iz)])
        # Section energy in base axes: f·(R·Df·Rᵀ)·f + m_p·(R·Dm·Rᵀ)·m_p, m_p = m + (P − p) × f = m + S·f,
        # so the integrand is [[Mf + Sᵀ·Mm·S, Sᵀ·Mm], [Mm·S, Mm]].
        half = (end - start) / 2
        round_ = sec.round and ky == kz
        if round_:
            # R·D·Rᵀ = d_t·I + (d_a − d_t)·s·sᵀ: outer products only (no stacked matmuls).
            ss = s[..., :, None] * s[..., None, :]
            Mf = df[1] * _EYE + (df[0] - df[1]) * ss
            Mm = dm[1] * _EYE + (dm[0] - dm[1]) * ss
        else:
            Mf, Mm = (R * df) @ np.swapaxes(R, -1, -2), (R * dm) @ np.swapaxes(R, -1, -2)
        for xg, wg in zip(_GAUSS_X, _GAUSS_W):
            v = start + half * (1 + xg)
            r = point - (a + v[..., None] * s)
            w = (wg * half)[..., None, None]
            if round_:
                c = np.cross(s, r)                           # sᵀ·S = (s × r)ᵀ
                MS = dm[1] * skew(r) + (dm[0] - dm[1]) * s[..., :, None] * c[..., None, :]
                rr = np.sum(r * r, -1)[..., None, None]
                StMS = dm[1] * (rr * _EYE - r[..., :, None] * r[..., None, :]) \
                    + (dm[0] - dm[1]) * c[..., :, None] * c[..., None, :]
            else:
                S = skew(r)
                MS = Mm @ S
                StMS = np.swapaxes(S, -1, -2) @ MS
            Cff += w * (Mf + StMS)
            Cmf += w * MS
            Cmm += w * Mm
        start = end
    C = np.empty(a.shape[:-1] + (6, 6))
    C[..., :3, :3] = (Cff + np.swapaxes(Cff, -1, -2)) / 2
    C[..., 3:, :3] = Cmf
    C[..., :3, 3:] = np.swapaxes(Cmf, -1, -2)
    C[..., 3:, 3:] = (Cmm + np.swapaxes(Cmm, -1, -2)) / 2
    return C


def member_field(a, b, frame, segments, material: Material, force, moment, n: int = 30, stations=None):
    """First-order deflected shape of a member clamped at ``a`` and loaded at ``b`` (one pose).

    The section at distance x from ``a`` carries M(x) = m + (L − x)·s × f (the load from the ``to``
    side); with D_m = R·diag(1/GJ, 1/EIy, 1/EIz)·Rᵀ and D_f = R·diag(1/EA, 1/G·ky·A, 1/G·kz·A)·Rᵀ
    in base axes (R = ``frame``), the section rotation and the centre line's displacement are

        θ(x) = ∫₀ˣ D_m·M dξ,     u(x) = ∫₀ˣ (D_f·f + θ × s) dξ,

    integrated in closed form per uniform segment (θ quadratic, u cubic in x). At x = L,
    (u, θ) is the tip twist :func:`member_compliance`·w for the wrench w = (f; m) at ``b``.

    Args:
        a, b: ``(3,)`` the clamped ``from`` end and the loaded ``to`` end (m).
        frame: ``(3, 3)`` principal axes (columns x = axis, y, z), from :func:`section_axes`.
        segments, material: as :func:`member_compliance`.
        force, moment: ``(3,)`` the load at ``b``, base axes (N, N·m).
        n: stations from ``a`` to ``b`` (>= 2), equally spaced.
        stations: ``(k,)`` distances from ``a`` (m, in [0, L]) to use instead of ``n`` stations.

    Returns:
        (x ``(n,)`` | ``(k,)`` distance from ``a`` (m), points ``(n, 3)`` undeformed centre line (m),
        u ``(n, 3)`` displacement (m), theta ``(n, 3)`` section rotation (rad)), base axes.

    Raises:
        InputError: n < 2, coincident ends, or segments longer than the member.
    """
    if stations is None and (int(n) != n or n < 2):
        raise InputError(f"n = {n!r}: expected an integer >= 2 stations")
    a, b, R, f, m = (np.asarray(v, float) for v in (a, b, frame, force, moment))
    L = float(np.linalg.norm(b - a))
    if not L > 0:
        raise InputError("member ends coincide: expected a member of positive length")
    s = (b - a) / L
    g = np.cross(s, f)                                   # M(ξ) = m + (L − ξ)·g
    x = np.linspace(0.0, L, int(n)) if stations is None else np.clip(np.asarray(stations, float).ravel(), 0.0, L)
    u, theta = np.zeros((len(x), 3)), np.zeros((len(x), 3))
    u0, th0, start = np.zeros(3), np.zeros(3), 0.0
    for k, (length, sec) in enumerate(segments):
        last = length is None or k == len(segments) - 1
        end = L if last else start + length
        if end > L * (1 + 1e-12):
            raise InputError(f"segment {k} of a stepped member: lengths add up to more than the member's "
                             f"length {L:.6g} m")
        ky, kz = sec.shear_coefficients(material.nu)
        Dm = (R * [1 / (material.G * sec.J), 1 / (material.E * sec.Iy), 1 / (material.E * sec.Iz)]) @ R.T
        Df = (R * [1 / (material.E * sec.A), 1 / (material.G * ky * sec.A), 1 / (material.G * kz * sec.A)]) @ R.T

        def at(t):                                       # t (k,) = ξ − start within the segment
            t = t[:, None]
            # ∫ M = m·t + g·(L·t − ((start + t)² − start²)/2),
            # ∫∫ M = m·t²/2 + g·(L·t²/2 − t³/6 − start·t²/2)
            iM = m * t + g * (L * t - ((start + t) ** 2 - start**2) / 2)
            iiM = m * t**2 / 2 + g * (L * t**2 / 2 - t**3 / 6 - start * t**2 / 2)
            th = th0 + iM @ Dm.T
            uu = u0 + t * (Df @ f) + np.cross(th0 * t + iiM @ Dm.T, s)
            return uu, th

        inside = (x >= start) & ((x <= end) if last else (x < end))
        u[inside], theta[inside] = at(x[inside] - start)
        ue, the = at(np.array([end - start]))
        u0, th0, start = ue[0], the[0], end
        if last:
            break
    return x, a + x[:, None] * s, u, theta
