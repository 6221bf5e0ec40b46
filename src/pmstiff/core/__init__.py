"""The generic core: knows descriptions, Pinocchio models and elasticity, names no machine.

Subpackages along the import chain, bottom up: :mod:`~pmstiff.core.spatial` → :mod:`~pmstiff.core.elasticity`
→ :mod:`~pmstiff.core.description` → :mod:`~pmstiff.core.kinematics` → :mod:`~pmstiff.core.stiffness` →
:mod:`~pmstiff.core.loads` → :mod:`~pmstiff.core.modes` → :mod:`~pmstiff.core.machining`; on top,
:mod:`~pmstiff.core.mechanism` (``Mechanism``, the public API) and :mod:`~pmstiff.core.summary`.
"""
