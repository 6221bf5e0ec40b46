"""The ``payload`` key of a sidecar (docs/format.md 3.7): a rigid mass carried by a frame.

The bodies' masses come from the URDF ``<inertial>`` elements and the members' from their
material's ``density``; this module only parses the payload. Every error names the file and key.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .elastic import positive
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
    I = _inertia(spec.get("inertia", [0.0] * 6), f"{where}.inertia")
    return Payload(frame, mass, com, tuple(tuple(float(v) for v in r) for r in I))


def _inertia(value, where: str) -> np.ndarray:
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
        raise InputError(f"{where}: expected a finite symmetric 3x3 inertia (kg·m^2)")
    ev = np.linalg.eigvalsh(I)
    scale = max(float(ev[-1]), 0.0)
    if ev[0] < -1e-12 * scale or ev[-1] > (ev[0] + ev[1]) * (1 + 1e-9) + 1e-300 and scale > 0:
        raise InputError(f"{where}: principal moments {ev.tolist()} kg·m^2; expected non-negative moments "
                         "each at most the sum of the other two (a physical inertia)")
    return I
