"""Overall stiffness K_M, deformation D_M and the stiffness index κ (paper Eqs. 18–22).

Two independent routes to the limb wrench matrices W_L:
``method="analytic"`` uses the paper's unit screws (:mod:`pmstiff.screws`) on the
closed-form assembly; ``method="pinocchio"`` takes the joint twists of each
chain from Pinocchio frame Jacobians and builds the reciprocal wrench spaces by
SVD, with the beam end points read from Pinocchio frame placements. Either
way C_L = Wᵀ·C_beam·W, so K_M = Σ W_L·C_L⁻¹·W_Lᵀ does not depend on the basis.

Units: K_M blocks N/m, N/rad, N·m/m, N·m/rad; D_M = (δx, δy, δz, δθ, δφ, δψ)
in m and rad, small rotations about x, y, z; κ in J⁻¹. Wrenches at o, base axes.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .compliance import beam_compliance, limb_beam_compliance, limb_compliance
from .design import Design
from ...errors import InputError, SingularPoseError
from .kinematics import Assembly, assemble
from .screws import analytic_wrenches
from ...core.screws import check_wrench, reciprocal_wrenches

METHODS = ("analytic", "pinocchio")
#: K_M with a larger condition number is treated as singular.
SINGULAR_CONDITION = 1e12


@dataclass(frozen=True)
class Stiffness:
    """Stiffness of a batch of poses; arrays carry the batch shape ``(...)`` first.

    Attributes:
        K_M: ``(..., 6, 6)`` overall stiffness at o, base axes (paper Eq. 21).
        W_L: ``(..., 4, 6, 3)`` limb wrench bases (unit screws for "analytic").
        C_L: ``(..., 4, 3, 3)`` limb compliances in that basis.
        condition: ``(...)`` 2-norm condition number of K_M.
        reachable: ``(...)`` False where a limb cannot reach (K_M is NaN there).
        singular: ``(...)`` True at an inverse-kinematic singularity (a PRU link
            parallel to x) or where K_M is numerically singular (K_M is NaN there).
    """

    K_M: np.ndarray
    W_L: np.ndarray
    C_L: np.ndarray
    condition: np.ndarray
    reachable: np.ndarray
    singular: np.ndarray

    @property
    def valid(self) -> np.ndarray:
        """``(...)`` reachable and not singular."""
        return self.reachable & ~self.singular


def _design(manip) -> Design:
    return manip if isinstance(manip, Design) else manip.design


@functools.lru_cache(maxsize=8)
def _manipulator(design: Design):
    from .model import Manipulator
    return Manipulator(design)


def _pinocchio(manip):
    return _manipulator(manip) if isinstance(manip, Design) else manip


def _check_method(method: str) -> None:
    if method not in METHODS:
        raise InputError(f"method = {method!r}: expected one of {METHODS}")


def assemble_stiffness(W_L, C_L) -> np.ndarray:
    """K_M = Σ_i W_Li·C_Li⁻¹·W_Liᵀ (paper Eq. 21); ``(..., 4, 6, 3)``, ``(..., 4, 3, 3)``."""
    K_L = np.linalg.inv(C_L)                                             # paper Eqs. 12, 17
    K = np.einsum("...lij,...ljk,...lmk->...im", W_L, K_L, W_L)
    return (K + np.swapaxes(K, -1, -2)) / 2


def pinocchio_wrenches(J, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Limb wrench bases from joint twists: ``(..., 4, 6, 4)`` → ``(..., 4, 6, 3)``, ok mask.

    Column order of J per limb is its URDF joint order; the actuated joint is the
    P joint (column 2 for UPR, 0 for PRU). The constraint wrenches span the
    reciprocal complement of all four twists; the actuation wrench is reciprocal
    to the three passive twists and not to the actuated one. Where the ranks
    are not 4 and 3 (a singular limb) the mask is False and W is NaN.
    """
    J = np.asarray(J, float)
    shape = J.shape[:-2]
    flat = J.reshape((-1, 6, 4))
    W = np.full((flat.shape[0], 6, 3), np.nan)
    ok = np.zeros(flat.shape[0], bool)
    actuated = np.tile([2, 2, 0, 0], flat.shape[0] // 4)
    for k in range(flat.shape[0]):
        if not np.isfinite(flat[k]).all():
            continue                                   # an unreachable pose: stays NaN, not ok
        constraint = reciprocal_wrenches(flat[k], tol)
        passive = np.delete(flat[k], actuated[k], axis=1)
        free = reciprocal_wrenches(passive, tol)
        if constraint.shape[1] != 2 or free.shape[1] != 3:
            continue
        # The direction of span(free) that is orthogonal to the constraint space.
        _, _, vt = np.linalg.svd(constraint.T @ free)
        actuation = free @ vt[-1]
        W[k] = np.column_stack([actuation, constraint])
        ok[k] = True
    return W.reshape(shape + (6, 3)), ok.reshape(shape).all(-1)


def evaluate(manip, z, beta, gamma, method: str = "analytic",
             on_unreachable: str = "raise", on_singular: str = "raise") -> Stiffness:
    """K_M and its ingredients for a batch of poses.

    Args:
        manip: a :class:`~pmstiff.design.Design` or :class:`~pmstiff.model.Manipulator`.
        z, beta, gamma: poses (m, rad, rad), broadcastable.
        method: ``"analytic"`` (paper screws) or ``"pinocchio"`` (frame Jacobians).
        on_unreachable, on_singular: ``"raise"`` or ``"nan"`` (NaN and a mask).

    Raises:
        UnreachablePoseError: a limb cannot reach (``on_unreachable="raise"``).
        SingularPoseError: a pose is singular (``on_singular="raise"``).
        InputError: bad method, flag or pose arrays.
    """
    _check_method(method)
    if on_singular not in ("raise", "nan"):
        raise InputError(f"on_singular = {on_singular!r}: expected 'raise' or 'nan'")
    design = _design(manip)
    asm = assemble(design, z, beta, gamma, on_unreachable)
    at_singularity = (asm.margin == 0).any(-1) & asm.reachable
    if method == "analytic":
        W = analytic_wrenches(asm)
        C_beam = limb_beam_compliance(design, asm)
        limbs_ok = asm.reachable
    else:
        W, C_beam, limbs_ok = _pinocchio_parts(_pinocchio(manip), asm)
    good = asm.reachable & ~at_singularity & limbs_ok
    W = np.where(good[..., None, None, None], W, np.nan)
    C_L = limb_compliance(C_beam, W)
    safe = np.where(good[..., None, None, None], C_L, np.eye(3))
    K = assemble_stiffness(np.where(good[..., None, None, None], W, 0.0), safe)
    condition = np.where(good, np.linalg.cond(np.where(good[..., None, None], K, np.eye(6))), np.nan)
    singular = asm.reachable & ~(good & (condition < SINGULAR_CONDITION))
    K = np.where((asm.reachable & ~singular)[..., None, None], K, np.nan)
    if on_singular == "raise" and singular.any():
        _raise_singular(asm, singular, condition)
    return Stiffness(K_M=K, W_L=W, C_L=C_L, condition=condition,
                     reachable=asm.reachable, singular=singular)


def _pinocchio_parts(manip, asm: Assembly):
    ok_pose = asm.reachable
    J = np.full(asm.shape + (4, 6, 4), np.nan)
    A = np.full(asm.shape + (4, 3), np.nan)
    B = np.full_like(A, np.nan)
    o = np.full(asm.shape + (3,), np.nan)
    if ok_pose.any():
        z, b, g = asm.z[ok_pose], asm.beta[ok_pose], asm.gamma[ok_pose]
        J[ok_pose] = manip.limb_jacobians(z, b, g)
        A[ok_pose], B[ok_pose], o[ok_pose] = manip.link_endpoints(z, b, g)
    W, limbs_ok = pinocchio_wrenches(J)
    C_beam = beam_compliance(manip.design, A, B, o[..., None, :])
    return W, C_beam, limbs_ok & ok_pose


def _raise_singular(asm: Assembly, singular, condition) -> None:
    idx = tuple(np.argwhere(singular)[0]) if singular.ndim else ()
    detail = ("a PRU link is parallel to x (inverse-kinematic singularity)"
              if not np.isfinite(condition[idx]) else f"cond(K_M) = {condition[idx]:.3g}")
    raise SingularPoseError(
        f"pose z = {asm.z[idx]:.6g} m ({1e3 * asm.z[idx]:.6g} mm), beta = {np.degrees(asm.beta[idx]):.6g} deg, "
        f"gamma = {np.degrees(asm.gamma[idx]):.6g} deg is singular: {detail}; "
        "expected a pose away from the singular curves")


def _check_invalid(on_invalid: str) -> None:
    if on_invalid not in ("raise", "nan"):
        raise InputError(f"on_invalid = {on_invalid!r}: expected 'raise' or 'nan'")


def _raise_status(design: Design, z, beta, gamma, status) -> None:
    """Raise the error of the first invalid pose of a compiled batch, with its message."""
    if not np.any(status != 0):
        return
    idx = tuple(np.argwhere(status != 0)[0]) if status.ndim else ()
    z, beta, gamma = (np.broadcast_to(np.asarray(v, float), status.shape)[idx] for v in (z, beta, gamma))
    evaluate(design, z, beta, gamma)                      # raises with the limb and pose named
    raise SingularPoseError(f"pose z = {z:.6g} m, beta = {np.degrees(beta):.6g} deg, gamma = "
                            f"{np.degrees(gamma):.6g} deg is singular: K_M is not positive definite")


def wrench_matrices(manip, z, beta, gamma, method: str = "analytic") -> np.ndarray:
    """Limb wrench matrices W_L at o, base axes, ``(..., 4, 6, 3)``.

    "analytic" gives the paper's unit screws (actuation force, constraint force,
    constraint couple); "pinocchio" an orthonormal basis of the same spaces.

    Raises:
        UnreachablePoseError, SingularPoseError, InputError: see :func:`evaluate`.
    """
    return evaluate(manip, z, beta, gamma, method).W_L


def stiffness(manip, z, beta, gamma, method: str = "analytic", on_invalid: str = "raise") -> np.ndarray:
    """Overall stiffness K_M (paper Eq. 21), ``(..., 6, 6)``, SI.

    ``method="analytic"`` runs the compiled closed forms (:mod:`pmstiff.batch`);
    ``"pinocchio"`` the generic path of :func:`evaluate`. With ``on_invalid="nan"``
    unreachable and singular poses give NaN instead of raising.

    Raises:
        UnreachablePoseError, SingularPoseError, InputError: see :func:`evaluate`.
    """
    _check_method(method)
    _check_invalid(on_invalid)
    if method == "pinocchio":
        return evaluate(manip, z, beta, gamma, method, on_invalid, on_invalid).K_M
    from . import batch
    K, status = batch.stiffness(_design(manip), z, beta, gamma)
    if on_invalid == "raise":
        _raise_status(_design(manip), z, beta, gamma, status)
    return K


def compliance(manip, z, beta, gamma, method: str = "analytic", on_invalid: str = "raise") -> np.ndarray:
    """Overall compliance C_M = K_M⁻¹, ``(..., 6, 6)``, SI. Raises as :func:`stiffness`."""
    K = stiffness(manip, z, beta, gamma, method, on_invalid)
    ok = np.isfinite(K).all((-1, -2))
    return np.where(ok[..., None, None], np.linalg.inv(np.where(ok[..., None, None], K, np.eye(6))), np.nan)


def kappa_and_deformation(manip, z, beta, gamma, wrench, method: str = "analytic",
                          on_invalid: str = "raise", _with_deformation: bool = True):
    """(κ ``(...)`` J⁻¹, D_M ``(..., 6)`` m | rad) in one pass; see :func:`stiffness_index`."""
    _check_method(method)
    _check_invalid(on_invalid)
    w = check_wrench(wrench)
    if not np.any(w, axis=-1).all():
        raise InputError("wrench = (0, 0, 0, 0, 0, 0): expected a non-zero load")
    if method == "analytic":
        from . import batch
        out = batch.kappa(_design(manip), z, beta, gamma, w, with_deformation=_with_deformation)
        if on_invalid == "raise":
            _raise_status(_design(manip), z, beta, gamma, out[-1])
        return out[0], (out[1] if _with_deformation else None)
    K = evaluate(manip, z, beta, gamma, method, on_invalid, on_invalid).K_M
    shape = np.broadcast_shapes(K.shape[:-2], w.shape[:-1])
    K, w = np.broadcast_to(K, shape + (6, 6)), np.broadcast_to(w, shape + (6,))
    ok = np.isfinite(K).all((-1, -2))
    D = np.linalg.solve(np.where(ok[..., None, None], K, np.eye(6)), w[..., None])[..., 0]
    D = np.where(ok[..., None], D, np.nan)
    return 1.0 / np.einsum("...i,...i->...", w, D), D


def deformation(manip, z, beta, gamma, wrench, method: str = "analytic",
                on_invalid: str = "raise") -> np.ndarray:
    """Platform deformation D_M = K_M⁻¹·W_M, ``(..., 6)`` (m, rad).

    Args:
        wrench: W_M = (Fx, Fy, Fz, Mx, My, Mz) at o, base axes (N, N·m), ``(..., 6)``.

    Raises:
        InputError: malformed or zero wrench. UnreachablePoseError, SingularPoseError:
        see :func:`evaluate` (unless ``on_invalid="nan"``).
    """
    return kappa_and_deformation(manip, z, beta, gamma, wrench, method, on_invalid)[1]


def stiffness_index(manip, z, beta, gamma, wrench, method: str = "analytic",
                    on_invalid: str = "raise") -> np.ndarray:
    """κ = 1 / (W_Mᵀ·C_M·W_M) (paper Eq. 22), ``(...)`` in J⁻¹.

    Raises:
        InputError: malformed or zero wrench. UnreachablePoseError, SingularPoseError:
        see :func:`evaluate` (unless ``on_invalid="nan"``).
    """
    # κ alone skips the back substitution of the compiled path (paper Eq. 22 needs L⁻¹·W only).
    return kappa_and_deformation(manip, z, beta, gamma, wrench, method, on_invalid, False)[0]
