"""pmstiff: elastostatic stiffness of parallel manipulators, built on Pinocchio.

SI units throughout the Python API (m, rad, N, N·m, Pa; κ in J⁻¹). Spatial
6-vectors are linear part first, as in Pinocchio. Heavy parts (Pinocchio model,
viewer, finite elements) are imported on first use.
"""

from __future__ import annotations

import importlib

from .deprecation import install as _install_moved_modules
from .errors import (
    ConvergenceError,
    DesignError,
    InputError,
    PmStiffError,
    PmStiffWarning,
    SingularPoseError,
    UnreachablePoseError,
)
from .machines.upr_pru.design import Design

_install_moved_modules()      # 0.3's module paths keep importing, with a DeprecationWarning

__version__ = "0.4.0.dev0"

__all__ = [
    "Design", "Manipulator", "Mechanism", "load", "PmStiffError", "PmStiffWarning", "DesignError", "UnreachablePoseError",
    "SingularPoseError", "InputError", "ConvergenceError", "identify", "design_experiment", "__version__",
]


#: Subpackages and modules reachable as attributes, imported on first access.
_SUBMODULES = {"core": "core", "machines": "machines", "gallery": "machines.gallery", "fea": "fea", "view": "view",
               "io": "io", "explore": "explore", "report": "report", "data": "data",
               "identification": "identification"}


def __getattr__(name: str):
    if name in ("Manipulator", "load"):
        from .machines.upr_pru import model  # deferred: pinocchio
        return getattr(model, name)
    if name == "Mechanism":
        from .core.mechanism import Mechanism  # deferred: pinocchio
        return Mechanism
    if name in ("identify", "design_experiment"):
        return getattr(importlib.import_module(".identification", __name__), name)   # pinocchio on first use
    if name in _SUBMODULES:                     # pmstiff.fea.deformation(...) without an import line
        return importlib.import_module(f".{_SUBMODULES[name]}", __name__)
    raise AttributeError(f"module 'pmstiff' has no attribute {name!r}")
