"""The paper's 2UPR–2PRU in the FE models (optional ``fea`` extra): a Design and poses (z, β, γ) in.

The paper machine has no FE model of its own: its generated URDF and sidecar are described like any
machine's (:func:`upr_pru_spec`), the pose becomes the closed-form configuration (paper Eqs. 1–4) and
the models are the generic ones.

- Linear (:func:`linear_deformation`, also ``pmstiff.fea.deformation(design, z, β, γ, wrench)``): the
  paper's ANSYS model through :mod:`pmstiff.fea.linear`: each limb link ``elements``
  ``ElasticTimoshenkoBeam`` elements (shear area k·A) between its two end joints, each joint oriented
  on its axes with stiff springs on the constrained directions only, the base clamped, the platform
  rigid, the load at o. The joint springs are ``penalty`` times the stiffest link's own stiffness
  (E·A/l for the translations, E·I/l for the rotations), so the model's error against a rigid joint is
  of order 1/penalty; :func:`convergence_study` measures it. ``ElasticTimoshenkoBeam`` is exact for a
  uniform beam loaded at its ends, so the result does not depend on ``elements``.
- Geometrically nonlinear (:func:`deformation_path`, :func:`nonlinear_deformation`,
  :func:`load_sweep`) through :mod:`pmstiff.fea.corotational`: corotational Timoshenko members, pins
  that turn with their bodies, a rigid platform, dead loads at o in load steps; the linear reference is
  the closed-form strain-energy model (:func:`pmstiff.machines.upr_pru.stiffness.deformation`).

Wrench (Fx, Fy, Fz, Mx, My, Mz) and deformation (δx, δy, δz, δθ, δφ, δψ) at o, base axes, SI (N, N·m;
m, rad). OpenSees is imported on first use.
"""

from __future__ import annotations

import functools

import numpy as np

from ..core.spatial.screws import check_wrench
from ..errors import ConvergenceError, InputError
from ..machines.upr_pru.design import Design, as_design
from ..machines.upr_pru.kinematics import assemble
from ..machines.upr_pru.stiffness import deformation as analytic
from . import corotational
from .linear import deformation_spec, spec_of
from .opensees import DEFAULT_PENALTY, check_options, opensees, relative_errors
from .stepping import check_factors, threshold

__all__ = ["upr_pru_spec", "linear_deformation", "convergence_study", "deformation_path",
           "nonlinear_deformation", "load_sweep", "threshold"]


@functools.lru_cache(maxsize=8)
def upr_pru_spec(design: Design):
    """The generic FE input of the 2UPR–2PRU of ``design`` and its Manipulator (cached)."""
    from ..machines.upr_pru.model import Manipulator  # deferred: pinocchio
    man = Manipulator(design)
    return spec_of(man.mechanism), man


def linear_deformation(design: Design, z, beta, gamma, wrench, elements: int = 8,
                       penalty: float = DEFAULT_PENALTY) -> np.ndarray:
    """Platform deformation of the 2UPR–2PRU by the linear frame FE model, ``(..., 6)`` (m, rad).

    Args:
        design: the manipulator, a :class:`~pmstiff.Design` or a :class:`~pmstiff.Manipulator`.
        z, beta, gamma: poses (m, rad, rad), broadcastable; one FE solve per pose.
        wrench: W_M = (Fx, Fy, Fz, Mx, My, Mz) at o, base axes (N, N·m), ``(..., 6)``.
        elements: Timoshenko beam elements per limb link.
        penalty: joint spring stiffness over the link stiffness (dimensionless).

    Returns:
        (δx, δy, δz, δθ, δφ, δψ): displacement and small rotation about x, y, z of
        the node at o, base axes.

    Raises:
        ImportError: openseespy is missing (with the install hint).
        UnreachablePoseError: a pose is out of reach. SingularPoseError: the FE model
            cannot be solved. InputError: malformed design, pose, wrench or options, or
            batch shapes that do not broadcast.
    """
    design = as_design(design)
    elements, penalty = check_options(elements, penalty)
    w = check_wrench(wrench)
    asm = assemble(design, z, beta, gamma)            # UnreachablePoseError names the limb
    try:
        shape = np.broadcast_shapes(asm.shape, w.shape[:-1])
    except ValueError:
        raise InputError(f"poses of shape {asm.shape} and wrench of shape {w.shape}: expected "
                         "broadcastable batch shapes") from None
    opensees()
    spec, man = upr_pru_spec(design)
    q = man.configuration(z, beta, gamma)
    q = np.broadcast_to(q, shape + q.shape[-1:])
    w = np.broadcast_to(w, shape + (6,))
    out = np.empty(shape + (6,))
    for k in np.ndindex(*shape):
        out[k] = deformation_spec(spec, q[k], w[k], elements, penalty)
    return out


