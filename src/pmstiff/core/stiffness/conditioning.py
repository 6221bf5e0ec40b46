"""When a stiffness matrix counts as singular: one threshold for every path.

K_M mixes units (N/m, N/rad, N·m/rad), so its plain condition number depends on
the length unit. pmstiff measures it on the balanced matrix K̃ = S·K·S with
S = diag(1, 1, 1, 1/ℓ, 1/ℓ, 1/ℓ) and ℓ² = tr(K_rr)/tr(K_tt), the length that
makes the translational and rotational blocks' traces equal. cond₂(K̃) does not
change with the unit of length nor with a scaling of the stiffness, so a single
threshold serves a 1 mm flexure stage and a 10 m hexapod alike. Every path
(the generic engine and every machine's closed forms and compiled kernels)
applies :data:`SINGULAR_CONDITION` to this number.
"""

from __future__ import annotations

import numpy as np

#: K_M whose balanced condition number exceeds this is treated as singular.
SINGULAR_CONDITION = 1e10


def balance_length(K) -> np.ndarray:
    """ℓ = sqrt(tr K_rr / tr K_tt) (m), ``(...)`` for ``(..., 6, 6)``; NaN where undefined."""
    K = np.asarray(K, float)
    tt = np.trace(K[..., :3, :3], axis1=-2, axis2=-1)
    rr = np.trace(K[..., 3:, 3:], axis1=-2, axis2=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ell = np.sqrt(rr / tt)
    return np.where(np.isfinite(ell) & (ell > 0), ell, np.nan)


def balanced_condition(K) -> np.ndarray:
    """cond₂(S·K·S) of symmetric ``(..., 6, 6)`` stiffness matrices, ``(...)``.

    Infinite where K is not positive definite (or the balance is undefined),
    NaN where K holds NaN.
    """
    K = np.asarray(K, float)
    finite = np.isfinite(K).all((-1, -2))
    ell = balance_length(np.where(finite[..., None, None], K, np.eye(6)))
    ok = finite & np.isfinite(ell)
    s = np.ones(K.shape[:-1])
    s[..., 3:] = 1.0 / np.where(ok, ell, 1.0)[..., None]
    Kb = np.where(ok[..., None, None], K, np.eye(6)) * s[..., :, None] * s[..., None, :]
    lam = np.linalg.eigvalsh((Kb + np.swapaxes(Kb, -1, -2)) / 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = np.where(lam[..., 0] > 0, lam[..., -1] / lam[..., 0], np.inf)
    cond = np.where(ok, cond, np.inf)
    return np.where(finite, cond, np.nan)


def is_singular(K) -> np.ndarray:
    """``(...)`` True where K_M is singular by :data:`SINGULAR_CONDITION` (or not finite)."""
    cond = balanced_condition(K)
    return ~(cond <= SINGULAR_CONDITION)
