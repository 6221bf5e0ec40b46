"""Design exploration: workspace sweeps of many designs, on every core or a Dask cluster,
and multi-objective dimensional synthesis of the 2UPR–2PRU (NSGA-II).

Needs the ``explore`` extra (xarray, netCDF4, dask[distributed], pymoo); nothing heavy is
imported before first use.
"""

from __future__ import annotations

__all__ = ["sweep", "Evaluator", "optimize", "report_section", "load_designs"]


def __getattr__(name: str):
    if name in ("sweep", "Evaluator", "UPR_PRU"):
        from . import sweep as _sweep
        return getattr(_sweep, name)
    if name in ("optimize", "report_section", "Bounds", "OptimizationResult"):
        from . import optimize as _opt
        return getattr(_opt, name)
    if name == "load_designs":
        from .cli import load_designs
        return load_designs
    raise AttributeError(f"module 'pmstiff.explore' has no attribute {name!r}")
