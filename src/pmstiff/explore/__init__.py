"""Design exploration: workspace sweeps of many designs, on every core or a Dask cluster,
and multi-objective dimensional synthesis of the 2UPR–2PRU (NSGA-II).

Needs the ``explore`` extra (xarray, netCDF4, dask[distributed], pymoo); those are
imported on first use. ``pmstiff.explore.sweep`` and ``pmstiff.explore.optimize`` are the
functions; their modules are ``pmstiff.explore.sweep`` / ``.optimize`` in ``sys.modules``
(import names from them: ``from pmstiff.explore.sweep import Evaluator``).
"""

from __future__ import annotations

from ..io.designs import load_designs
from .optimize import VARIABLES, Bounds, OptimizationResult, optimize
from .sweep import UPR_PRU, Evaluator, sweep

__all__ = ["sweep", "Evaluator", "UPR_PRU", "optimize", "Bounds", "OptimizationResult", "VARIABLES",
           "load_designs"]
