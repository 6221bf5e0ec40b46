"""Design parameters of a 2UPR–2PRU manipulator, in SI units.

``Design()`` is the paper's Table 1; ``Design.prototype()`` is the small design
of the helical-trajectory check (paper Section 2.2).
"""

from __future__ import annotations

import dataclasses
import decimal
import hashlib
import math
import numbers
import sys
import warnings
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from ...deprecation import deprecated
from ...errors import DesignError, InputError, PmStiffWarning

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

_POSITIVE = ("l1", "l2", "l3", "l4", "l", "d", "E", "G")
_LENGTHS = ("l1", "l2", "l3", "l4", "l", "d")
_MODULI = ("E", "G")
#: Lengths (m) a design may have at all: 1 µm to 1 km. Beyond, the closed forms lose every
#: digit (l³ and d⁴ leave the float range) and the geometry is no machine; a DesignError.
LENGTH_RANGE = (1e-6, 1e3)
#: Moduli (Pa) a design may have at all: from 1 Pa (a soft gel) to 1e13 Pa (ten times diamond).
MODULUS_RANGE = (1.0, 1e13)
#: Plausible but suspicious, a PmStiffWarning: a length above this (m), or a modulus below
#: this (Pa): the signs of a design written in mm (l1 = 250) or in MPa (E = 210000).
SUSPICIOUS_LENGTH = 100.0
SUSPICIOUS_MODULUS = 1e6
_UNITS = {"l1": "m", "l2": "m", "l3": "m", "l4": "m", "l": "m", "d": "m", "h": "m",
          "E": "Pa", "G": "Pa", "nu": "", "shear_coefficient": "",
          "z_range": "m", "beta_limit": "rad", "gamma_limit": "rad", "name": ""}


