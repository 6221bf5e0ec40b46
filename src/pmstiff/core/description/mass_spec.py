"""The ``payload`` key of a sidecar (docs/format.md 3.7): a rigid mass carried by a frame.

The bodies' masses come from the URDF ``<inertial>`` elements and the members' from their
material's ``density``; this module parses the payload and checks the URDF's ``<inertial>``
elements by the same rules (:func:`check_urdf_inertials`). Every error names the file and key
(or link).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ..elasticity.elastic import positive
from .elastic_spec import number

_PAYLOAD_KEYS = ("frame", "mass", "com", "inertia")


@dataclass(frozen=True)
class Payload:
    """A rigid payload fixed to ``frame`` (``None``: the platform frame).

    ``mass`` (kg); ``com`` (3,) its centre of mass in ``frame`` (m); ``inertia`` (3, 3) about the
    COM, ``frame`` axes (kg·m²).
    """

    frame: str | None
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]


def parse_payload(spec, source: str) -> Payload | None:
    """The ``payload`` key, or ``None`` when absent.

    ``inertia``: a 3×3 matrix, or 6 numbers ``[ixx, iyy, izz, ixy, ixz, iyz]`` (the tensor's
    entries, as URDF's ``<inertia>``: ixy = −∫x·y dm); default zero (a point mass).

    Raises:
        InputError: naming ``source`` and the key.
    """
    if spec is None:
        return None
    where = f"{source}: key payload"
    if not isinstance(spec, dict):
        raise InputError(f"{where}: got {spec!r}; expected {{frame, mass: kg, com: [x, y, z] m, "
                         "inertia: kg·m^2}}")
    extra = sorted(set(spec) - set(_PAYLOAD_KEYS))
    if extra:
        raise InputError(f"{where}: unknown key(s) {extra}; expected {list(_PAYLOAD_KEYS)}")
    if "mass" not in spec:
        raise InputError(f"{where}: missing key mass (kg)")
    frame = spec.get("frame")
    if frame is not None and (not isinstance(frame, str) or not frame):
        raise InputError(f"{where}.frame: got {frame!r}; expected a frame name")
    mass = positive(spec["mass"], f"{where}.mass")
    com = spec.get("com", [0.0, 0.0, 0.0])
    if not isinstance(com, (list, tuple)) or len(com) != 3:
        raise InputError(f"{where}.com: got {com!r}; expected [x, y, z] (m) in the payload's frame")
    com = tuple(number(c, f"{where}.com[{i}]") for i, c in enumerate(com))
    I = inertia_matrix(spec.get("inertia", [0.0] * 6), f"{where}.inertia")
    return Payload(frame, mass, com, tuple(tuple(float(v) for v in r) for r in I))


#: Relative slack (of the largest principal moment) of the inertia checks: moments written with six
#: significant digits (a thin disc's I_xx + I_yy = I_zz) pass.
INERTIA_RTOL = 1e-5


def inertia_matrix(value, where: str) -> np.ndarray:
    """A physical rotational inertia (kg·m², about the COM) from a 3×3 matrix or the six entries
    ``[ixx, iyy, izz, ixy, ixz, iyz]``: symmetric, finite, principal moments non-negative and each at
    most the sum of the other two (zero moments allowed: a point mass, a thin rod), within
    :data:`INERTIA_RTOL`. Shared by the ``payload`` key and the URDF's ``<inertial>``.

    Raises:
        InputError: naming ``where`` and the value.
    """
    flat = isinstance(value, (list, tuple)) and len(value) == 6 and all(not isinstance(v, list) for v in value)
    square = isinstance(value, (list, tuple)) and len(value) == 3 and \
        all(isinstance(r, (list, tuple)) and len(r) == 3 for r in value)
    if flat:
        ixx, iyy, izz, ixy, ixz, iyz = (number(v, f"{where}[{i}]") for i, v in enumerate(value))
        I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    elif square:
        I = np.array([[number(v, f"{where}[{i}][{j}]") for j, v in enumerate(r)] for i, r in enumerate(value)])
    else:
        raise InputError(f"{where}: got {value!r}; expected a 3x3 matrix or [ixx, iyy, izz, ixy, ixz, iyz] "
                         "(kg·m^2, about the COM)")
    if not np.isfinite(I).all() or not np.allclose(I, I.T, rtol=1e-9, atol=0):
        raise InputError(f"{where}: got {I.tolist()}; expected a finite symmetric 3x3 inertia (kg·m^2)")
    ev = np.linalg.eigvalsh(I)
    slack = INERTIA_RTOL * max(float(np.abs(ev).max()), 1e-300)
    if ev[0] < -slack or ev[-1] > ev[0] + ev[1] + slack:
        raise InputError(f"{where}: principal moments {[float(f'{v:.6g}') for v in ev]} kg·m^2; expected "
                         "non-negative moments each at most the sum of the other two (a physical inertia)")
    return I


_INERTIA_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")


def check_urdf_inertials(root, source: str) -> None:
    """Every ``<inertial>`` of a parsed URDF (``xml.etree`` root): a ``<mass value>`` finite and > 0
    (kg), an ``<inertia>`` with all six entries (kg·m²) that make a physical inertia
    (:func:`inertia_matrix`), an ``<origin>`` of numbers (Pinocchio's parser would drop a malformed
    element with a log line, and the link's mass with it).

    Raises:
        InputError: naming ``source``, the link and the value.
    """
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        where = f"{source}: link {link.get('name')!r} <inertial>"
        mass = inertial.find("mass")
        if mass is None or mass.get("value") is None:
            raise InputError(f"{where}: no <mass value=...>; expected the link's mass (kg), or no <inertial> "
                             "for a massless link")
        positive(mass.get("value"), f"{where} <mass value>")
        inertia = inertial.find("inertia")
        if inertia is None or any(inertia.get(k) is None for k in _INERTIA_KEYS):
            raise InputError(f"{where}: no <inertia> with all of {', '.join(_INERTIA_KEYS)}; expected the inertia "
                             "about the COM (kg·m^2), zeros for a point mass")
        values = [number(inertia.get(k), f"{where} <inertia {k}>") for k in _INERTIA_KEYS]
        inertia_matrix(values, f"{where} <inertia>")
        origin = inertial.find("origin")
        for key in ("xyz", "rpy"):
            text = None if origin is None else origin.get(key)
            if text is not None:
                parts = text.split()
                if len(parts) != 3:
                    raise InputError(f"{where} <origin {key}>: got {text!r}; expected three numbers")
                for v in parts:
                    x = number(v, f"{where} <origin {key}={text!r}>")
                    if not np.isfinite(x):
                        raise InputError(f"{where} <origin {key}>: got {text!r}; expected finite numbers")
