"""Linear algebra on stacks of tiny matrices, vectorised over the batch axis.

NumPy's ``linalg`` calls LAPACK once per matrix of a stack; for 3×3…6×6 matrices that call
costs more than the arithmetic. These loops run over the (tiny) matrix dimension and do each
step for every pose at once. Inputs are ``(N, m, k)`` stacks.
"""

from __future__ import annotations

import numpy as np


def complement(T: np.ndarray, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal bases ``(N, m, m − k)`` of the complement of the columns of ``T`` ``(N, m, k)``.

    Householder QR. Also returns ``(N,)`` True where T has full column rank (|R_jj| > ``tol``,
    meant for O(1) entries).
    """
    N, m, k = T.shape
    A = np.array(T, float)
    Q = np.broadcast_to(np.eye(m), (N, m, m)).copy()
    good = np.ones(N, bool)
    for j in range(k):
        x = A[:, j:, j]
        nx = np.sqrt((x * x).sum(1))
        alpha = np.where(x[:, 0] >= 0, -nx, nx)
        v = x.copy()
        v[:, 0] -= alpha
        nv = np.sqrt((v * v).sum(1))
        v /= np.where(nv > 0, nv, 1.0)[:, None]
        A[:, j:, j + 1:] -= 2 * v[:, :, None] * (v[:, :, None] * A[:, j:, j + 1:]).sum(1)[:, None, :]
        Q[:, :, j:] -= 2 * (Q[:, :, j:] * v[:, None, :]).sum(2)[:, :, None] * v[:, None, :]
        good &= nx > tol
    return Q[:, :, k:], good


def spd_solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """X with A·X = B for symmetric positive definite ``A`` ``(N, k, k)``, ``B`` ``(N, k, r)``.

    Cholesky, vectorised over N. Non-positive pivots give NaN rows (the caller checks).
    """
    N, k, _ = A.shape
    Lc = np.zeros_like(A)
    with np.errstate(invalid="ignore", divide="ignore"):
        for j in range(k):
            d = A[:, j, j] - (Lc[:, j, :j] ** 2).sum(1)
            Lc[:, j, j] = np.sqrt(np.where(d > 0, d, np.nan))
            if j + 1 < k:
                Lc[:, j + 1:, j] = (A[:, j + 1:, j] - (Lc[:, j + 1:, :j] * Lc[:, None, j, :j]).sum(2)) \
                    / Lc[:, j, j][:, None]
        Y = np.empty_like(B, dtype=float)
        for j in range(k):                                  # forward: L·Y = B
            Y[:, j] = (B[:, j] - (Lc[:, j, :j, None] * Y[:, :j]).sum(1)) / Lc[:, j, j][:, None]
        X = np.empty_like(Y)
        for j in reversed(range(k)):                        # back: Lᵀ·X = Y
            X[:, j] = (Y[:, j] - (Lc[:, j + 1:, j, None] * X[:, j + 1:]).sum(1)) / Lc[:, j, j][:, None]
    return X
