"""How lengths and angles read in messages: SI for the Python API, mm and deg on the CLI.

Errors and warnings are built where the bad value is found, deep in the library,
but are read by whoever called it. The library computes in SI and formats every
pose length and angle of a message through :func:`length` and :func:`angle`;
the command line wraps its run in :func:`display` ``("cli")`` so the same
messages come out in its own units (``beta = 90 deg: expected |beta| < 90 deg``).
Numbers are printed as plain ``%g`` numbers, never as ``np.float64(...)``.
"""

from __future__ import annotations

import contextlib
import contextvars
import math

import numpy as np

SYSTEMS = ("si", "cli")
MM_PER_M = 1e3
#: A deformation 6-vector (δx, δy, δz, δθ, δφ, δψ) from SI to the paper's units: m → mm, rad stays.
TO_PAPER = np.array([MM_PER_M] * 3 + [1.0] * 3)
TO_PAPER.flags.writeable = False

_system: contextvars.ContextVar[str] = contextvars.ContextVar("pmstiff_units", default="si")


@contextlib.contextmanager
def display(system: str):
    """Format the messages raised inside the block in ``system`` units ("si" or "cli")."""
    if system not in SYSTEMS:
        raise ValueError(f"units system {system!r}: expected one of {SYSTEMS}")
    token = _system.set(system)
    try:
        yield
    finally:
        _system.reset(token)


def system() -> str:
    """The units messages are formatted in now: ``"si"`` or ``"cli"``."""
    return _system.get()


def number(x, digits: int = 6) -> str:
    """A plain number, ``%g`` with ``digits`` significant digits (``inf``/``nan`` spelled out)."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return repr(x)
    return f"{x:.{digits}g}"


def length(x, digits: int = 6) -> str:
    """A length given in m: ``"0.6 m"`` (SI) or ``"600 mm"`` (CLI)."""
    if _system.get() == "cli":
        return f"{number(_scaled(x, MM_PER_M), digits)} mm"
    return f"{number(x, digits)} m"


def angle(x, digits: int = 6) -> str:
    """An angle given in rad: ``"0.523599 rad (30 deg)"`` (SI) or ``"30 deg"`` (CLI)."""
    deg = f"{number(_scaled(x, 180 / math.pi), digits)} deg"
    if _system.get() == "cli":
        return deg
    return f"{number(x, digits)} rad ({deg})"


def past_a_turn(angle) -> bool:
    """Whether an angle (rad) looks like degrees typed for radians: more than a full turn."""
    return abs(angle) > 2 * math.pi


def far_beyond(length, size: float) -> bool:
    """Whether a length (m) looks like mm typed for m: over 100 machine sizes ``size`` (m) and over 100 m."""
    return abs(length) > 100.0 * max(1.0, size)


def _scaled(x, factor):
    try:
        return float(x) * factor
    except (TypeError, ValueError, OverflowError):
        return x
