"""Tiny dense linear algebra for the compiled stiffness pass, one matrix at a time (numba).

The per-pose counterparts of :mod:`pmstiff.core.stiffness.stacked` (Householder complement, Cholesky
solve, NaN on a non-positive pivot) and of the decisions of :mod:`pmstiff.core.stiffness.energy` and
:mod:`pmstiff.core.stiffness.conditioning` (a triangular factor's condition bound, an eigenvalue ratio
against a threshold): plain loops, no LAPACK call, so that a pose's bits do not depend on the
thread that computes it. An eigenvalue ratio is first bracketed from traces (λ_max within
[max A_ii, tr A], λ_min within [1/tr A⁻¹, 1/max (A⁻¹)_ii]); only a ratio within that bracket of the
threshold takes the cyclic Jacobi eigenvalues, which are accurate to round-off as LAPACK's.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def complement(T, tol, W, A, V):
    """An orthonormal basis ``W`` ``(m, m − k)`` of the complement of the columns of ``T`` ``(m, k)``: the
    trailing columns of Q of its Householder QR (the reflectors of :func:`pmstiff.core.stiffness.stacked.complement`,
    applied last first to the identity's trailing columns); ``A`` ``(m, k)``, ``V`` ``(k, m)`` work. Returns
    True where T has full column rank (every |R_jj| > ``tol``)."""
    m, k = T.shape
    A[:, :] = T
    good = True
    for j in range(k):
        nx = 0.0
        for i in range(j, m):
            nx += A[i, j] * A[i, j]
        nx = np.sqrt(nx)
        alpha = -nx if A[j, j] >= 0 else nx
        nv = 0.0
        for i in range(j, m):
            V[j, i] = A[i, j] - alpha if i == j else A[i, j]
            nv += V[j, i] * V[j, i]
        nv = np.sqrt(nv)
        s = nv if nv > 0 else 1.0
        for i in range(j, m):
            V[j, i] /= s
        for c in range(j + 1, k):
            d = 0.0
            for i in range(j, m):
                d += V[j, i] * A[i, c]
            for i in range(j, m):
                A[i, c] -= 2 * V[j, i] * d
        good &= nx > tol
    W[:, :] = 0.0
    for c in range(m - k):
        W[k + c, c] = 1.0
    for j in range(k - 1, -1, -1):
        for c in range(m - k):
            d = 0.0
            for i in range(j, m):
                d += V[j, i] * W[i, c]
            for i in range(j, m):
                W[i, c] -= 2 * V[j, i] * d
    return good


@numba.njit(cache=True)
def cholesky(A, L):
    """A = L·Lᵀ of symmetric ``A`` ``(n, n)`` into the lower triangle of ``L``; False at a non-positive
    pivot (L then holds NaN from there on, as :func:`pmstiff.core.stiffness.stacked.spd_solve`)."""
    n = A.shape[0]
    ok = True
    for j in range(n):
        d = A[j, j]
        for c in range(j):
            d -= L[j, c] * L[j, c]
        if not d > 0:
            ok = False
        L[j, j] = np.sqrt(d) if d > 0 else np.nan
        for i in range(j + 1, n):
            acc = A[i, j]
            for c in range(j):
                acc -= L[i, c] * L[j, c]
            L[i, j] = acc / L[j, j]
    return ok


@numba.njit(cache=True)
def cholesky_solve(L, B):
    """Overwrite ``B`` ``(n, r)`` with (L·Lᵀ)⁻¹·B."""
    n, r = B.shape
    for c in range(r):
        for i in range(n):
            acc = B[i, c]
            for k in range(i):
                acc -= L[i, k] * B[k, c]
            B[i, c] = acc / L[i, i]
        for i in range(n - 1, -1, -1):
            acc = B[i, c]
            for k in range(i + 1, n):
                acc -= L[k, i] * B[k, c]
            B[i, c] = acc / L[i, i]


@numba.njit(cache=True)
def inverse_diagonal(L):
    """(tr((L·Lᵀ)⁻¹), the largest diagonal entry of (L·Lᵀ)⁻¹) of a Cholesky factor ``L`` ``(n, n)``:
    column by column of L⁻¹, (A⁻¹)_ii = ‖L⁻¹·e_i‖²... summed over the rows of L⁻¹'s column i."""
    n = L.shape[0]
    X = np.zeros((n, n))
    for c in range(n):
        for i in range(c, n):
            acc = 1.0 if i == c else 0.0
            for k in range(c, i):
                acc -= L[i, k] * X[k, c]
            X[i, c] = acc / L[i, i]
    tr, top = 0.0, 0.0
    for i in range(n):                                  # (A⁻¹)_ii = Σ_k (L⁻¹)_ki²
        d = 0.0
        for k in range(i, n):
            d += X[k, i] * X[k, i]
        tr += d
        top = max(top, d)
    return tr, top


@numba.njit(cache=True)
def eigenvalues(A, out):
    """Eigenvalues of symmetric ``A`` ``(n, n)`` into ``out`` ``(n,)``, ascending (cyclic Jacobi, to round-off)."""
    n = A.shape[0]
    B = A.copy()
    for _ in range(60):
        off, scale = 0.0, 0.0
        for i in range(n):
            scale += B[i, i] * B[i, i]
            for j in range(i + 1, n):
                off += B[i, j] * B[i, j]
        if off <= 1e-30 * scale:
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = B[p, q]
                if abs(apq) <= 1e-18 * np.sqrt(abs(B[p, p] * B[q, q])):
                    B[p, q] = B[q, p] = 0.0
                    continue
                theta = (B[q, q] - B[p, p]) / (2.0 * apq)
                t = (1.0 if theta >= 0 else -1.0) / (abs(theta) + np.sqrt(theta * theta + 1.0))
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):
                    bkp, bkq = B[k, p], B[k, q]
                    B[k, p], B[k, q] = c * bkp - s * bkq, s * bkp + c * bkq
                for k in range(n):
                    bpk, bqk = B[p, k], B[q, k]
                    B[p, k], B[q, k] = c * bpk - s * bqk, s * bpk + c * bqk
    for i in range(n):
        out[i] = B[i, i]
    out.sort()