@dataclass(frozen=True)
class Design:
    """Geometry and material of a 2UPR–2PRU manipulator (SI units).

    Attributes:
        l1: oA1 = oA2, half-width of the platform along v (m).
        l2: OB1 = OB2, half-distance of the UPR base joints along y (m).
        l3: oA3 = oA4, half-width of the platform along u (m).
        l4: OB3' = OB4', distance of the PRU slider guides from O along x (m).
        l: B3A3 = B4A4, length of the PRU links (m).
        d: diameter of the solid circular section of every limb link (m).
        E: Young's modulus (Pa). G: shear modulus (Pa). nu: Poisson's ratio.
        shear_coefficient: effective shear area A_s = k·A; ``None`` gives
            Cowper's k = 6(1+ν)/(7+6ν) for a solid circle (the paper does not state k).
        h: tool offset oo' along the platform normal w (m).
        z_range: operational heights (z_min, z_max) of o used for joint limits (m).
        beta_limit, gamma_limit: orientation range ±limit (rad), Table 1's ±2π/9.
        name: a label for reports.

    Lengths must lie in :data:`LENGTH_RANGE` (1 µm … 1 km; ``h`` may be 0 or
    negative, within ±1 km), E and G in :data:`MODULUS_RANGE`. Any real number type is
    accepted (``float``, ``int``, ``numpy.float32``, ...) and stored as ``float``.

    Raises:
        DesignError: a field is not a real number in its physical range (the message
            names the field); booleans, strings and complex numbers are refused.

    Warns:
        PmStiffWarning: a length above 100 m or a modulus below 1e6 Pa (a design written
            in mm or MPa rather than SI).
    """

    l1: float = 0.250
    l2: float = 0.400
    l3: float = 0.200
    l4: float = 0.320
    l: float = 0.670
    d: float = 0.050
    E: float = 210e9
    G: float = 80e9
    nu: float = 0.33
    shear_coefficient: float | None = None
    h: float = 0.0
    z_range: tuple[float, float] = (0.450, 0.750)
    beta_limit: float = 2 * math.pi / 9
    gamma_limit: float = 2 * math.pi / 9
    name: str = field(default="Table 1 (paper)")

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "name":
                if not isinstance(value, str):
                    raise DesignError(f"design field 'name' = {value!r}: expected a string")
                continue
            if f.name == "shear_coefficient" and value is None:
                continue
            if f.name == "z_range":
                _check_z_range(value)
                object.__setattr__(self, "z_range", tuple(float(v) for v in value))
                continue
            object.__setattr__(self, f.name, _check_number(f.name, value))
        for name in _POSITIVE:
            if not getattr(self, name) > 0:
                raise DesignError(
                    f"design field {name!r} = {_g(getattr(self, name))} {_UNITS[name]}: expected > 0")
        for names, (lo, hi) in ((_LENGTHS, LENGTH_RANGE), (_MODULI, MODULUS_RANGE)):
            for name in names:
                if not lo <= getattr(self, name) <= hi:
                    raise DesignError(f"design field {name!r} = {_g(getattr(self, name))} "
                                      f"{_UNITS[name]}: expected {lo:g} <= {name} <= {hi:g} "
                                      f"{_UNITS[name]} (design files are in SI units)")
        if not abs(self.h) <= LENGTH_RANGE[1]:
            raise DesignError(f"design field 'h' = {_g(self.h)} m: expected |h| <= "
                              f"{LENGTH_RANGE[1]:g} m (design files are in SI units)")
        if not self.z_range[1] <= LENGTH_RANGE[1]:
            raise DesignError(f"design field 'z_range' = ({_g(self.z_range[0])}, "
                              f"{_g(self.z_range[1])}) m: expected z_max <= {LENGTH_RANGE[1]:g} m")
        if not 0 < self.nu < 0.5:
            raise DesignError(f"design field 'nu' = {self.nu!r}: expected 0 < nu < 0.5")
        if self.shear_coefficient is not None and not 0 < self.shear_coefficient <= 1:
            raise DesignError(f"design field 'shear_coefficient' = {self.shear_coefficient!r}: "
                              "expected 0 < k <= 1 (or None for Cowper's value)")
        for name in ("beta_limit", "gamma_limit"):
            if not 0 < getattr(self, name) < math.pi / 2:
                raise DesignError(f"design field {name!r} = {_g(getattr(self, name))} rad: "
                                  "expected 0 < limit < pi/2")
        self._warn_units()

    def _warn_units(self) -> None:
        long = [n for n in _LENGTHS + ("h",) if abs(getattr(self, n)) > SUSPICIOUS_LENGTH]
        if self.z_range[1] > SUSPICIOUS_LENGTH:
            long.append("z_range")
        if long:
            warnings.warn(PmStiffWarning(
                f"design {self.name!r}: {', '.join(f'{n} = {_g(_value(self, n))} m' for n in long)}"
                f" is over {SUSPICIOUS_LENGTH:g} m; design files are in SI units (m), not mm"),
                stacklevel=4)
        soft = [n for n in _MODULI if getattr(self, n) < SUSPICIOUS_MODULUS]
        if soft:
            warnings.warn(PmStiffWarning(
                f"design {self.name!r}: {', '.join(f'{n} = {_g(getattr(self, n))} Pa' for n in soft)}"
                f" is under {SUSPICIOUS_MODULUS:g} Pa; design files are in SI units (Pa), not MPa"),
                stacklevel=4)

    # -- derived section properties -------------------------------------------------
    @property
    def k_shear(self) -> float:
        """Shear coefficient in use: the field, or Cowper's 6(1+ν)/(7+6ν)."""
        if self.shear_coefficient is not None:
            return float(self.shear_coefficient)
        return 6 * (1 + self.nu) / (7 + 6 * self.nu)

    @property
    def area(self) -> float:
        """Section area A = πd²/4 (m²)."""
        return math.pi * self.d**2 / 4

    @property
    def inertia(self) -> float:
        """Second moment of area I = πd⁴/64 (m⁴), either bending axis."""
        return math.pi * self.d**4 / 64

    @property
    def polar_inertia(self) -> float:
        """Polar moment J = πd⁴/32 (m⁴), the torsion constant of a solid circle."""
        return math.pi * self.d**4 / 32

    # -- constructors and files ------------------------------------------------------
    @classmethod
    def prototype(cls) -> "Design":
        """The small design of the paper's helix check (l1 = 27, l2 = 80, l3 = 34,
        l4 = 70, l = 85, h = 30 mm); section and heights are ours (d = 5 mm)."""
        return cls(l1=0.027, l2=0.080, l3=0.034, l4=0.070, l=0.085, d=0.005, h=0.030,
                   z_range=(0.085, 0.155), name="helix prototype (paper Sec. 2.2)")

    def replace(self, **changes) -> "Design":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Plain fields (SI), ``shear_coefficient`` omitted when None."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        if out["shear_coefficient"] is None:
            del out["shear_coefficient"]
        out["z_range"] = list(out["z_range"])
        return out

    def to_toml(self, path: str | Path | None = None) -> str:
        """The design as TOML text in SI units; written to ``path`` when given.

        Raises:
            InputError: ``path`` cannot be written.
        """
        lines = ["# pmstiff design, SI units (m, Pa, rad)"]
        for key, value in self.to_dict().items():
            if isinstance(value, str):
                lines.append(f"{key} = {_toml_string(value)}")
            elif isinstance(value, list):
                lines.append(f"{key} = [{', '.join(repr(float(v)) for v in value)}]")
            else:
                unit = _UNITS[key]
                lines.append(f"{key} = {float(value)!r}" + (f"  # {unit}" if unit else ""))
        text = "\n".join(lines) + "\n"
        if path is not None:
            try:
                Path(path).write_text(text, encoding="utf-8")
            except (OSError, TypeError) as exc:
                raise InputError(f"design file {str(path)!r}: cannot write it "
                                 f"({getattr(exc, 'strerror', None) or exc})") from None
        return text

    @classmethod
    def from_toml(cls, path: str | Path) -> "Design":
        """Read a design written by :meth:`to_toml` (missing fields keep Table 1's value).

        Raises:
            DesignError: the file is missing, is not TOML, or has an unknown or bad field.
        """
        if not isinstance(path, (str, Path)) or str(path) == "":
            raise DesignError(f"design file {path!r}: expected a path (str or pathlib.Path) "
                              "to a TOML file")
        path = Path(path)
        if path.is_dir():
            raise DesignError(f"design file {str(path)!r} is a folder: expected a TOML file")
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise DesignError(f"design file {str(path)!r} does not exist") from None
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise DesignError(f"design file {str(path)!r} is not valid TOML: "
                              f"{str(exc).splitlines()[0]}") from None
        except OSError as exc:
            raise DesignError(f"design file {str(path)!r} cannot be read: "
                              f"{exc.strerror or exc}") from None
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise DesignError(f"design file {str(path)!r} has unknown field(s) {unknown}: "
                              f"expected some of {sorted(known)}")
        if "z_range" in data:
            data["z_range"] = tuple(data["z_range"]) if isinstance(data["z_range"], list) else data["z_range"]
        return cls(**data)

    def digest(self) -> str:
        """A short hash of the fields, to name a design in reports."""
        return hashlib.sha256(self.to_toml().encode()).hexdigest()[:12]


