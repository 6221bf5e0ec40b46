"""The generic core: knows descriptions, Pinocchio models and elasticity, names no machine.

Subpackages along the import chain, bottom up: :mod:`~pmstiff.core.spatial` → :mod:`~pmstiff.core.elasticity`
→ :mod:`~pmstiff.core.description` → :mod:`~pmstiff.core.kinematics` → :mod:`~pmstiff.core.stiffness` →
:mod:`~pmstiff.core.loads` → :mod:`~pmstiff.core.modes` → :mod:`~pmstiff.core.machining`; on top,
:mod:`~pmstiff.core.mechanism` (``Mechanism``, the public API) and :mod:`~pmstiff.core.summary`.
"""

from pathlib import Path as _Path

from ..kernel_cache import tie as _tie

#: The modules whose numba kernels call one another: their cache is kept or dropped together.
KERNEL_MODULES = ("kinematics/tree.py", "kinematics/continuation.py", "kinematics/batch_assembly.py",
                  "kinematics/compiled_closure.py", "kinematics/compiled_newton.py", "stiffness/energy_rows.py",
                  "stiffness/compiled_linalg.py", "stiffness/compiled_members.py", "stiffness/compiled_energy.py",
                  "stiffness/compiled_stiffness.py")
_tie("core", [_Path(__file__).parent / m for m in KERNEL_MODULES])
