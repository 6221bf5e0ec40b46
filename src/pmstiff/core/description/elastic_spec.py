"""The ``elastic`` (and pmstiff 0.1 ``flexible_links``) part of a sidecar: docs/format.md section 3.

Materials, sections, members (uniform or stepped), joint and actuator compliances, parsed into
frozen dataclasses. Every error names the file and the key; values that look like millimetres or
megapascals warn (PmStiffWarning).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from ...checks import positive
from ...errors import InputError, PmStiffWarning, shown
from ..elasticity.elastic import Material, make_section
from ..elasticity.section import Section

_ELASTIC_KEYS = ("materials", "sections", "members", "joints", "actuators")
_MEMBER_KEYS = ("name", "from", "to", "section", "material", "segments", "section_y", "tip", "joints")
LONG_M, SOFT_PA = 100.0, 1e6          # m, Pa: larger / smaller values look like mm / MPa (format.md 3.6)


@dataclass(frozen=True)
class Member:
    """A straight flexible beam from frame ``from_frame`` to ``to_frame`` (format.md 3.1).

    ``segments``: ``((length m | None, Section), ...)`` from ``from_frame``; ``None`` takes the
    rest of the member's length. ``section_y``: the section's y axis in the ``from`` frame,
    or ``None`` for the default.
    """

    name: str
    from_frame: str
    to_frame: str
    segments: tuple[tuple[float | None, Section], ...]
    material: Material
    section_y: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class JointCompliance:
    """Bearing stiffness of a joint: 6×6 (N/m, N, N·m/rad) in the joint's frame, ``inf`` = rigid axis."""

    joint: str
    stiffness: tuple[tuple[float, ...], ...]


def _string(value, where: str) -> str:
    if not isinstance(value, str) or not value:
        raise InputError(f"{where}: got {value!r}; expected a name (a non-empty string)")
    return value


