"""The joint motions that keep every loop closed, over a batch of configurations.

:func:`jacobians` gives the closure rows' derivatives and a frame's Jacobian at each configuration (compiled
for a batch of :data:`pmstiff.core.kinematics.compiled_closure.MIN_POSES` or more, else numpy, the same numbers
to round-off). :func:`closure_motions` gives a basis of their null space: the answers that use it (rigid
statics, rates of the task coordinates) do not depend on which basis.

The basis is cheap where the first pose allows it: an independent set of closure rows and of dependent
joint columns, chosen once (pivoted QR at the first pose), and per pose one small solve,
N = [I on the independent columns; −A_RP⁻¹·A_RI on the dependent ones] (A: the length-scaled Jacobian,
R its rows, P and I its dependent and independent columns). A pose where that basis does not annul every
closure row (the rows' dependence changed, or A_RP is near singular) takes the orthonormal basis of the
SVD instead.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from . import compiled_closure, compiled_newton
from .batch_assembly import closure_error_batch
from .mobility import MOBILITY_RTOL

#: A pose's partitioned basis is kept where ‖A·N‖ ≤ this × ‖A‖·‖N‖ (max norms) and ‖N‖ ≤ :data:`GROWTH`.
ANNUL_RTOL = 1e-10
GROWTH = 1e6


def jacobians(linkage, qs: np.ndarray, frame_id: int) -> tuple[np.ndarray, np.ndarray]:
    """(``(n, m, nv)`` the closure rows' derivatives, ``(n, 6, nv)`` the LOCAL_WORLD_ALIGNED Jacobian of
    frame ``frame_id``, which must be one of :attr:`~pmstiff.core.kinematics.linkage.Linkage.kin_frames`) at
    ``qs`` ``(n, nq)``."""
    K = compiled_closure.for_batch(linkage, len(qs))
    if K is not None:
        return compiled_newton.jacobians(linkage, K, qs, linkage.kin_frames.index(frame_id))
    return closure_error_batch(linkage, qs)[1], linkage.frame_batch(qs, (frame_id,)).J[:, 0]


def closure_motions(linkage, qs: np.ndarray, Jc: np.ndarray | None = None) -> np.ndarray:
    """``(N, nv, d)`` a basis of the joint motions that keep every loop closed (actuators free), at ``qs``
    (``Jc``: the closure rows' derivatives there, if already evaluated).

    d is the mobility at the first pose; velocity coordinates are length-scaled
    (:attr:`pmstiff.core.kinematics.linkage.Linkage.v_scale`).
    """
    n, nv = len(qs), linkage.model.nv
    if Jc is None:
        Jc = closure_error_batch(linkage, qs)[1]
    if Jc.shape[1] == 0:
        return np.broadcast_to(np.eye(nv), (n, nv, nv)).copy()
    s = linkage.v_scale
    A = Jc * s
    sigma = np.linalg.svd(A[0], compute_uv=False)
    rank = int((sigma > MOBILITY_RTOL * sigma.max()).sum())
    rows = np.sort(scipy.linalg.qr(A[0].T, mode="r", pivoting=True)[1][:rank])
    cols = scipy.linalg.qr(A[0][rows], mode="r", pivoting=True)[1]
    dep, ind = np.sort(cols[:rank]), np.sort(cols[rank:])
    Ns = np.zeros((n, nv, nv - rank))
    Ns[:, ind, np.arange(nv - rank)] = 1.0
    AR = A[:, rows]
    try:
        Ns[:, dep] = -np.linalg.solve(AR[:, :, dep], AR[:, :, ind])
    except np.linalg.LinAlgError:                      # exactly singular somewhere: every pose by the SVD
        Ns[:] = np.nan
    size = np.abs(Ns).max((1, 2))
    with np.errstate(invalid="ignore"):
        kept = (np.abs(A @ Ns).max((1, 2)) <= ANNUL_RTOL * np.abs(A).max((1, 2)) * size) & (size <= GROWTH)
    if not kept.all():
        Ns[~kept] = _orthonormal(A[~kept], rank)
    return s[None, :, None] * Ns


def _orthonormal(A: np.ndarray, rank: int) -> np.ndarray:
    """``(n, nv, nv − rank)`` the trailing columns of the complete QR factor of Aᵀ where A has full row
    rank, else the trailing right singular vectors."""
    if rank == A.shape[1]:
        return np.linalg.qr(np.swapaxes(A, 1, 2), mode="complete")[0][:, :, rank:]
    return np.swapaxes(np.linalg.svd(A, full_matrices=True)[2][:, rank:], 1, 2)
