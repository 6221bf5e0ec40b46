"""Compiled, parallel batch evaluation of K_M, D_M and κ on the paper's closed forms.

The same model as :func:`pmstiff.machines.upr_pru.stiffness.evaluate` with
``method="analytic"``; the per-pose formulas are in :mod:`.kernel`. Batches run
in parallel over all cores (numba ``prange`` over blocks of poses, each block
with its own scratch) and are streamed in chunks, so that the memory is the
outputs and nothing more. Tests hold it to the generic path to 1e-10.

Status codes per pose: 0 valid, 1 unreachable, 2 singular: a PRU link parallel
to x, or K_M not positive definite, or its balanced condition number above
:data:`pmstiff.core.stiffness.conditioning.SINGULAR_CONDITION` (the one threshold every
path applies). Values there are NaN.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ...core.spatial.screws import check_wrench
from ...core.stiffness.conditioning import SINGULAR_CONDITION
from ...deprecation import deprecated
from ...errors import InputError
from .design import Design
from .kernel import FASTMATH as _FM
from .kernel import (
    assemble,
    back,
    balanced_condition_one,
    compliance_r,
    compliance_t,
    exact_status,
    fill,
    pose,
    solve_half,
)
from .kinematics import SINGULAR_MARGIN, check_pose_arrays

VALID, UNREACHABLE, SINGULAR = 0, 1, 2
#: Poses per kernel call of the flat path when inputs are broadcast: bounds their copies
#: (contiguous inputs go in one call).
CHUNK = 1 << 18
#: Smaller batches run on one thread: waking a thread pool costs more than they take
#: (milliseconds on a busy machine).
PARALLEL_MIN_POSES = 32_768
_BLOCK = 512                 # poses per parallel task; scratch is allocated once per task
# numba's workqueue layer aborts on concurrent launches; one launch at a time per process
# (each launch already uses every core).
_LOCK = threading.Lock()


# Each parallel task runs a serial block function: the per-pose code is inlined there
# (numba's parfor analysis does not take the inlined tuples). A block is two passes. The
# first takes every pose as if valid, without branches, so that LLVM vectorises the κ loops
# (_flat_kappa, _grid_kappa, _grid_compliance) across poses: twice as fast or more. The
# second does the rare branchy work, the exact condition test where the trace bounds
# straddle the threshold (status 3) and NaN where a pose is not valid, with its own scratch.
# tests/test_batch.py checks that the κ loops compile to packed instructions.
@njit(cache=True, error_model="numpy", fastmath=_FM)
def _flat_kappa(start, stop, z, beta, gamma, w, mw, prm, kappa, status, limit):
    """κ and status 0–3 under one wrench w (6,) of scale mw: the loop that vectorises."""
    for k in range(start, stop):
        b, g = beta[k], gamma[k]
        code, c, m = pose(z[k], np.cos(b), np.sin(b), np.cos(g), np.sin(g), prm, limit)
        s, _ = solve_half(m, w)
        status[k] = code
        kappa[k] = 1.0 / s / mw / mw


@njit(cache=True, error_model="numpy", fastmath=_FM)
def _flat_general(start, stop, z, beta, gamma, w, wmax, prm, kappa, D, status, want_D, limit):
    """κ, status 0–3 and optionally D_M, under one wrench or one per pose. Not vectorised:
    the (n, 6) rows of D and w defeat LLVM's bounds analysis of the loop."""
    multi = w.shape[0] > 1
    for k in range(start, stop):
        iw = k if multi else 0
        b, g = beta[k], gamma[k]
        code, c, m = pose(z[k], np.cos(b), np.sin(b), np.cos(g), np.sin(g), prm, limit)
        s, y = solve_half(m, w[iw])
        mw = wmax[iw]
        status[k] = code
        kappa[k] = 1.0 / s / mw / mw
        if want_D:
            d = back(m, y)
            for i in range(6):
                D[k, i] = d[i] * mw


