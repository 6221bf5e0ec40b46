"""What every OpenSees model here shares: the import of openseespy, a fresh 3-D model, the
beams' orientation vector, the option checks and the error measure against a reference."""

from __future__ import annotations

import atexit
import functools
import os
import sys

import numpy as np

from ..errors import InputError

INSTALL_HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"


DEFAULT_PENALTY = 1e6


def opensees():
    """The ``openseespy.opensees`` module, imported on first use.

    Raises:
        ImportError: openseespy is not installed or its system libraries
            (BLAS/LAPACK) are missing; the message carries the install hint.
    """
    try:
        import openseespy.opensees as ops  # deferred: openseespy (extra)
    except Exception as exc:  # ImportError, or RuntimeError/OSError for a missing libblas
        raise ImportError(f"the finite-element check needs openseespy ({exc.__class__.__name__}: "
                          f"{exc}); {INSTALL_HINT}") from exc
    quiet_exit()
    return ops


@functools.lru_cache(maxsize=None)
def quiet_exit() -> None:
    """OpenSees prints "Process 0 Terminating" on stderr as the interpreter exits, after every
    Python-level hook; so at exit, once openseespy is loaded, point fd 2 at /dev/null. Registered
    once, from the first import; exit hooks registered later run before it and keep stderr."""

    def quiet() -> None:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:
                pass
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), 2)
        except OSError:
            pass

    atexit.register(quiet)


def new_model(ops) -> None:
    """Wipe OpenSees and start a 3-D, 6-DOF model with the console output silenced."""
    ops.wipe()
    try:
        ops.logFile("/dev/null", "-noEcho")
    except Exception:  # pragma: no cover - older openseespy without logFile
        pass
    ops.model("basic", "-ndm", 3, "-ndf", 6)


def perpendicular(axis) -> np.ndarray:
    """A unit vector perpendicular to ``axis`` (3,), for a beam's local x–z plane."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    trial = np.eye(3)[int(np.argmin(np.abs(axis)))]
    v = trial - axis * (trial @ axis)
    return v / np.linalg.norm(v)


def check_options(elements, penalty) -> tuple[int, float]:
    """Validate the mesh size and the joint penalty factor.

    Raises:
        InputError: ``elements`` is not an integer >= 1 or ``penalty`` not a finite
            number > 0.
    """
    if isinstance(elements, bool) or not isinstance(elements, (int, np.integer)) or elements < 1:
        raise InputError(f"elements = {elements!r}: expected an integer >= 1 per limb link")
    if isinstance(penalty, bool) or not isinstance(penalty, (int, float)) or not (
            np.isfinite(penalty) and penalty > 0):
        raise InputError(f"penalty = {penalty!r}: expected a finite number > 0 "
                         "(joint stiffness / link stiffness)")
    return int(elements), float(penalty)


def relative_errors(D, D_ref, length: float | None = None) -> tuple[float, float]:
    """(translation, rotation) relative errors ‖D − D_ref‖/‖D_ref‖ of two (6,) deformations.

    The parts are measured separately (m and rad do not mix); a zero reference part
    gives the absolute error of that part. With ``length`` (m) the translation error is
    taken relative to max(‖δt_ref‖, length·‖δθ_ref‖), so that a load whose translation at
    o happens to nearly cancel is not divided by almost nothing.
    """
    D, D_ref = np.asarray(D, float), np.asarray(D_ref, float)
    out = []
    for sl in (slice(0, 3), slice(3, 6)):
        ref = np.linalg.norm(D_ref[..., sl], axis=-1)
        if length is not None and sl.start == 0:
            ref = np.maximum(ref, length * np.linalg.norm(D_ref[..., 3:], axis=-1))
        err = np.linalg.norm(D[..., sl] - D_ref[..., sl], axis=-1)
        out.append(float(np.max(np.where(ref > 0, err / np.where(ref > 0, ref, 1.0), err))))
    return out[0], out[1]