@numba.njit(cache=True)
def _brackets(A, L):
    """(low, high) with low ≤ λ_min/λ_max ≤ high for symmetric positive definite ``A`` (Cholesky factor
    ``L``): λ_max within [max A_ii, tr A], λ_min within [1/tr A⁻¹, 1/max (A⁻¹)_ii]."""
    n = A.shape[0]
    tr, top = 0.0, 0.0
    for i in range(n):
        tr += A[i, i]
        top = max(top, A[i, i])
    ti, top_inv = inverse_diagonal(L)
    return 1.0 / (ti * tr), 1.0 / (top_inv * top)


@numba.njit(cache=True)
def ratio_above(A, L, threshold):
    """Whether λ_min/λ_max of symmetric positive semi-definite ``A`` ``(n, n)`` exceeds ``threshold``
    (False where A is not positive definite); ``L`` ``(n, n)`` work."""
    n = A.shape[0]
    if not cholesky(A, L):
        return False
    low, high = _brackets(A, L)
    if low > threshold:
        return True
    if high <= threshold:
        return False
    ev = np.empty(n)
    eigenvalues(A, ev)
    return ev[0] > threshold * ev[n - 1]


@numba.njit(cache=True)
def condition_at_most(A, L, limit):
    """Whether cond₂ of symmetric ``A`` ``(n, n)`` is at most ``limit`` (False unless A is positive
    definite): :func:`pmstiff.core.stiffness.conditioning.balanced_condition` ≤ limit, on the balanced matrix."""
    n = A.shape[0]
    ev = np.empty(n)
    if not cholesky(A, L):
        eigenvalues(A, ev)                   # a pivot at round-off: decide on the eigenvalues
        return ev[0] > 0 and ev[n - 1] / ev[0] <= limit
    low, high = _brackets(A, L)               # of 1/cond
    if low >= 1.0 / limit:
        return True
    if high < 1.0 / limit:
        return False
    eigenvalues(A, ev)
    return ev[0] > 0 and ev[n - 1] / ev[0] <= limit


@numba.njit(cache=True)
def triangular_condition(R):
    """‖R‖_F·‖R⁻¹‖_F ≥ cond₂(R) of upper-triangular ``R`` ``(n, n)``; inf at a zero pivot
    (:func:`pmstiff.core.stiffness.energy_rows.triangular_condition` for one matrix)."""
    n = R.shape[0]
    nR = 0.0
    for i in range(n):
        if R[i, i] == 0.0:
            return np.inf
        for c in range(i, n):
            nR += R[i, c] * R[i, c]
    X = np.zeros((n, n))
    nX = 0.0
    for c in range(n):
        for i in range(c, -1, -1):
            s = 1.0 if i == c else 0.0
            for k in range(i + 1, c + 1):
                s -= R[i, k] * X[k, c]
            X[i, c] = s / R[i, i]
            nX += X[i, c] * X[i, c]
    return np.sqrt(nR * nX)
