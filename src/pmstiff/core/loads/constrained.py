"""The linear algebra of the closure-constrained statics (:mod:`pmstiff.core.loads.nonlinear`).

A tangent H ``(nv, nv)`` on the augmented tree's velocities and the closures' Jacobian J_c ``(m, nv)``,
restricted to the free columns (locked actuators keep their values) and scaled by the velocity scale
(lengths on the translations, 1 on the rotations: SI tangents span 1e-9…1e9 otherwise): the KKT system
[[H, J_cᵀ], [J_c, 0]] solved by LU, or by least squares when it is not regular; its null-space form on
ker J_c (the reduced tangent, its lowest eigenvalue, the compliance at the loaded frame).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg


class Constrained:
    """The scaled, constrained linear algebra on the columns ``free`` ``(n,)`` of ``nv``, scale ``(nv,)``."""

    #: Spring on the idle motions in the KKT system, relative to its largest diagonal entry of the tangent.
    IDLE_SPRING = 1e-8

    def __init__(self, free: np.ndarray, scale: np.ndarray, nv: int) -> None:
        self.free, self.scale, self.nv = free, scale, nv
        self.idle = np.zeros((len(free), 0))     # the unloaded machine's idle motions (scaled free columns)

    def set_idle(self, K, A, tol: float = 1e-12) -> int:
        """Keep the zero-energy motions of the tangent ``K`` on ker J_c (a rod spinning between two spherical
        joints); returns how many. The KKT system gives them a spring of :data:`IDLE_SPRING` of its scale:
        no load works on them, so the equilibrium is the same (the residual stays exact), and the Newton
        step is defined (their pivots are round-off, and a step along them was anything: 40× the time
        or a NaN)."""
        Hn, N = self.reduced(K, A)
        ev, vec = np.linalg.eigh((Hn + Hn.T) / 2)
        small = np.abs(ev) <= tol * max(np.abs(ev).max(initial=0.0), 1e-300)
        self.idle = N @ vec[:, small]
        return int(small.sum())

    def kkt(self, H, A):
        """The scaled KKT matrix, its row equilibration ``d``, the free columns' scale and their count."""
        f = self.free
        n, m = len(f), A.shape[0]
        S = self.scale[f]
        Hs = H[np.ix_(f, f)] * S[None] * S[:, None]
        if self.idle.shape[1]:
            Hs = Hs + self.IDLE_SPRING * np.abs(np.diag(Hs)).max() * (self.idle @ self.idle.T)
        top = np.hstack([Hs, (A[:, f] * S).T])
        M = np.vstack([top, np.hstack([A[:, f] * S, np.zeros((m, m))])])
        d = 1.0 / np.sqrt(np.maximum(np.abs(M).max(1), 1e-300))
        return M, d, S, n

    def factor(self, H, A):
        """A solver of the scaled, equilibrated KKT system: (rhs_v (nv,), rhs_c) -> (dv (nv,), dλ).

        LU when the system is regular; least squares when it is not (redundant closure rows of a
        lower-mobility machine with a rigid limb, or idle motions).
        """
        M, d, S, n = self.kkt(H, A)
        Ms = M * d[:, None] * d[None]
        try:
            lu = scipy.linalg.lu_factor(Ms, check_finite=False)
            regular = np.abs(np.diag(lu[0])).min() > 1e-13 * np.abs(np.diag(lu[0])).max()
        except (ValueError, np.linalg.LinAlgError):
            regular = False

        def solve(rhs_v, rhs_c):
            rhs = np.concatenate([rhs_v[self.free] * S, rhs_c]) * d
            sol = (scipy.linalg.lu_solve(lu, rhs, check_finite=False) if regular
                   else np.linalg.lstsq(Ms, rhs, rcond=1e-13)[0]) * d
            dv = np.zeros(self.nv)
            dv[self.free] = sol[:n] * S
            return dv, sol[n:]
        return solve

    def null(self, A) -> np.ndarray:
        """A basis (free, k) of the scaled closure Jacobian's kernel on the free columns."""
        As = A[:, self.free] * self.scale[self.free]
        if not As.shape[0]:
            return np.eye(len(self.free))
        _, s, Vt = np.linalg.svd(As)
        r = int((s > 1e-10 * max(s.max(), 1e-300)).sum())
        return Vt[r:].T

    def reduced(self, H, A):
        """The scaled tangent on ker J_c, ``(Hn, N)`` with N the basis of :meth:`null`."""
        S = self.scale[self.free]
        N = self.null(A)
        return N.T @ (H[np.ix_(self.free, self.free)] * S[None] * S[:, None]) @ N, N

    def min_eig(self, H, A, idle: int) -> tuple[float, np.ndarray]:
        """Smallest eigenvalue of the symmetrised reduced tangent (relative), and its motion (nv,).

        Zero-energy motions that the loads do not touch (a rod spinning between two spherical
        joints) are neither stable nor unstable: the unloaded machine has ``idle`` of them, and
        the eigenvalues nearest zero, that many, are left out at every state.
        """
        Hn, N = self.reduced(H, A)
        ev, vec = np.linalg.eigh((Hn + Hn.T) / 2)
        big = max(np.abs(ev).max(), 1e-300)
        keep = np.ones(len(ev), bool)
        keep[np.argsort(np.abs(ev))[:idle]] = False
        k = int(np.flatnonzero(keep)[0]) if keep.any() else 0
        motion = np.zeros(self.nv)
        motion[self.free] = (N @ vec[:, k]) * self.scale[self.free]
        return float(ev[k] / big), motion

    def compliance(self, H, A, Jo) -> np.ndarray:
        """dD/dw at the loaded frame (Jacobian ``Jo`` (6, nv)): B·Hr⁻¹·Bᵀ on the closure-keeping motions that
        have energy (null-space form)."""
        Hn, N = self.reduced(H, A)
        B = (Jo[:, self.free] * self.scale[self.free]) @ N
        _, s, Vt = np.linalg.svd(np.vstack([Hn / max(np.abs(Hn).max(), 1e-300), B / max(np.abs(B).max(), 1e-300)]))
        P = Vt[:int((s > 1e-12 * s.max()).sum())].T
        return (B @ P) @ np.linalg.solve(P.T @ Hn @ P, (B @ P).T)
