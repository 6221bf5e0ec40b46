"""Large deformation of the paper's 2UPR–2PRU from a Design and a pose (z, β, γ): the old name of
the nonlinear half of :mod:`pmstiff.fea.paper` (the one FE module of the paper machine), kept importable.
``deformation`` here is :func:`pmstiff.fea.paper.nonlinear_deformation`."""

from __future__ import annotations

from .paper import deformation_path, load_sweep, threshold
from .paper import nonlinear_deformation as deformation

__all__ = ["deformation_path", "deformation", "load_sweep", "threshold"]