def as_design(manip) -> Design:
    """The :class:`Design` the paper machine's functions take.

    A :class:`~pmstiff.Manipulator` (anything whose ``.design`` is a Design) is still accepted, with a
    DeprecationWarning pointing at the first caller outside pmstiff: pass its ``.design``
    (``method="pinocchio"`` builds the design's Manipulator itself, once).

    Raises:
        InputError: ``manip`` is neither.

    Warns:
        DeprecationWarning: ``manip`` is a Manipulator (deprecated in 0.4.0).
    """
    if isinstance(manip, Design):
        return manip
    design = getattr(manip, "design", None)
    if isinstance(design, Design):
        deprecated("passing a Manipulator where the 2UPR-2PRU's functions take a pmstiff.Design",
                   "manip.design (method='pinocchio' builds its Manipulator)", stacklevel=_outside_stacklevel() + 1)
        return design
    text = repr(manip)
    raise InputError(f"manip = {text if len(text) <= 60 else text[:57] + '...'}: expected a "
                     "pmstiff.Design or a pmstiff.Manipulator")


def _outside_stacklevel() -> int:
    """The ``stacklevel`` of the first frame outside pmstiff, seen from :func:`as_design`'s caller."""
    frame, level = sys._getframe(2), 2
    while frame is not None and frame.f_globals.get("__name__", "").startswith("pmstiff."):
        frame, level = frame.f_back, level + 1
    return level


def _g(x) -> str:
    return repr(float(x))                 # plain: "0.25", "-3.0", "1e+308", never np.float64(...)


def _value(design: Design, name: str):
    return design.z_range[1] if name == "z_range" else getattr(design, name)


def _real(value) -> float | None:
    """``value`` as a float if it is a real number of any type (float, int, numpy scalars or
    0-d arrays, Fraction, Decimal), else None; booleans are not lengths."""
    if isinstance(value, (bool, np.bool_)):
        return None
    if isinstance(value, (numbers.Real, decimal.Decimal)):
        return float(value)
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        return float(value)
    return None


def _check_number(name: str, value) -> float:
    x = _real(value)
    if x is None:
        text = repr(value.item() if isinstance(value, np.generic) else value)   # True, not np.True_
        raise DesignError(f"design field {name!r} = {text if len(text) <= 60 else text[:57] + '...'}: "
                          f"expected a real number ({_UNITS.get(name) or 'dimensionless'})")
    if not math.isfinite(x):
        raise DesignError(f"design field {name!r} = {x!r}: expected a finite number "
                          f"({_UNITS.get(name) or 'dimensionless'})")
    return x


def _check_z_range(value) -> None:
    if not isinstance(value, (tuple, list, np.ndarray)) or len(value) != 2:
        raise DesignError(f"design field 'z_range' = {value!r}: expected (z_min, z_max) in m")
    value = tuple(_check_number("z_range", v) for v in value)
    if not 0 < value[0] < value[1]:
        raise DesignError(f"design field 'z_range' = ({_g(value[0])}, {_g(value[1])}) m: "
                          "expected 0 < z_min < z_max")


def _toml_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
