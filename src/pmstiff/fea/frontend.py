"""Linear frame finite-element model in OpenSees (optional ``fea`` extra): entry point and tools.

:func:`deformation` builds the OpenSees frame model of a machine from its description
(:mod:`pmstiff.fea.linear`: Timoshenko members, rigid parts by ``rigidLink``, joints as
oriented ``zeroLength`` releases, compliances as springs) — for any
:class:`pmstiff.Mechanism`, and for the paper's 2UPR–2PRU from a
:class:`~pmstiff.machines.upr_pru.design.Design` and poses (z, β, γ), through the same
builder and the machine's generated URDF and sidecar. This is the paper's ANSYS model: each
limb link ``elements`` ``ElasticTimoshenkoBeam`` elements (shear area k·A) between its two
end joints, each joint oriented on its axes with stiff springs on the constrained
directions only, the base clamped, the platform rigid, the load at o.

The joint springs are ``penalty`` times the stiffest link's own stiffness (E·A/l for the
translations, E·I/l for the rotations), so the model's error against a rigid joint is of
order 1/penalty; :func:`convergence_study` measures it. ``ElasticTimoshenkoBeam`` is exact
for a uniform beam loaded at its ends, so the result does not depend on ``elements``.

Wrench (Fx, Fy, Fz, Mx, My, Mz) and deformation (δx, δy, δz, δθ, δφ, δψ) at o,
base axes, SI (N, N·m; m, rad). OpenSees is imported on first use.
"""

from __future__ import annotations

import functools

import numpy as np

from ..core.screws import check_wrench
from ..errors import InputError
from ..machines.upr_pru.design import Design, as_design
from ..machines.upr_pru.kinematics import assemble
from ..machines.upr_pru.stiffness import deformation as analytic
from .linear import deformation as generic
from .linear import deformation_spec, solve, spec_of
from .tools import DEFAULT_PENALTY, check_options, new_model, opensees, relative_errors


@functools.lru_cache(maxsize=8)
def upr_pru_spec(design: Design):
    """The generic FE input of the 2UPR–2PRU of ``design`` and its Manipulator (cached)."""
    from ..machines.upr_pru.model import Manipulator  # deferred: pinocchio
    man = Manipulator(design)
    return spec_of(man.mechanism), man


def deformation(design, *args, **options) -> np.ndarray:
    """Platform deformation by the linear frame FE model, ``(..., 6)`` (m, rad).

    ``deformation(mechanism, q, wrench, ...)``: any described machine (a
    :class:`pmstiff.Mechanism`), by :func:`pmstiff.fea.linear.deformation` (``gravity=(gx, gy, gz)``
    m/s² adds the machine's own weight).
    ``deformation(design, z, beta, gamma, wrench, elements=8, penalty=1e6)``: the
    2UPR–2PRU of a :class:`~pmstiff.machines.upr_pru.design.Design` or of a Manipulator (below).
    """
    from ..core.mechanism import Mechanism  # deferred: pinocchio
    if isinstance(design, Mechanism):
        return generic(design, *args, **options)
    return _design_deformation(as_design(design), *args, **options)


def _design_deformation(design: Design, z, beta, gamma, wrench, elements: int = 8,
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
        (see :func:`relative_errors`).

    Raises:
        ImportError, UnreachablePoseError, InputError: see :func:`deformation`.
    """
    ref = analytic(design, z, beta, gamma, wrench)
    out = {"analytic": ref, "mesh": [], "penalty": []}
    for n in elements:
        D = deformation(design, z, beta, gamma, wrench, elements=n, penalty=fixed_penalty)
        et, er = relative_errors(D, ref)
        out["mesh"].append({"elements": int(n), "deformation": D, "err_translation": et,
                            "err_rotation": er})
    for pen in penalties:
        D = deformation(design, z, beta, gamma, wrench, elements=fixed_elements, penalty=pen)
        et, er = relative_errors(D, ref)
        out["penalty"].append({"penalty": float(pen), "deformation": D, "err_translation": et,
                               "err_rotation": er})
    return out


def cantilever_tip(E: float, G: float, area: float, inertia: float, polar: float,
                   shear_area: float, length: float, load, elements: int = 8) -> np.ndarray:
    """Tip displacement and rotation of a linear Timoshenko cantilever along x, ``(6,)``.

    Clamped at the origin, ``elements`` ``ElasticTimoshenkoBeam`` elements, ``load``
    (6,) at the tip in global axes (N, N·m). SI in and out.

    Raises:
        ImportError: openseespy is missing.
    """
    ops = opensees()
    new_model(ops)
    for j in range(elements + 1):
        ops.node(j + 1, length * j / elements, 0.0, 0.0)
    ops.fix(1, 1, 1, 1, 1, 1, 1)
    ops.geomTransf("Linear", 1, 0.0, 0.0, 1.0)
    for j in range(elements):
        ops.element("ElasticTimoshenkoBeam", j + 1, j + 1, j + 2, E, G, area, polar, inertia,
                    inertia, shear_area, shear_area, 1)
    out = solve(ops, elements + 1, np.asarray(load, float))
    ops.wipe()
    return out
