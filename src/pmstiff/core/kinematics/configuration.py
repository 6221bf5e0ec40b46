"""What a configuration ``q`` must be: the one check behind :meth:`pmstiff.core.kinematics.linkage.Linkage.check_q`.

A configuration is Pinocchio's ``(nq,)`` vector of the mechanism's model, or a batch ``(N, nq)``
of them. Every row must be

- real and finite numbers (strings, booleans and complex numbers are refused, not converted);
- normalised where the joint has a normalised part: the quaternion (x, y, z, w) of a spherical
  or free-flyer joint and the (cos, sin) pair of a continuous one, within :data:`UNIT_TOL`
  (``pin.integrate`` keeps them so; a zero quaternion is no rotation at all);
- and, where the computation needs the loops closed (stiffness, deformation, modes, loads),
  assembled: the closure residual (m | rad, as :meth:`Linkage.closure_residual`) at most
  :data:`ASSEMBLED_TOL` × max(1, length scale), as :class:`pmstiff.core.loads.nonlinear.Statics` always
  asked. :meth:`Linkage.assemble` leaves 1e-12: the margin takes round-off, not an open loop.

The residual is evaluated for the whole batch at once (:func:`pmstiff.core.kinematics.batch_assembly.closure_error_batch`).
With ``on_invalid="nan"`` a row that fails becomes a NaN row instead of an error.
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError
from . import compiled_closure, compiled_newton
from .batch_assembly import closure_error_batch

ASSEMBLED_TOL = 1e-9      # closure residual per unit of max(1, length scale) that counts as assembled
UNIT_TOL = 1e-9           # |norm − 1| of a quaternion or (cos, sin) pair


def _short(a) -> str:
    """A received value for a message: its first 12 numbers, or its repr (at most 80 characters)."""
    try:
        flat = np.ravel(a)
        if flat.dtype.kind not in "biufc":
            raise TypeError
        items = [str(v) if isinstance(v, bool) else f"{v:.6g}" for v in flat[:12].tolist()]
        if np.ndim(a) == 0:
            return items[0]
        return f"({', '.join(items)}{', ...' if flat.size > 12 else ''})"
    except (TypeError, ValueError):
        text = repr(a)
        return text if len(text) <= 80 else text[:77] + "..."


def unit_blocks(model) -> tuple[tuple[str, int, int, str], ...]:
    """``(joint name, first q index, size, what)`` of every normalised part of ``model``'s q."""
    out = []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.nq == jm.nv:
            continue
        kind, name = jm.shortname(), model.names[j]
        if "FreeFlyer" in kind:
            out.append((name, jm.idx_q + 3, 4, "quaternion (x, y, z, w)"))
        elif "Planar" in kind:
            out.append((name, jm.idx_q + 2, 2, "(cos, sin) pair"))
        elif "Spherical" in kind and jm.nq == 4:
            out.append((name, jm.idx_q, 4, "quaternion (x, y, z, w)"))
        elif jm.nq == 2 and jm.nv == 1:
            out.append((name, jm.idx_q, 2, "(cos, sin) pair"))
    return tuple(out)


def as_array(mech, q, batch: bool) -> np.ndarray:
    """``q`` as floats of shape ``(nq,)`` (or ``(N, nq)`` with ``batch``); no check of the values.

    Raises:
        InputError: not real numbers, or the wrong shape.
    """
    nq = mech.model.nq
    try:
        raw = np.asarray(q)
    except (TypeError, ValueError):
        raw = None
    if raw is None or raw.dtype.kind not in "iuf":
        kind = "O" if raw is None else raw.dtype.kind
        what = {"U": " (text)", "S": " (bytes)", "b": " (booleans)", "c": " (complex numbers)"}.get(
            kind, "" if q is None else " (not an array of numbers)" if kind == "O" else f" ({raw.dtype.name})")
        raise InputError(f"configuration {_short(q)}{what}: expected {nq} real numbers (rad | m) for {mech.name}")
    qa = raw.astype(float)
    if qa.ndim == 0 or qa.shape[-1] != nq or qa.ndim > (2 if batch else 1):
        raise InputError(f"configuration of shape {qa.shape}: expected ({nq},)" + (f" or (N, {nq})" if batch else "")
                         + f" for {mech.name}")
    return qa


def check(mech, q, batch: bool = False, assembled: bool = False, on_invalid: str = "raise") -> np.ndarray:
    """:meth:`pmstiff.core.kinematics.linkage.Linkage.check_q` (see there)."""
    if on_invalid not in ("raise", "nan"):
        raise InputError(f"on_invalid = {on_invalid!r}: expected 'raise' or 'nan'")
    qa = as_array(mech, q, batch)
    qs = qa.reshape(-1, mech.model.nq)
    finite = np.isfinite(qs).all(1)
    ok = finite.copy()
    blocks = []                                       # (joint, first index, size, what, norms (N,))
    for name, i0, size, what in mech.unit_blocks:
        norm = np.linalg.norm(np.where(finite[:, None], qs[:, i0:i0 + size], 1.0), axis=1)
        ok &= np.abs(norm - 1.0) <= UNIT_TOL
        blocks.append((name, i0, size, what, norm))
    worst = res = None
    tol = ASSEMBLED_TOL * max(1.0, mech.length_scale)
    if assembled and mech.closures and ok.any():
        res = np.zeros((len(qs), sum(6 if c.kind == "6d" else 3 for c in mech.closures)))
        res[ok] = residuals(mech, qs[ok])
        worst = np.abs(res).max(1)
        ok &= worst <= tol
    if ok.all():
        return qa
    if on_invalid == "nan":
        qs = qs.copy()
        qs[~ok] = np.nan
        return qs.reshape(qa.shape)
    i = int(np.flatnonzero(~ok)[0])
    where = f"{mech.name}: configuration {i} of the batch" if qa.ndim == 2 else f"{mech.name}: configuration"
    if not finite[i]:
        j = int(np.flatnonzero(~np.isfinite(qs[i]))[0])
        raise InputError(f"{where} {_short(qs[i])} is not finite (q[{j}] = {qs[i, j]}); expected finite numbers "
                         "(rad | m)")
    for name, i0, size, what, norm in blocks:
        if not abs(norm[i] - 1.0) <= UNIT_TOL:
            raise InputError(f"{where}: joint {name!r} has a {what} (q[{i0}:{i0 + size}] = "
                             f"{_short(qs[i, i0:i0 + size])}) of norm {norm[i]:.6g}; expected norm 1 "
                             f"(within {UNIT_TOL:g})")
    raise InputError(f"{where}: closure residual {worst[i]:.3g} (m | rad) at closure {_closure_at(mech, res[i])}, "
                     f"above {tol:.3g}; expected an assembled configuration (Mechanism.assemble)")


def residuals(mech, qs: np.ndarray) -> np.ndarray:
    """``(n, m)`` the closure rows (m | rad) at every configuration of ``qs`` ``(n, nq)`` (compiled where the
    mechanism's batches are)."""
    K = compiled_closure.for_batch(mech, len(qs))
    if K is not None:
        return compiled_newton.residuals(mech, K, qs)
    return closure_error_batch(mech, qs, jacobians=False)[0]


def _closure_at(mech, r: np.ndarray) -> str:
    """``[frame1, frame2]`` of the closure whose rows hold the largest entry of ``r`` ``(m,)``."""
    k, worst, best = 0, -1.0, mech.closures[0]
    for c in mech.closures:
        size = 6 if c.kind == "6d" else 3
        v = float(np.abs(r[k:k + size]).max())
        if v > worst:
            worst, best = v, c
        k += size
    return f"[{best.frame1}, {best.frame2}]"
