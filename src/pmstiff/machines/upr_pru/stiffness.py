"""Overall stiffness K_M, deformation D_M and the stiffness index κ (paper Eqs. 18–22).

Two independent routes to the limb wrench matrices W_L:
``method="analytic"`` uses the paper's unit screws (:mod:`pmstiff.machines.upr_pru.screws`) on the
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

from ... import units
from ...core.spatial.screws import check_wrench, reciprocal_wrenches
from ...core.stiffness.conditioning import SINGULAR_CONDITION, balanced_condition
from ...errors import InputError, SingularPoseError
from .beam_compliance import beam_compliance, limb_beam_compliance, limb_compliance
from .design import Design, as_design
from .kinematics import Assembly, assemble, check_pose_arrays, warn_outside_z_range
from .screws import analytic_wrenches

METHODS = ("analytic", "pinocchio")
#: Batches with fewer poses than this run ``method="analytic"`` in numpy (the reference path of
#: :func:`evaluate`) rather than the compiled kernel: one pose should not pay numba's import
#: and first compile (about 1 s). Both apply the same reach and singularity rules.
SMALL_BATCH = 64
_LIMB_KIND = ("UPR", "UPR", "PRU", "PRU")


@dataclass(frozen=True)
class Stiffness:
    """Stiffness of a batch of poses; arrays carry the batch shape ``(...)`` first.

    Attributes:
        K_M: ``(..., 6, 6)`` overall stiffness at o, base axes (paper Eq. 21).
        W_L: ``(..., 4, 6, 3)`` limb wrench bases (unit screws for "analytic").
        C_L: ``(..., 4, 3, 3)`` limb compliances in that basis.
        condition: ``(...)`` balanced condition number of K_M
            (:func:`pmstiff.core.stiffness.conditioning.balanced_condition`); inf at a limb
            singularity, NaN where unreachable.
        reachable: ``(...)`` False where a limb cannot reach (K_M is NaN there).
        singular: ``(...)`` True at an inverse-kinematic singularity (a PRU link
            parallel to x), where a limb's joint twists lose rank, or where the balanced
            condition number exceeds :data:`~pmstiff.core.stiffness.conditioning.SINGULAR_CONDITION`
            (K_M is NaN there).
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


_design = as_design


@functools.lru_cache(maxsize=8)
def _manipulator(design: Design):
    from .model import Manipulator  # deferred: pinocchio
    return Manipulator(design)


def as_manipulator(manip):
    """The Manipulator of a Design (cached, one per design), or ``manip`` itself."""
    return _manipulator(manip) if isinstance(manip, Design) else manip


def check_method(method: str) -> None:
    """Raises InputError unless ``method`` is one of :data:`METHODS`."""
    if not isinstance(method, str) or method not in METHODS:
        raise InputError(f"method = {method!r}: expected one of {METHODS}")


def _check_flag(name: str, value) -> None:
    if not isinstance(value, str) or value not in ("raise", "nan"):
        raise InputError(f"{name} = {value!r}: expected 'raise' or 'nan'")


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
    W, ok = _limb_wrenches(J, tol)
    return W, ok.all(-1)


