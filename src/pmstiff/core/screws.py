"""Wrenches and twists: unit line and couple wrenches, reciprocal complements, load checks.

One 6-vector order throughout pmstiff, Pinocchio's: linear part first.
A twist is (v; ω), a wrench (f; m), both at one point with base axes; their
reciprocal product is f·v + m·ω = wᵀ·t.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError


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


def check_wrench(wrench) -> np.ndarray:
    """Validate an external load W_M = (F; M) at o, base axes (N, N·m): ``(..., 6)``.

    Raises:
        InputError: not numeric, last axis not 6, or not finite.
    """
    try:
        w = np.asarray(wrench, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"wrench {wrench!r}: expected 6 numbers (Fx, Fy, Fz, Mx, My, Mz)") from None
    if w.ndim == 0 or w.shape[-1] != 6:
        raise InputError(f"wrench of shape {w.shape}: expected 6 numbers (Fx, Fy, Fz, Mx, My, Mz) "
                         "on the last axis")
    if not np.isfinite(w).all():
        raise InputError(f"wrench {w.tolist() if w.size <= 12 else '...'}: expected finite numbers")
    return w