@njit(cache=True, error_model="numpy", fastmath=_FM)
def _exact(z, cb, sb, cg, sg, prm, K, Kb, limit):
    """The status of a pose whose trace bounds straddle ``limit`` (status 3): 0 or 2."""
    _, c = assemble(z, cb, sb, cg, sg, prm)
    return exact_status(c, K, Kb, limit)


@njit(cache=True, error_model="numpy", fastmath=_FM)
def _flat_block(start, stop, z, beta, gamma, w, wmax, prm, kappa, D, status, want_D, limit):
    # The wrench is scaled to max |w_i| = 1: κ and D_M scale back without overflow.
    if want_D or w.shape[0] > 1:
        _flat_general(start, stop, z, beta, gamma, w, wmax, prm, kappa, D, status, want_D, limit)
    else:
        _flat_kappa(start, stop, z, beta, gamma, w[0], wmax[0], prm, kappa, status, limit)
    K = np.empty((6, 6))
    Kb = np.empty((6, 6))
    for k in range(start, stop):
        code = status[k]
        if code == 3:
            b, g = beta[k], gamma[k]
            code = _exact(z[k], np.cos(b), np.sin(b), np.cos(g), np.sin(g), prm, K, Kb, limit)
            status[k] = code
        if code != 0:
            kappa[k] = np.nan
            if want_D:
                for i in range(6):
                    D[k, i] = np.nan