def _limb_wrenches(J, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """:func:`pinocchio_wrenches` with the ok mask per limb, ``(..., 4)``."""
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
    return W.reshape(shape + (6, 3)), ok.reshape(shape)


def evaluate(manip, z, beta, gamma, method: str = "analytic",
             on_unreachable: str = "raise", on_singular: str = "raise") -> Stiffness:
    """K_M and its ingredients for a batch of poses (the numpy reference path).

    Args:
        manip: a :class:`~pmstiff.Design`; ``method="pinocchio"`` uses its cached
            :class:`~pmstiff.Manipulator` (passing a Manipulator is deprecated: DeprecationWarning).
        z, beta, gamma: poses (m, rad, rad), broadcastable, shape ``(...)``.
        method: ``"analytic"`` (paper screws) or ``"pinocchio"`` (frame Jacobians).
        on_unreachable, on_singular: ``"raise"`` or ``"nan"`` (NaN and a mask).

    Returns:
        :class:`Stiffness` with arrays of the poses' broadcast shape.

    Raises:
        UnreachablePoseError: a limb cannot reach (``on_unreachable="raise"``).
        SingularPoseError: a pose is singular (``on_singular="raise"``): a PRU link
            parallel to x, a limb whose joint twists lose rank, or a balanced condition
            number of K_M above :data:`~pmstiff.core.stiffness.conditioning.SINGULAR_CONDITION`.
            The message names the pose and, where one is to blame, the limb.
        InputError: bad manipulator, method, flag or pose arrays.

    Warns:
        PmStiffWarning: a pose height outside ``design.z_range``.
    """
    design = _design(manip)
    check_method(method)
    _check_flag("on_unreachable", on_unreachable)
    _check_flag("on_singular", on_singular)
    z, beta, gamma = check_pose_arrays(z, beta, gamma)
    warn_outside_z_range(design, z, stacklevel=3)
    return _evaluate(manip, design, z, beta, gamma, method, on_unreachable, on_singular)


def _evaluate(manip, design: Design, z, beta, gamma, method, on_unreachable, on_singular) -> Stiffness:
    asm = assemble(design, z, beta, gamma, on_unreachable)
    # Limbs at fault, (..., 4): a PRU link parallel to x (Eq. 4 radicand zero); with
    # Pinocchio also a limb whose joint twists lose rank.
    limb_bad = np.zeros(asm.shape + (4,), bool)
    limb_bad[..., 2:] = (asm.margin == 0) & asm.reachable[..., None]
    good = asm.reachable & ~limb_bad.any(-1)
    with np.errstate(all="ignore"):            # NaN rows of bad poses are masked below
        if method == "analytic":
            W = analytic_wrenches(asm)
            C_beam = limb_beam_compliance(design, asm)
        else:
            W, C_beam, limbs_ok = _pinocchio_parts(as_manipulator(manip), asm, good)
            limb_bad |= ~limbs_ok & good[..., None]
            good &= limbs_ok.all(-1)
        W = np.where(good[..., None, None, None], W, np.nan)
        C_L = limb_compliance(C_beam, W)
        safe = np.where(good[..., None, None, None], C_L, np.eye(3))
        K = assemble_stiffness(np.where(good[..., None, None, None], W, 0.0), safe)
    condition = np.where(good, balanced_condition(np.where(good[..., None, None], K, np.eye(6))),
                         np.where(asm.reachable, np.inf, np.nan))
    singular = asm.reachable & ~(good & (condition <= SINGULAR_CONDITION))
    K = np.where((asm.reachable & ~singular)[..., None, None], K, np.nan)
    if on_singular == "raise" and singular.any():
        _raise_singular(design, asm, singular, condition, limb_bad)
    return Stiffness(K_M=K, W_L=W, C_L=C_L, condition=condition,
                     reachable=asm.reachable, singular=singular)


def _pinocchio_parts(manip, asm: Assembly, ok_pose):
    J = np.full(asm.shape + (4, 6, 4), np.nan)
    A = np.full(asm.shape + (4, 3), np.nan)
    B = np.full_like(A, np.nan)
    o = np.full(asm.shape + (3,), np.nan)
    if ok_pose.any():
        z, b, g = asm.z[ok_pose], asm.beta[ok_pose], asm.gamma[ok_pose]
        J[ok_pose] = manip.limb_jacobians(z, b, g)
        A[ok_pose], B[ok_pose], o[ok_pose] = manip.link_endpoints(z, b, g)
    W, limbs_ok = _limb_wrenches(J)
    C_beam = beam_compliance(manip.design, A, B, o[..., None, :])
    return W, C_beam, limbs_ok | ~ok_pose[..., None]


def _pose_text(asm_or_z, beta=None, gamma=None, idx=()) -> str:
    if beta is None:
        z, beta, gamma = asm_or_z.z[idx], asm_or_z.beta[idx], asm_or_z.gamma[idx]
    else:
        z = asm_or_z
    return f"pose z = {units.length(z)}, beta = {units.angle(beta)}, gamma = {units.angle(gamma)}"


def _raise_singular(design: Design, asm: Assembly, singular, condition, limb_bad) -> None:
    idx = tuple(np.argwhere(singular)[0]) if singular.ndim else ()
    bad = limb_bad[idx]
    if bad.any():
        k = int(np.argmax(bad))
        if k >= 2 and asm.margin[idx + (k - 2,)] == 0:
            detail = (f"limb {k + 1} (PRU): a PRU link is parallel to x (inverse-kinematic "
                      "singularity, paper Eq. 4)")
        else:
            detail = (f"limb {k + 1} ({_LIMB_KIND[k]}): its joint twists lose rank, so its wrench "
                      "space is undefined")
    else:
        detail = (f"balanced cond(K_M) = {units.number(condition[idx], 3)} > "
                  f"{SINGULAR_CONDITION:g} (K_M is numerically singular)")
    raise SingularPoseError(f"{_pose_text(asm, idx=idx)} is singular: {detail}; "
                            "expected a pose away from the singular configurations")


def _raise_status(manip, z, beta, gamma, status) -> None:
    """Raise the error of the first invalid pose of a compiled batch, with its message."""
    if not np.any(status != 0):
        return
    idx = tuple(np.argwhere(status != 0)[0]) if status.ndim else ()
    z, beta, gamma = (float(np.broadcast_to(v, status.shape)[idx]) for v in (z, beta, gamma))
    _evaluate(manip, _design(manip), z, beta, gamma, "analytic", "raise", "raise")
    raise SingularPoseError(f"{_pose_text(z, beta, gamma)} is singular: K_M is not positive "
                            "definite or too ill-conditioned; expected a pose away from the "
                            "singular configurations")


def _poses(manip, z, beta, gamma, method, on_invalid, *extra_shapes):
    """Check the common arguments; the design, the broadcast poses and their batch shape."""
    design = _design(manip)
    check_method(method)
    _check_flag("on_invalid", on_invalid)
    z, beta, gamma = check_pose_arrays(z, beta, gamma, copy=False)    # read only: no copies
    try:
        shape = np.broadcast_shapes(z.shape, *extra_shapes)
    except ValueError:
        raise InputError(f"poses of shape {z.shape} and wrench of shape {extra_shapes[0] + (6,)}: "
                         "expected broadcastable batch shapes (the wrench's last axis is its "
                         "6 components)") from None
    warn_outside_z_range(design, z, stacklevel=4)
    return design, z, beta, gamma, shape


def stiffness(manip, z, beta, gamma, method: str = "analytic", on_invalid: str = "raise") -> np.ndarray:
    """Overall stiffness K_M (paper Eq. 21), ``(..., 6, 6)``, SI.

    ``method="analytic"`` runs the paper's closed forms: in numpy (:func:`evaluate`)
    for fewer than :data:`SMALL_BATCH` poses, compiled (:mod:`~.batch`) otherwise, with
    the same rules; ``"pinocchio"`` the generic path of :func:`evaluate`. With
    ``on_invalid="nan"`` unreachable and singular poses give NaN instead of raising.

    Raises:
        UnreachablePoseError, SingularPoseError, InputError: see :func:`evaluate`.
    """
    design, z, beta, gamma, shape = _poses(manip, z, beta, gamma, method, on_invalid)
    if method == "pinocchio" or z.size < SMALL_BATCH:
        return _evaluate(manip, design, z, beta, gamma, method, on_invalid, on_invalid).K_M
    from . import batch  # deferred: numba
    K, status = batch.stiffness(design, z, beta, gamma, _checked=True)
    if on_invalid == "raise":
        _raise_status(manip, z, beta, gamma, status)
    return K


def compliance(manip, z, beta, gamma, method: str = "analytic", on_invalid: str = "raise") -> np.ndarray:
    """Overall compliance C_M = K_M⁻¹, ``(..., 6, 6)``, SI. Raises as :func:`stiffness`."""
    K = stiffness(manip, z, beta, gamma, method, on_invalid)
    ok = np.isfinite(K).all((-1, -2))
    C = np.linalg.inv(np.where(ok[..., None, None], K, np.eye(6)))
    return np.where(ok[..., None, None], (C + np.swapaxes(C, -1, -2)) / 2, np.nan)


def kappa_and_deformation(manip, z, beta, gamma, wrench, method: str = "analytic",
                          on_invalid: str = "raise", _with_deformation: bool = True):
    """(κ ``(...)`` J⁻¹, D_M ``(..., 6)`` m | rad) in one pass; see :func:`stiffness_index`.

    Raises:
        InputError: malformed or zero wrench, shapes that do not broadcast.
        UnreachablePoseError, SingularPoseError: see :func:`evaluate`.
    """
    w = check_wrench(wrench, nonzero=True)
    design, z, beta, gamma, shape = _poses(manip, z, beta, gamma, method, on_invalid, w.shape[:-1])
    if method == "analytic" and int(np.prod(shape)) >= SMALL_BATCH:
        from . import batch  # deferred: numba
        # The compiled κ path applies the balanced-condition limit itself (batch.py).
        out = batch.kappa(design, z, beta, gamma, w, with_deformation=_with_deformation, _checked=True)
        if on_invalid == "raise":
            _raise_status(manip, z, beta, gamma, out[-1])
        return out[0], (out[1] if _with_deformation else None)     # NaN where the status is not 0
    K = _evaluate(manip, design, z, beta, gamma, method, on_invalid, on_invalid).K_M
    K, w = np.broadcast_to(K, shape + (6, 6)), np.broadcast_to(w, shape + (6,))
    ok = np.isfinite(K).all((-1, -2))
    with np.errstate(all="ignore"):
        D = np.linalg.solve(np.where(ok[..., None, None], K, np.eye(6)), w[..., None])[..., 0]
        D = np.where(ok[..., None], D, np.nan)
        kappa = 1.0 / np.einsum("...i,...i->...", w, D)                  # paper Eq. 22
    return kappa, D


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
