"""The FE entry point (optional ``fea`` extra): :func:`deformation` for any machine, and the cantilever check.

:func:`deformation` builds the OpenSees frame model of a machine from its description
(:mod:`pmstiff.fea.linear`: Timoshenko members, rigid parts by ``rigidLink``, joints as oriented
``zeroLength`` releases, compliances as springs) — for any :class:`pmstiff.Mechanism`, and for the paper's
2UPR–2PRU from a :class:`~pmstiff.machines.upr_pru.design.Design` and poses (z, β, γ)
(:func:`pmstiff.fea.paper.linear_deformation`, through the same builder and the machine's generated URDF
and sidecar). ``upr_pru_spec`` and ``convergence_study`` are re-exported from :mod:`pmstiff.fea.paper`,
their home. OpenSees is imported on first use.
"""

from __future__ import annotations

import numpy as np

from .linear import deformation as generic
from .linear import solve
from .opensees import new_model, opensees
from .paper import convergence_study, linear_deformation, upr_pru_spec

__all__ = ["deformation", "convergence_study", "upr_pru_spec", "cantilever_tip"]


def deformation(design, *args, **options) -> np.ndarray:
    """Platform deformation by the linear frame FE model, ``(..., 6)`` (m, rad).

    ``deformation(mechanism, q, wrench, ...)``: any described machine (a
    :class:`pmstiff.Mechanism`), by :func:`pmstiff.fea.linear.deformation` (``gravity=(gx, gy, gz)``
    m/s² adds the machine's own weight).
    ``deformation(design, z, beta, gamma, wrench, elements=8, penalty=1e6)``: the
    2UPR–2PRU of a :class:`~pmstiff.machines.upr_pru.design.Design`, by
    :func:`pmstiff.fea.paper.linear_deformation`.

    Raises:
        as :func:`pmstiff.fea.linear.deformation` or :func:`pmstiff.fea.paper.linear_deformation`.
    """
    from ..core.mechanism import Mechanism  # deferred: pinocchio
    if isinstance(design, Mechanism):
        return generic(design, *args, **options)
    return linear_deformation(design, *args, **options)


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
