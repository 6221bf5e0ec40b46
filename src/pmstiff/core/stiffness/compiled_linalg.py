"""Tiny dense linear algebra for the compiled stiffness pass, one matrix at a time (numba).

The per-pose counterparts of :mod:`pmstiff.core.stiffness.stacked` (Householder complement, Cholesky
solve, NaN on a non-positive pivot) and of the decisions of :mod:`pmstiff.core.stiffness.energy` and
:mod:`pmstiff.core.stiffness.conditioning` (a triangular factor's condition bound, an eigenvalue ratio
against a threshold): plain loops, no LAPACK call, so that a pose's bits do not depend on the
thread that computes it. An eigenvalue ratio is first bracketed from traces (λ_max within
[tr/n, tr], λ_min within [1/tr(A⁻¹), n/tr(A⁻¹)]); only a ratio within that bracket of the
threshold takes the cyclic Jacobi eigenvalues, which are accurate to round-off as LAPACK's.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def complement(T, tol, Q, A):
    """An orthonormal basis of the complement of the columns of ``T`` ``(m, k)`` in ``Q[:, k:]`` (``Q``
    ``(m, m)``), by Householder QR as :func:`pmstiff.core.stiffness.stacked.complement`; ``A`` ``(m, k)`` work.
    Returns True where T has full column rank (every |R_jj| > ``tol``)."""
    m, k = T.shape
    A[:, :] = T
    Q[:, :] = 0.0
    for i in range(m):
        Q[i, i] = 1.0
    v = np.empty(m)
    good = True
    for j in range(k):
        nx = 0.0
        for i in range(j, m):
            nx += A[i, j] * A[i, j]
        nx = np.sqrt(nx)
        alpha = -nx if A[j, j] >= 0 else nx
        nv = 0.0
        for i in range(j, m):
            v[i] = A[i, j] - alpha if i == j else A[i, j]
            nv += v[i] * v[i]
        nv = np.sqrt(nv)
        s = nv if nv > 0 else 1.0
        for i in range(j, m):
            v[i] /= s
        for c in range(j + 1, k):
            d = 0.0
            for i in range(j, m):
                d += v[i] * A[i, c]
            for i in range(j, m):
                A[i, c] -= 2 * v[i] * d
        for r in range(m):
            d = 0.0
            for i in range(j, m):
                d += Q[r, i] * v[i]
            for i in range(j, m):
                Q[r, i] -= 2 * d * v[i]
        good &= nx > tol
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
def inverse_trace(L):
    """tr((L·Lᵀ)⁻¹) = ‖L⁻¹‖²_F of a Cholesky factor ``L`` ``(n, n)``."""
    n = L.shape[0]
    X = np.zeros((n, n))
    s = 0.0
    for c in range(n):
        for i in range(c, n):
            acc = 1.0 if i == c else 0.0
            for k in range(c, i):
                acc -= L[i, k] * X[k, c]
            X[i, c] = acc / L[i, i]
            s += X[i, c] * X[i, c]
    return s


@numba.njit(cache=True)
def eigenvalues(A, out):
    """Eigenvalues of symmetric ``A`` ``(n, n)`` into ``out`` ``(n,)``, ascending (cyclic Jacobi)."""
    n = A.shape[0]
    B = A.copy()
    for _ in range(100):
        off, scale = 0.0, 0.0
        for i in range(n):
            scale += B[i, i] * B[i, i]
            for j in range(i + 1, n):
                off += B[i, j] * B[i, j]
        if off <= 1e-36 * scale or off == 0.0:
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = B[p, q]
                if apq == 0.0:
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
def ratio_above(A, L, threshold):
    """Whether λ_min/λ_max of symmetric positive semi-definite ``A`` ``(n, n)`` exceeds ``threshold``
    (False where A is not positive definite); ``L`` ``(n, n)`` work."""
    n = A.shape[0]
    if not cholesky(A, L):
        return False
    tr = 0.0
    for i in range(n):
        tr += A[i, i]
    ti = inverse_trace(L)
    low, high = 1.0 / (tr * ti), n * n / (tr * ti)     # brackets of λ_min/λ_max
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
    if not cholesky(A, L):
        ev = np.empty(n)                     # a pivot at round-off: decide on the eigenvalues
        eigenvalues(A, ev)
        return ev[0] > 0 and ev[n - 1] / ev[0] <= limit
    tr = 0.0
    for i in range(n):
        tr += A[i, i]
    ti = inverse_trace(L)
    low, high = tr * ti / (n * n), tr * ti           # brackets of λ_max/λ_min
    if high <= limit:
        return True
    if low > limit:
        return False
    ev = np.empty(n)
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