def number(value, where: str) -> float:
    """A YAML value as a float (SI); ``where`` names the file and key. Raises: InputError."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{where}: got {shown(value)!r}; expected a number in SI units") from None
    if isinstance(value, bool) or math.isnan(x):
        raise InputError(f"{where}: got {shown(value)!r}; expected a number in SI units")
    return x


def _warn_long(x: float, where: str) -> float:
    if x > LONG_M:
        warnings.warn(f"{where}: {x:g} m is longer than {LONG_M:g} m; SI units expected (a length in mm?)",
                      PmStiffWarning, stacklevel=4)
    return x


def _material(spec, where: str, named: dict, name: str = "inline") -> Material:
    if isinstance(spec, str):
        if spec not in named:
            raise InputError(f"{where}: material {spec!r} is not in elastic.materials; expected one of "
                             f"{sorted(named)}")
        return named[spec]
    if not isinstance(spec, dict):
        raise InputError(f"{where}: got {shown(spec)!r}; expected a material name or {{E: Pa, nu: -}}")
    extra = sorted(set(spec) - {"E", "G", "nu", "density"})
    if extra or "E" not in spec:
        raise InputError(f"{where}: got keys {sorted(spec)}; expected E (Pa) with nu or G (Pa), optional "
                         "density (kg/m^3)")
    E = positive(spec["E"], f"{where}.E")
    G = positive(spec["G"], f"{where}.G") if "G" in spec else None
    nu = number(spec["nu"], f"{where}.nu") if "nu" in spec else None
    if nu is not None and not -1.0 < nu < 0.5:
        raise InputError(f"{where}.nu: got {shown(nu)!r}; expected Poisson's ratio in (-1, 0.5)")
    if G is None and nu is None:
        raise InputError(f"{where}: expected E with nu or with G")
    for key, value in (("E", E), ("G", G)):
        if value is not None and value < SOFT_PA:
            warnings.warn(f"{where}.{key}: {value:g} Pa is below {SOFT_PA:g} Pa; SI units expected "
                          "(a modulus in MPa?)", PmStiffWarning, stacklevel=4)
    rho = positive(spec["density"], f"{where}.density") if "density" in spec else None
    if rho is not None and not 10.0 <= rho <= 1e5:
        warnings.warn(f"{where}.density: {rho:g} kg/m^3 is outside 10 … 1e5 kg/m^3; SI units expected "
                      "(steel is 7850 kg/m^3)", PmStiffWarning, stacklevel=4)
    return Material.from_moduli(name, E, nu, G, rho)


def _section(spec, where: str, named: dict) -> Section:
    if isinstance(spec, str):
        if spec not in named:
            raise InputError(f"{where}: section {spec!r} is not in elastic.sections; expected one of "
                             f"{sorted(named)}")
        return named[spec]
    sec = make_section(spec, where)
    for key, value in sec.dims:
        _warn_long(value, f"{where}.{key}")
    return sec


def _member(spec, name: str, where: str, materials: dict, sections: dict) -> Member:
    if not isinstance(spec, dict):
        raise InputError(f"{where}: got {shown(spec)!r}; expected a mapping with from, to, section, material")
    extra = sorted(set(spec) - set(_MEMBER_KEYS))
    if extra:
        raise InputError(f"{where}: unknown key(s) {extra}; expected {list(_MEMBER_KEYS)}")
    for key in ("from", "to", "material"):
        if key not in spec:
            raise InputError(f"{where}: missing key {key} (format.md 3.1)")
    if ("section" in spec) == ("segments" in spec):
        raise InputError(f"{where}: expected exactly one of `section` (uniform) or `segments` (stepped)")
    if "section" in spec:
        segments = ((None, _section(spec["section"], f"{where}.section", sections)),)
    else:
        segs = spec["segments"]
        if not isinstance(segs, list) or not segs:
            raise InputError(f"{where}.segments: got {shown(segs)!r}; expected a list of {{length: m, section: ...}}")
        out = []
        for k, seg in enumerate(segs):
            w = f"{where}.segments[{k}]"
            if not isinstance(seg, dict) or "section" not in seg or set(seg) - {"length", "section"}:
                raise InputError(f"{w}: got {shown(seg)!r}; expected {{length: m, section: ...}}")
            if "length" not in seg and k != len(segs) - 1:
                raise InputError(f"{w}: missing `length`; only the last segment may omit it")
            length = _warn_long(positive(seg["length"], f"{w}.length"), f"{w}.length") if "length" in seg else None
            out.append((length, _section(seg["section"], f"{w}.section", sections)))
        segments = tuple(out)
    y = spec.get("section_y")
    if y is not None:
        if not isinstance(y, (list, tuple)) or len(y) != 3:
            raise InputError(f"{where}.section_y: got {shown(y)!r}; expected a vector [x, y, z] in the `from` frame")
        y = tuple(number(c, f"{where}.section_y") for c in y)
        if math.hypot(*y) == 0:
            raise InputError(f"{where}.section_y: got a zero vector; expected a direction")
    return Member(name, _string(spec["from"], f"{where}.from"), _string(spec["to"], f"{where}.to"),
                  segments, _material(spec["material"], f"{where}.material", materials), y)


def _mapping(spec, where: str) -> dict:
    if spec is None:
        return {}
    if not isinstance(spec, dict):
        raise InputError(f"{where}: got {shown(spec)!r}; expected a mapping")
    return spec


def parse_elastic(elastic, legacy, source: str):
    """(members, joint compliances, actuator stiffnesses) of the ``elastic`` and ``flexible_links`` keys.

    Raises:
        InputError: naming ``source`` and the key.
    """
    el = _mapping(elastic, f"{source}: key elastic")
    extra = sorted(set(el) - set(_ELASTIC_KEYS))
    if extra:
        raise InputError(f"{source}: key elastic: unknown key(s) {extra}; expected {list(_ELASTIC_KEYS)}")
    w = lambda key: f"{source}: key elastic.{key}"
    materials = {}
    for name, spec in _mapping(el.get("materials"), w("materials")).items():
        materials[name] = _material(spec, w(f"materials.{name}"), {}, str(name))
    sections = {name: _section(spec, w(f"sections.{name}"), {})
                for name, spec in _mapping(el.get("sections"), w("sections")).items()}
    members = []
    raw = el.get("members", [])
    if not isinstance(raw, list):
        raise InputError(f"{w('members')}: got {shown(raw)!r}; expected a list of members")
    for k, spec in enumerate(raw):
        name = spec.get("name") if isinstance(spec, dict) else None
        members.append(_member(spec, _string(name, f"{w(f'members[{k}]')}.name"), w(f"members[{k}]"),
                               materials, sections))
    for name, spec in _mapping(legacy, f"{source}: key flexible_links").items():
        members.append(_member(spec, str(name), f"{source}: key flexible_links.{name}", materials, sections))
    seen = set()
    for m in members:
        if m.name in seen:
            raise InputError(f"{source}: member name {m.name!r} used twice; expected unique member names")
        seen.add(m.name)
    joints = []
    for name, spec in _mapping(el.get("joints"), w("joints")).items():
        joints.append(JointCompliance(str(name), _joint_stiffness(spec, w(f"joints.{name}"))))
    act = tuple((str(name), positive(k, w(f"actuators.{name}")))
                for name, k in _mapping(el.get("actuators"), w("actuators")).items())
    return tuple(members), tuple(joints), act


def _joint_stiffness(spec, where: str) -> tuple[tuple[float, ...], ...]:
    if not isinstance(spec, dict) or set(spec) != {"stiffness"}:
        raise InputError(f"{where}: got {shown(spec)!r}; expected {{stiffness: [kx, ky, kz, krx, kry, krz]}} "
                         "or {stiffness: 6x6 matrix}")
    K = spec["stiffness"]
    if isinstance(K, list) and len(K) == 6 and all(not isinstance(r, list) for r in K):
        diag = [positive(v, f"{where}.stiffness[{i}]") if not _is_inf(v) else math.inf for i, v in enumerate(K)]
        return tuple(tuple(diag[i] if i == j else 0.0 for j in range(6)) for i in range(6))
    if isinstance(K, list) and len(K) == 6 and all(isinstance(r, list) and len(r) == 6 for r in K):
        M = np.array([[number(v, f"{where}.stiffness[{i}][{j}]") for j, v in enumerate(r)]
                      for i, r in enumerate(K)])
        if not np.isfinite(M).all() or not np.allclose(M, M.T, rtol=1e-9, atol=0):
            raise InputError(f"{where}.stiffness: expected a finite symmetric 6x6 matrix")
        if np.linalg.eigvalsh(M)[0] <= 0:
            raise InputError(f"{where}.stiffness: expected a positive definite 6x6 matrix")
        return tuple(tuple(float(v) for v in r) for r in M)
    raise InputError(f"{where}.stiffness: got {shown(K)!r}; expected 6 numbers (N/m, N·m/rad; .inf for rigid) "
                     "or a 6x6 matrix")


def _is_inf(v) -> bool:
    try:
        return math.isinf(float(v)) and float(v) > 0
    except (TypeError, ValueError):
        return False