def convergence_study(design: Design, z: float, beta: float, gamma: float, wrench,
                      elements=(1, 2, 4, 8, 16), penalties=(1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8),
                      fixed_elements: int = 8,
                      fixed_penalty: float = DEFAULT_PENALTY) -> dict:
    """FE against the analytic model as the mesh is refined and the joint penalty raised.

    Args:
        design, z, beta, gamma, wrench: one pose and load (SI).
        elements: mesh sizes to try (with ``fixed_penalty``).
        penalties: joint penalty factors to try (with ``fixed_elements``).

    Returns:
        ``{"analytic": (6,), "mesh": [{"elements", "deformation", "err_translation",
        "err_rotation"}...], "penalty": [{"penalty", ...}...]}``; errors are relative
        (see :func:`pmstiff.fea.opensees.relative_errors`).

    Raises:
        ImportError, UnreachablePoseError, InputError: see :func:`linear_deformation`.
    """
    ref = analytic(design, z, beta, gamma, wrench)
    out = {"analytic": ref, "mesh": [], "penalty": []}
    for n in elements:
        D = linear_deformation(design, z, beta, gamma, wrench, elements=n, penalty=fixed_penalty)
        et, er = relative_errors(D, ref)
        out["mesh"].append({"elements": int(n), "deformation": D, "err_translation": et,
                            "err_rotation": er})
    for pen in penalties:
        D = linear_deformation(design, z, beta, gamma, wrench, elements=fixed_elements, penalty=pen)
        et, er = relative_errors(D, ref)
        out["penalty"].append({"penalty": float(pen), "deformation": D, "err_translation": et,
                               "err_rotation": er})
    return out


def deformation_path(design: Design, z: float, beta: float, gamma: float, wrench,
                     factors=(1.0,), elements: int = 8, max_step: float = 0.02,
                     min_step: float = 1e-6, **options) -> dict:
    """Nonlinear platform deformation at o under the load scaled by each factor.

    Args:
        design: the manipulator (a Design or a Manipulator). z, beta, gamma: one pose (m, rad, rad).
        wrench: W_M at o, base axes (N, N·m), ``(6,)``, applied as a dead load.
        factors: increasing load factors at which to record (the last one is the goal).
        elements: corotational Timoshenko elements per link.
        max_step: largest load step (fraction of the full load).
        min_step: give up when a halved step falls below this.
        options: ``stiff``, ``soft``, ``joint_length`` of
            :class:`pmstiff.fea.corotational.CorotationalFrame`.

    Returns:
        ``{"factors": (n,), "D": (n, 6), "reached": float, "converged": bool}`` as
        :func:`pmstiff.fea.corotational.deformation_path`: the factors reached, the deformations
        there (δx, δy, δz in m; the platform's rotation vector in rad, base axes), the last
        converged load factor, and whether it is the last requested one.

    Raises:
        ImportError: openseespy is missing. UnreachablePoseError: pose out of reach (names the
        limb). InputError: bad pose, wrench, options or factors.
    """
    design = as_design(design)
    try:
        z, beta, gamma = float(z), float(beta), float(gamma)
    except (TypeError, ValueError):
        raise InputError(f"pose ({z!r}, {beta!r}, {gamma!r}): expected one (z, beta, gamma) in "
                         "m, rad, rad") from None
    w = check_wrench(wrench)
    if w.shape != (6,):
        raise InputError(f"wrench of shape {w.shape}: expected one (6,) load")
    assemble(design, z, beta, gamma)                  # UnreachablePoseError names the limb
    spec, man = upr_pru_spec(design)
    return corotational.deformation_path(spec, man.configuration(z, beta, gamma), w, factors,
                                         elements, max_step, min_step, **options)


def nonlinear_deformation(design: Design, z: float, beta: float, gamma: float, wrench,
                          elements: int = 8, **options) -> np.ndarray:
    """Geometrically nonlinear platform deformation at o, ``(6,)`` (m; rotation vector, rad).

    Raises:
        ConvergenceError: Newton failed before the full load (the message gives the
            factor reached). ImportError, UnreachablePoseError, InputError: see
            :func:`deformation_path`.
    """
    out = deformation_path(design, z, beta, gamma, wrench, (1.0,), elements, **options)
    if not out["converged"]:
        raise ConvergenceError(f"nonlinear FE solve stopped at load factor {out['reached']:.4g} "
                               "of the requested load: expected to reach 1")
    return out["D"][-1]


def load_sweep(design: Design, z: float, beta: float, gamma: float, wrench,
               factors=None, elements: int = 8, levels=(0.01, 0.05), **options) -> dict:
    """Relative error of the linear model against the nonlinear FE as the load grows.

    The linear deformation at factor λ is λ·D_M (paper Eq. 21 model). Errors as in
    :func:`pmstiff.fea.relative_errors` (translation and rotation parts separately),
    with the nonlinear result as reference.

    Returns:
        dict with ``factors`` (n,), ``linear`` and ``nonlinear`` (n, 6) (m, rad),
        ``err_translation``, ``err_rotation``, ``err_max`` (n,), ``reached``,
        ``converged`` and ``thresholds`` {level: factor or None}, as
        :func:`pmstiff.fea.corotational.load_sweep`.

    Raises:
        ImportError, UnreachablePoseError, InputError: see :func:`deformation_path`.
    """
    design = as_design(design)
    factors = np.logspace(-3, 0, 13) if factors is None else check_factors(factors)
    reference = analytic(design, z, beta, gamma, wrench)     # checks the pose and the wrench
    spec, man = upr_pru_spec(design)
    options.setdefault("max_step", 0.02)                     # as deformation_path
    return corotational.load_sweep(spec, man.configuration(float(z), float(beta), float(gamma)),
                                   wrench, factors, elements, reference, levels, **options)
