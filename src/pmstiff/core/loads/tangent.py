"""The geometric part of the nonlinear statics' tangent, from the Jacobians themselves (no differences).

The configuration-dependent generalised forces of :mod:`pmstiff.core.loads.nonlinear` are loads at frames:
the dead wrench at o (or at the tool: a frame on the platform's body), the closure forces λ (a force at
each closure point, and for a 6d closure a moment), and gravity. A load at a frame gives τ_i = J_i·F with J the world (spatial) Jacobian, F the
load as a spatial force at the world origin. For joints whose motion subspace is constant in their own
frame (revolute, prismatic, spherical, free-flyer: what the gallery and the augmented tree use), the
world Jacobian's columns change as

    ∂J_i/∂q_k = J_k ×ₘ J_i   when k's joint supports i's (the same joint included), else 0,

(the tangent of q_k taken as pin.integrate does: on the right, in the joint's frame). A dead force f at
a moving point p, with a dead moment n, is F = (f, n + p × f), so ∂F/∂q_k = (0, ṗ_k × f) with
ṗ_k = v_k + ω_k × p. The closure's moment μ = R₂·Jlog3(R₁ᵀR₂)ᵀ·λ_r turns with frame 2 and with the
relative rotation; at a closed loop (R₁ᵀR₂ = I, where the tangent is used for K_T and the stability
test) ∂μ/∂q_k = ω₂ₖ × μ + ½·(R₂λ_r) × (ω₂ₖ − ω₁ₖ). Gravity's part is Pinocchio's
``computeGeneralizedGravityDerivatives``. Tests hold the whole against central differences.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

#: Joints whose motion subspace is constant in their own frame, so that the bracket rule holds.
CONSTANT_SUBSPACE = frozenset({
    "JointModelRX", "JointModelRY", "JointModelRZ", "JointModelPX", "JointModelPY", "JointModelPZ",
    "JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned", "JointModelRUBX", "JointModelRUBY",
    "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned", "JointModelSpherical", "JointModelFreeFlyer",
    "JointModelTranslation"})


def supported(model: pin.Model) -> bool:
    """Whether every joint of ``model`` follows the bracket rule (else: central differences)."""
    return all(model.joints[j].shortname() in CONSTANT_SUBSPACE for j in range(1, model.njoints))


def support_mask(model: pin.Model) -> np.ndarray:
    """``(nv, nv)`` bool: [i, k] when column k's joint supports column i's (its own joint included)."""
    owner = np.zeros(model.nv, int)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        owner[jm.idx_v:jm.idx_v + jm.nv] = j
    anc = np.zeros((model.njoints, model.njoints), bool)
    for j in range(1, model.njoints):
        for a in model.supports[j]:
            anc[j, a] = True
    return anc[owner][:, owner]


def _cross(a, B):
    """a × each column of B (3, n)."""
    a0, a1, a2 = a
    return np.array([[0.0, -a2, a1], [a2, 0.0, -a0], [-a1, a0, 0.0]]) @ B


def load_derivative(J, p, f, n, mask) -> np.ndarray:
    """∂(Jᵀ·F)/∂q ``(nv, nv)`` for a dead force ``f`` at point ``p`` and a dead moment ``n`` (world axes) on
    a frame whose world Jacobian is ``J`` (6, nv) (zero off its support)."""
    V, W = J[:3], J[3:]
    N = n + _cross(p, f[:, None])[:, 0]
    bracket = V.T @ _cross(f, W) + W.T @ _cross(f, V) + W.T @ _cross(N, W)
    moving = W.T @ _cross(-f, V - _cross(p, W))                  # ω_i·(ṗ_k × f), ṗ_k = v_k + ω_k × p
    return np.where(mask, bracket, 0.0) + moving


def geometric(st, mask, q, lam, w, s) -> np.ndarray:
    """``∂(s·(g − J_oᵀ·w) + J_cᵀ·λ)/∂v`` ``(nv, nv)`` of :class:`pmstiff.core.loads.nonlinear.Statics` ``st`` on its
    augmented tree, ``mask`` its :func:`support_mask` (the statics is not held: no reference cycle keeps its
    ``pin.Data``, O(nv³) in Pinocchio 4.1, alive)."""
    model, data = st.model, st.data
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)

    def frame(f):
        return pin.getFrameJacobian(model, data, f, pin.WORLD), data.oMf[f]

    zero = np.zeros(3)
    out = np.zeros((model.nv, model.nv))
    if s and np.any(w):
        J, M = frame(st.point)
        out -= s * load_derivative(J, M.translation, np.asarray(w[:3], float), np.asarray(w[3:], float), mask)
    k = 0
    for f1, f2, kind in st.closures:
        (J1, M1), (J2, M2) = frame(f1), frame(f2)
        if kind == "6d":
            lr = lam[k:k + 3]
            k += 3
            if np.any(lr):
                mu = M2.rotation @ pin.Jlog3(M1.rotation.T @ M2.rotation).T @ lr
                out += load_derivative(J2, M2.translation, zero, mu, mask)
                out -= load_derivative(J1, M1.translation, zero, mu, mask)
                dmu = _cross(-mu, J2[3:]) + 0.5 * _cross(M2.rotation @ lr, J2[3:] - J1[3:])
                out += (J2[3:] - J1[3:]).T @ dmu
        lt = lam[k:k + 3]
        k += 3
        if np.any(lt):
            out += load_derivative(J2, M2.translation, lt, zero, mask)
            out -= load_derivative(J1, M1.translation, lt, zero, mask)
    if s and st.gravity.any():
        out += s * pin.computeGeneralizedGravityDerivatives(model, data, q)
    return out
