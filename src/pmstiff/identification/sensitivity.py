"""The platform deflection as a function of the fitted parameters, with its exact derivatives.

The energy method (:mod:`pmstiff.core.stiffness.energy`) holds every elastic coordinate's compliance C in
blocks; the geometry (closure and platform rows) does not depend on the elastic values. Each described
value enters C linearly in its inverse: an actuator 1/k, a joint axis 1/k, a member's Timoshenko
compliance P_E/E + P_G/G (P_E, P_G from two evaluations of the beam compliance, exact since it is
linear in 1/E and 1/G). So for parameters v, C(v) = C_fixed + Σ P_item·v_item,0/v, and K_M(v) is the
engine's reduction of the same rows with C(v).

Derivative (SPEC, the machine at work): K_M is the minimum strain energy over the closure-keeping
motions, so by the envelope theorem δᵀ·∂K_M·δ = −fᵀ·∂C·f with f = C⁻¹·θ the elastic coordinates'
forces; hence ∂K_M/∂v = −Fᵀ·(∂C/∂v)·F (F = C⁻¹·θ_map, θ = θ_map·δ) and
∂D/∂v = −C_M·∂K_M·C_M·w = C_M·Fᵀ·(∂C/∂v)·f_w, f_w the forces under the wrench w.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..core.elasticity.elastic import member_compliance, section_axes
from ..core.stiffness.energy import RANK_RTOL, RIGID_TOL
from ..errors import SingularPoseError

__all__ = ["Sensitivity"]


class Sensitivity:
    """D(v) and ∂D/∂log v of one mechanism at fixed configurations ``qs`` ``(N, nq)``."""

    def __init__(self, mech, qs: np.ndarray, params) -> None:
        sm = mech.stiffness_model
        self.sm, self.params = sm, params
        A_p, A_e, blocks, _ = sm.matrices(qs, dense=False)
        self.A_p, self.A_e = A_p, A_e
        N, n = len(qs), sm.n_e
        C0 = np.zeros((N, n, n))
        for c0, Cb in blocks:
            k = Cb.shape[-1]
            C0[:, c0:c0 + k, c0:c0 + k] = Cb
        self.C0 = C0
        act = {a: k for k, (a, _, _) in enumerate(sm.act_k)}
        mem = {blk[0].name: blk for blk in sm.member_blocks}
        joint = {blk[0]: blk for blk in sm.joint_blocks}
        fb = None
        self.parts = []                                # per parameter: [(slice, (N, k, k) part at the start)]
        fixed = C0.copy()
        for p in params:
            parts = []
            for it in p.items:
                if it.kind == "actuator":
                    k = act[it.target]
                    P = C0[:, k:k + 1, k:k + 1].copy()
                    sl = slice(k, k + 1)
                elif it.kind in ("joint", "joint_axis"):
                    _, _, axes, _, c0, _ = joint[it.target]
                    sl = slice(c0, c0 + len(axes))
                    P = C0[:, sl, sl].copy()
                    if it.kind == "joint_axis":
                        keep = (np.asarray(axes) == it.axis).astype(float)
                        P = P * keep[:, None] * keep[None, :]
                else:
                    if fb is None:
                        fb = mech.linkage.frame_batch(qs, sm.frames, True, tuple(sm.joint_ids), frame_jacobians=False)
                    m, ka, kb, c0, _ = mem[it.target]
                    a, b = fb.p[:, ka], fb.p[:, kb]
                    axes = section_axes(m, a, b, fb.R[:, ka], sm.length, mech.description.source)
                    key = it.kind[-1]
                    twice = dataclasses.replace(m.material, **{key: 2.0 * getattr(m.material, key)})
                    sl = slice(c0, c0 + 6)
                    # C = P_E/E + P_G/G: doubling one modulus halves its part.
                    P = 2.0 * (C0[:, sl, sl] - member_compliance(a, b, b, axes, m.segments, twice))
                fixed[:, sl, sl] -= P
                parts.append((sl, P, it.start))
            self.parts.append(parts)
        self.fixed = fixed
        self._constraints()

    def _constraints(self) -> None:
        """The geometric half of :func:`pmstiff.core.stiffness.energy.reduce`, once: the independent constraints V
        ``(N, k, n_e)`` on the scaled elastic coordinates and Φ ``(N, k, 6)``, so K_M = Φᵀ·(V·C·Vᵀ)⁻¹·Φ
        (scaled) for any C. The same steps and tolerances as ``reduce``; the test holds D to the engine's."""
        sm = self.sm
        rows = len(sm.row_scale)
        Ap = self.A_p * sm.row_scale[None, :, None] * sm.p_scale[None, None, :]
        Ae = self.A_e * sm.row_scale[None, :, None] * sm.e_scale[None, None, :]
        N = len(Ap)
        rank = lambda sv: sv > RANK_RTOL * np.where(sv[:, :1] > 0, sv[:, :1], 1.0)
        rng = np.zeros((N, rows), bool)
        if Ap.shape[2]:
            U, sv, _ = np.linalg.svd(Ap, full_matrices=True)
            rng[:, :sv.shape[1]] = rank(sv)
        else:
            U = np.broadcast_to(np.eye(rows), (N, rows, rows))
        Wn = U * (~rng)[:, None, :]                           # left null space of the passive columns
        Ms = np.swapaxes(Wn, -1, -2) @ Ae
        U2, s2, V2t = np.linalg.svd(Ms, full_matrices=Ms.shape[2] < rows)
        k2 = s2.shape[1]
        keep = rank(s2)
        keep_u = np.zeros((N, rows), bool)
        keep_u[:, :k2] = keep
        We = Wn[:, -6:, :]
        self.rigid = np.abs(We @ (U2 * (~keep_u)[:, None, :])).max((-1, -2)) > RIGID_TOL
        inv_s = np.where(keep, 1.0 / np.where(keep, s2, 1.0), 0.0)
        self.Phi = (np.swapaxes(U2[:, :, :k2], -1, -2) @ np.swapaxes(We, -1, -2)) * inv_s[:, :, None]
        self.V = V2t[:, :k2, :] * keep[:, :, None]
        self.pad = ~keep

    def compliance(self, v) -> tuple[np.ndarray, list]:
        """(C ``(N, n_e, n_e)``, [∂C/∂log v_j ``(N, n_e, n_e)``]) at parameter values ``v`` (SI)."""
        C = self.fixed.copy()
        dC = []
        for parts, vj in zip(self.parts, v):
            d = np.zeros_like(C)
            for sl, P, start in parts:
                d[:, sl, sl] -= P * (start / vj)
            C -= d
            dC.append(d)
        return C, dC

    def deflection(self, v, wrench: np.ndarray, derivative: bool = True):
        """(D ``(N, 6)``, ∂D/∂log v ``(N, 6, L)`` or None) under ``wrench`` ``(N, 6)`` at o, base axes.

        Raises:
            SingularPoseError: a record's pose leaves the platform rigid or K_M singular at these values.
        """
        sm = self.sm
        C, dC = self.compliance(v)
        es, Rs = sm.e_scale, sm.row_scale[-6:]
        X = self.V @ (C / (es[:, None] * es[None, :])) @ np.swapaxes(self.V, -1, -2)
        X = (X + np.swapaxes(X, -1, -2)) / 2
        r = X.shape[1]
        X[:, np.arange(r), np.arange(r)] += self.pad             # unit padding keeps X invertible
        finite = np.isfinite(X).all((1, 2))
        try:
            Y = np.linalg.solve(np.where(finite[:, None, None], X, np.eye(r)), self.Phi)
        except np.linalg.LinAlgError:
            # a compliance sent to 0 (a value to inf) leaves X singular where nothing else gives: K_M infinite
            Y = np.full(self.Phi.shape, np.inf)
        K = Rs[:, None] * (np.swapaxes(self.Phi, -1, -2) @ Y) * Rs[None, :]
        K = (K + np.swapaxes(K, -1, -2)) / 2
        ok = ~self.rigid & finite & np.isfinite(K).all((1, 2))
        ok[ok] = np.linalg.eigvalsh(K[ok])[:, 0] > 0
        if not ok.all():
            raise SingularPoseError(f"record {int(np.flatnonzero(~ok)[0])}: K_M is singular or infinite at the "
                                    f"parameter values {[float(x) for x in v]}; expected poses where every "
                                    "direction deforms")
        CM = np.linalg.inv(K)
        CM = (CM + np.swapaxes(CM, -1, -2)) / 2
        D = np.einsum("nij,nj->ni", CM, wrench)
        if not derivative:
            return D, None
        # Forces per unit δ: F = C⁻¹·θ_map = diag(1/e_scale)·Vᵀ·X⁻¹·Φ·diag(Rs) (reduce's θ_map, C cancels).
        F = (np.swapaxes(self.V, -1, -2) @ Y) / es[None, :, None] * Rs[None, None, :]
        f = np.einsum("nij,nj->ni", F, D)                        # forces under the wrench
        dD = np.empty(D.shape + (len(dC),))
        for j, d in enumerate(dC):
            g = np.einsum("nei,ne->ni", F, np.einsum("nef,nf->ne", d, f))
            dD[..., j] = np.einsum("nij,nj->ni", CM, g)
        return D, dD