@njit(parallel=True, cache=True)
def _flat_kernel(z, beta, gamma, w, wmax, prm, kappa, D, status, want_D, limit):
    n = z.shape[0]
    for blk in prange((n + _BLOCK - 1) // _BLOCK):
        _flat_block(blk * _BLOCK, min(n, (blk + 1) * _BLOCK), z, beta, gamma, w, wmax, prm,
                    kappa, D, status, want_D, limit)


@njit(cache=True, error_model="numpy", fastmath=_FM)
def _stiffness_block(start, stop, z, beta, gamma, prm, out, status, check, limit):
    Kb = np.empty((6, 6))
    for k in range(start, stop):
        b, g = beta[k], gamma[k]
        K = out[k]
        if check:
            code, c, m = pose(z[k], np.cos(b), np.sin(b), np.cos(g), np.sin(g), prm, limit)
            if code == 3:
                code = exact_status(c, K, Kb, limit)
        else:                                                       # the kinematic status only
            code, c = assemble(z[k], np.cos(b), np.sin(b), np.cos(g), np.sin(g), prm)
        status[k] = code
        if code != 0:
            for i in range(6):
                for j in range(6):
                    K[i, j] = np.nan
        else:
            fill(c, K)


@njit(parallel=True, cache=True)
def _stiffness_kernel(z, beta, gamma, prm, out, status, check, limit):
    n = z.shape[0]
    for blk in prange((n + _BLOCK - 1) // _BLOCK):
        _stiffness_block(blk * _BLOCK, min(n, (blk + 1) * _BLOCK), z, beta, gamma, prm, out, status,
                         check, limit)


@njit(cache=True, error_model="numpy", fastmath=_FM)
def _grid_kappa(iz, ib, zs, cb, sb, cg, sg, w, wmax, prm, kappa, status, limit):
    """κ and status 0–3 along one γ row: the loop that vectorises."""
    for ig in range(kappa.shape[2]):
        code, c, m = pose(zs[iz], cb[ib], sb[ib], cg[ig], sg[ig], prm, limit)
        s, _ = solve_half(m, w)
        status[iz, ib, ig] = code
        kappa[iz, ib, ig] = 1.0 / s / wmax / wmax


@njit(cache=True, error_model="numpy", fastmath=_FM)
def _grid_compliance(iz, ib, zs, cb, sb, cg, sg, w, wmax, prm, kappa, status, ct, cr, limit):
    """As :func:`_grid_kappa`, with the largest eigenvalues of C_M's blocks (a loop of its
    own: under a runtime flag, LLVM would compute them masked on every row)."""
    for ig in range(kappa.shape[2]):
        code, c, m = pose(zs[iz], cb[ib], sb[ib], cg[ig], sg[ig], prm, limit)
        s, _ = solve_half(m, w)
        status[iz, ib, ig] = code
        kappa[iz, ib, ig] = 1.0 / s / wmax / wmax
        ct[iz, ib, ig] = compliance_t(m)
        cr[iz, ib, ig] = compliance_r(m)


@njit(cache=True, error_model="numpy", fastmath=_FM)
def _grid_row(iz, ib, zs, cb, sb, cg, sg, w, wmax, prm, kappa, status, cond, ct, cr,
              want_cond, want_comp, limit):
    if want_comp:
        _grid_compliance(iz, ib, zs, cb, sb, cg, sg, w, wmax, prm, kappa, status, ct, cr, limit)
    else:
        _grid_kappa(iz, ib, zs, cb, sb, cg, sg, w, wmax, prm, kappa, status, limit)
    K = np.empty((6, 6))
    Kb = np.empty((6, 6))
    for ig in range(kappa.shape[2]):
        code = status[iz, ib, ig]
        if code == 3:
            code = _exact(zs[iz], cb[ib], sb[ib], cg[ig], sg[ig], prm, K, Kb, limit)
            status[iz, ib, ig] = code
        if code != 0:
            kappa[iz, ib, ig] = np.nan
            if want_cond:
                cond[iz, ib, ig] = np.nan
            if want_comp:
                ct[iz, ib, ig] = np.nan
                cr[iz, ib, ig] = np.nan
        elif want_cond:
            _, c = assemble(zs[iz], cb[ib], sb[ib], cg[ig], sg[ig], prm)
            fill(c, K)
            cond[iz, ib, ig] = balanced_condition_one(K, Kb)


@njit(cache=True)
def _grid_serial(zs, cb, sb, cg, sg, w, wmax, prm, kappa, status, cond, ct, cr,
                 want_cond, want_comp, limit):
    nz, nb = kappa.shape[0], kappa.shape[1]
    for row in range(nz * nb):
        _grid_row(row // nb, row % nb, zs, cb, sb, cg, sg, w, wmax, prm, kappa, status, cond, ct, cr,
                  want_cond, want_comp, limit)


@njit(parallel=True, cache=True)
def _grid_kernel(zs, cb, sb, cg, sg, w, wmax, prm, kappa, status, cond, ct, cr,
                 want_cond, want_comp, limit):
    nz, nb = kappa.shape[0], kappa.shape[1]
    for row in prange(nz * nb):
        _grid_row(row // nb, row % nb, zs, cb, sb, cg, sg, w, wmax, prm, kappa, status, cond, ct, cr,
                  want_cond, want_comp, limit)


def _params(design: Design) -> np.ndarray:
    EA, GAs = design.E * design.area, design.G * design.k_shear * design.area
    EI, GJ = design.E * design.inertia, design.G * design.polar_inertia
    return np.array([design.l1, design.l2, design.l3, design.l4, design.l, EA, GAs, EI, GJ,
                     SINGULAR_MARGIN * design.l**2, 1.0 / GAs, 1.0 / EI, 1.0 / GJ, 1.0 / design.l,
                     design.d])            # a UPR stroke shorter than d is out of reach


def _scaled_wrench(wrench):
    """Wrench rows scaled to max |w_i| = 1 and their scales; InputError on a zero load."""
    w = check_wrench(wrench)
    wmax = np.abs(w).max(-1)
    if not (wmax > 0).all():
        raise InputError("wrench = (0, 0, 0, 0, 0, 0): the stiffness index needs a non-zero load")
    return w / wmax[..., None], wmax


def _chunks(shape, arrays, trailing=()):
    """Yield (start, stop, flat chunks) of arrays broadcast to ``shape`` (+ their trailing axes)."""
    n = int(np.prod(shape))
    views = [np.broadcast_to(a, shape + t) for a, t in zip(arrays, trailing or ((),) * len(arrays))]
    step = n if all(v.flags.c_contiguous for v in views) else CHUNK     # nothing to copy: one launch
    for s in range(0, n, max(step, 1)):
        e = min(n, s + step)
        out = []
        for v in views:
            tail = v.shape[len(shape):]
            if v.flags.c_contiguous:
                flat = v.reshape((n,) + tail)[s:e]
            else:                                          # a broadcast view: copy this chunk only
                flat = np.empty((e - s,) + tail)
                idx = np.unravel_index(np.arange(s, e), shape)
                flat[...] = v[idx]
            out.append(_readonly(flat))
        yield s, e, out


def _readonly(a) -> np.ndarray:
    """A C-contiguous float64 read-only view: one compiled signature for every input kind
    (and no numba FutureWarning on views of ``np.broadcast_arrays``)."""
    a = np.ascontiguousarray(a, dtype=np.float64).view()
    a.flags.writeable = False
    return a


def kappa(design: Design, z, beta, gamma, wrench, with_deformation: bool = False, _checked: bool = False):
    """κ (J⁻¹) over a batch of poses, with a status per pose (0 valid, 1 unreachable, 2 singular).

    Args:
        z, beta, gamma: poses (m, rad, rad), broadcast together and with the wrench.
        wrench: W_M at o, base axes (N, N·m), ``(6,)`` or ``(..., 6)``.
        with_deformation: also return D_M ``(..., 6)`` (m, rad).
        _checked: the poses are float arrays that :func:`check_pose_arrays` already passed
            (the callers in :mod:`.stiffness`), so they are not checked twice.

    Returns:
        ``(kappa, status)`` or ``(kappa, D, status)``; NaN where status ≠ 0.

    Raises:
        InputError: malformed poses or wrench, or a zero wrench.
    """
    w, wmax = _scaled_wrench(wrench)
    if not _checked:
        z, beta, gamma = check_pose_arrays(z, beta, gamma, copy=False)
    shape = np.broadcast_shapes(z.shape, w.shape[:-1])
    n = int(np.prod(shape))
    out_k, status = np.empty(n), np.empty(n, np.int8)
    D = np.empty((n, 6)) if with_deformation else np.empty((1, 6))
    prm = _params(design)
    arrays = (z, beta, gamma) + ((w, wmax) if w.ndim > 1 else ())
    trailing = ((), (), ()) + (((6,), ()) if w.ndim > 1 else ())
    for s, e, parts in _chunks(shape, arrays, trailing):
        zc, bc, gc = parts[:3]
        wc, mc = (parts[3], parts[4]) if w.ndim > 1 else (w.reshape(1, 6), np.atleast_1d(wmax))
        args = (zc, bc, gc, _readonly(wc), _readonly(mc), prm, out_k[s:e], D[s:e] if with_deformation else D,
                status[s:e], with_deformation, SINGULAR_CONDITION)
        if e - s < PARALLEL_MIN_POSES:
            _flat_block(0, e - s, *args)
        else:
            with _LOCK:
                _flat_kernel(*args)
    if with_deformation:
        return out_k.reshape(shape), D.reshape(shape + (6,)), status.reshape(shape)
    return out_k.reshape(shape), status.reshape(shape)


def stiffness(design: Design, z, beta, gamma, _check: bool = True, _checked: bool = False):
    """K_M ``(..., 6, 6)`` (SI) and status ``(...)`` over a batch of poses; NaN where status ≠ 0.

    ``_checked``: as in :func:`kappa`.

    Raises:
        InputError: malformed poses.
    """
    if not _checked:
        z, beta, gamma = check_pose_arrays(z, beta, gamma, copy=False)
    shape = z.shape
    out, status = np.empty((z.size, 6, 6)), np.empty(z.size, np.int8)
    prm = _params(design)
    for s, e, (zc, bc, gc) in _chunks(shape, (z, beta, gamma)):
        args = (zc, bc, gc, prm, out[s:e], status[s:e], _check, SINGULAR_CONDITION)
        if e - s < PARALLEL_MIN_POSES:
            _stiffness_block(0, e - s, *args)
        else:
            with _LOCK:
                _stiffness_kernel(*args)
    return out.reshape(shape + (6, 6)), status.reshape(shape)


@dataclass(frozen=True)
class GridResult:
    """κ and its companions on the grid z × β × γ, arrays ``(nz, nb, ng)``.

    Attributes:
        kappa: stiffness index (J⁻¹), NaN where cause ≠ 0. cause: why a κ is missing, 0 (valid),
            1 (unreachable) or 2 (singular), int8; the name of the same code in a sweep's dataset.
        condition: balanced condition number cond₂(S·K_M·S), or None if not asked.
        compliance_t, compliance_r: largest eigenvalue of the translational (m/N) and
            rotational (rad/(N·m)) 3×3 blocks of C_M = K_M⁻¹, or None if not asked.
    """

    kappa: np.ndarray
    cause: np.ndarray
    condition: np.ndarray | None = None
    compliance_t: np.ndarray | None = None
    compliance_r: np.ndarray | None = None

    @property
    def status(self) -> np.ndarray:
        """0.3's name of :attr:`cause` (deprecated, until 0.5)."""
        deprecated("GridResult.status", "GridResult.cause")
        return self.cause


def _axis(name: str, values, positive: bool = False) -> np.ndarray:
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {values!r}: expected a 1-D array of numbers") from None
    if a.ndim != 1 or not np.isfinite(a).all():
        raise InputError(f"{name} of shape {a.shape}: expected a 1-D array of finite numbers")
    if positive and not (a > 0).all():
        raise InputError(f"{name} = {a.min():.6g} m: expected positive heights")
    if not positive and not (np.abs(a) < np.pi / 2).all():
        raise InputError(f"{name} = {np.degrees(np.abs(a).max()):.6g} deg: expected |angle| < 90 deg")
    return np.ascontiguousarray(a)


def kappa_grid(design: Design, z, beta, gamma, wrench, condition: bool = False,
               compliance: bool = False) -> GridResult:
    """κ on the product grid of heights z ``(nz,)`` (m), β ``(nb,)`` and γ ``(ng,)`` (rad).

    Nothing but the outputs is allocated (no meshgrid), so the memory is 9 bytes per
    pose, plus 8 per extra field asked for.

    Args:
        wrench: one W_M ``(6,)`` at o, base axes (N, N·m).
        condition: also return the balanced condition number of K_M (an eigenvalue
            solve per pose: slower).
        compliance: also return the largest eigenvalues of C_M's 3×3 blocks.

    Raises:
        InputError: malformed axes or wrench, or a zero wrench.
    """
    w, wmax = _scaled_wrench(wrench)
    if w.shape != (6,):
        raise InputError(f"wrench of shape {w.shape}: expected one load of 6 numbers")
    zs, b, g = _axis("z", z, True), _axis("beta", beta), _axis("gamma", gamma)
    shape = (zs.size, b.size, g.size)
    kappa_ = np.empty(shape)
    status = np.empty(shape, np.int8)
    dummy = np.empty((1, 1, 1))
    cond = np.empty(shape) if condition else dummy
    ct, cr = (np.empty(shape), np.empty(shape)) if compliance else (dummy, dummy)
    args = (zs, np.cos(b), np.sin(b), np.cos(g), np.sin(g), w, float(wmax), _params(design),
            kappa_, status, cond, ct, cr, condition, compliance, SINGULAR_CONDITION)
    if kappa_.size < PARALLEL_MIN_POSES:
        _grid_serial(*args)
    else:
        with _LOCK:
            _grid_kernel(*args)
    return GridResult(kappa_, status, cond if condition else None,
                      ct if compliance else None, cr if compliance else None)
