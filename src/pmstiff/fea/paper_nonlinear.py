"""Large deformation of the paper's 2UPR–2PRU from a Design and a pose (z, β, γ).

The geometrically nonlinear model is the one of any described machine
(:mod:`pmstiff.fea.corotational`), built from the 2UPR–2PRU's generated description as the
linear front end builds its frame model (:func:`pmstiff.fea.deformation`): corotational
Timoshenko members, pins that turn with their bodies, a rigid platform, dead loads at o in load
steps. What this module adds is the paper's inputs and its linear reference (the closed-form
strain-energy model, :func:`pmstiff.machines.upr_pru.stiffness.deformation`).
"""

from __future__ import annotations

import numpy as np

from ..core.screws import check_wrench
from ..errors import ConvergenceError, InputError
from ..machines.upr_pru.design import Design, as_design
from ..machines.upr_pru.kinematics import assemble
from ..machines.upr_pru.stiffness import deformation as analytic
from . import corotational
from .frontend import upr_pru_spec
from .stepping import check_factors, threshold

__all__ = ["deformation_path", "deformation", "load_sweep", "threshold"]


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


def deformation(design: Design, z: float, beta: float, gamma: float, wrench,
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
