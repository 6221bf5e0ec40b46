"""K_M of the 2UPR–2PRU with joint and actuator compliances, by the screw view in closed form.

Each limb is a serial chain, so every element of it carries the limb's wrench w (at o, base
axes): the beam B→A, every compliant joint (its bearing stiffness, a 6×6 in the joint's frame at
its origin) and the locked actuator (a spring k along its own axis). Their energies add, so in
any basis W_L of the limb's wrench space (paper Eq. 18)

    C_L = W_Lᵀ·(C_beam + Σ_j X_jᵀ·K_j⁻¹·X_j + t_a·t_aᵀ/k_a)·W_L,   K_M = Σ W_L·C_L⁻¹·W_Lᵀ

with X_j the wrench map from o (base axes) to the joint origin in the joint's frame and t_a the
actuator's unit twist (the force in the actuator is t_aᵀ·w). A rigid axis (``inf``) has zero
compliance; the joint's own axis takes no load (W_L is reciprocal to it). Joint frames from the
closed-form joint angles of :func:`kinematics.assemble` (the URDF's axes, see
:func:`realistic.joint_stiffness`), so this is independent of Pinocchio and of the generic
engine's energy method: the two are tested equal.
"""

from __future__ import annotations

import numpy as np

from ...core.spatial.screws import check_wrench, skew
from .beam_compliance import beam_compliance
from .design import Design
from .kinematics import LIMBS, assemble
from .screws import analytic_wrenches
from .stiffness import assemble_stiffness


def _rot(axis: str, angle) -> np.ndarray:
    a = np.asarray(angle, float)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    i, j = {"x": (1, 2), "y": (2, 0)}[axis]
    k = 3 - i - j
    R[..., k, k] = 1.0
    R[..., i, i], R[..., j, j] = c, c
    R[..., i, j], R[..., j, i] = -s, s
    return R


def _compliance(value) -> np.ndarray:
    """K⁻¹ of a format.md 3.4 value: 6 numbers (``inf`` = rigid, compliance 0) or a 6×6."""
    K = np.asarray(value, float)
    if K.shape == (6,):
        return np.diag(np.where(np.isinf(K), 0.0, 1.0 / K))
    return np.linalg.inv(K)


def _wrench_map(R: np.ndarray, point: np.ndarray, o: np.ndarray) -> np.ndarray:
    """X with X·w = the wrench w (at o, base axes) at ``point`` in the frame R: ``(..., 6, 6)``."""
    Rt = np.swapaxes(R, -1, -2)
    X = np.zeros(R.shape[:-2] + (6, 6))
    X[..., :3, :3] = Rt
    X[..., 3:, 3:] = Rt
    X[..., 3:, :3] = Rt @ skew(o - point)                 # m_p = m_o + (o − p) × f
    return X


def joint_frames(asm) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``{joint name: (R (..., 3, 3), origin (..., 3))}`` of every joint's child frame."""
    out = {}
    J = asm.joints
    for k, limb in enumerate(LIMBS):
        if limb.startswith("upr"):
            R1 = _rot("y", J[..., k, 0])
            R2 = R1 @ _rot("x", J[..., k, 1])
            out[f"{limb}_u1"] = (R1, asm.B[..., k, :])
            out[f"{limb}_u2"] = (R2, asm.B[..., k, :])
            out[f"{limb}_p"] = (R2, asm.B[..., k, :] + J[..., k, 2, None] * R2[..., :, 2])
            out[f"{limb}_r"] = (R2 @ _rot("x", J[..., k, 3]), asm.A[..., k, :])
        else:
            Rr = _rot("y", J[..., k, 1])
            Ru1 = Rr @ _rot("y", J[..., k, 2])
            out[f"{limb}_p"] = (np.broadcast_to(np.eye(3), Rr.shape), asm.B[..., k, :])
            out[f"{limb}_r"] = (Rr, asm.B[..., k, :])
            out[f"{limb}_u1"] = (Ru1, asm.A[..., k, :])
            out[f"{limb}_u2"] = (Ru1 @ _rot("x", J[..., k, 3]), asm.A[..., k, :])
    return out


def stiffness(design: Design, z, beta, gamma, joints: dict | None = None,
              actuators=None) -> np.ndarray:
    """K_M with compliant joints and actuators, ``(..., 6, 6)`` at o, base axes.

    Args:
        design: the machine (beams as in the paper).
        z, beta, gamma: poses (m, rad), broadcastable.
        joints: ``{joint name: 6 values | 6×6}`` in the joint frames (docs/format.md 3.4), or
            None for rigid joints.
        actuators: ``(..., 4)`` axial stiffness of the four drives (N/m) or None for rigid.

    Raises:
        UnreachablePoseError, InputError: as :func:`kinematics.assemble`.
    """
    asm = assemble(design, z, beta, gamma)
    o = asm.p[..., None, :]
    W = analytic_wrenches(asm)                                        # (..., 4, 6, 3)
    C = beam_compliance(design, asm.A, asm.B, o)                      # (..., 4, 6, 6)
    frames = joint_frames(asm)
    for name, value in (joints or {}).items():
        k = LIMBS.index(name.split("_")[0])
        R, point = frames[name]
        X = _wrench_map(R, point, asm.p)
        C[..., k, :, :] += np.swapaxes(X, -1, -2) @ _compliance(value) @ X
    if actuators is not None:
        k_a = np.broadcast_to(np.asarray(actuators, float), asm.shape + (4,))
        t = np.zeros(asm.shape + (4, 6))
        t[..., :2, :3] = (asm.A - asm.B)[..., :2, :] / asm.link_length[..., :2, None]   # UPR: along BA
        t[..., 2:, 2] = 1.0                                                            # PRU: along z
        C += t[..., :, None] * t[..., None, :] / k_a[..., None, None]
    C_L = np.swapaxes(W, -1, -2) @ C @ W
    return assemble_stiffness(W, C_L)


def deformation(design: Design, z, beta, gamma, wrench, joints: dict | None = None,
                actuators=None) -> np.ndarray:
    """D_M = K_M⁻¹·W_M (paper Eq. 22) with the compliances, ``(..., 6)`` (m, rad)."""
    K = stiffness(design, z, beta, gamma, joints, actuators)
    w = check_wrench(wrench)
    return np.linalg.solve(K, np.broadcast_to(w, K.shape[:-1])[..., None])[..., 0]


def kappa(design: Design, z, beta, gamma, wrench, joints: dict | None = None,
          actuators=None) -> np.ndarray:
    """κ = 1/(W_Mᵀ·C_M·W_M) (paper Eq. 22) with the compliances, ``(...)`` (J⁻¹)."""
    w = np.broadcast_to(check_wrench(wrench), np.broadcast_shapes(np.shape(z), np.shape(beta),
                                                                  np.shape(gamma)) + (6,))
    D = deformation(design, z, beta, gamma, w, joints, actuators)
    return 1.0 / np.einsum("...i,...i->...", w, D)
