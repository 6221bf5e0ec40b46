"""Closed-loop kinematics: the Pinocchio tree with rebuilt joints, frames per configuration (compiled
for batches), closure equations and assembly (one pose or a grid by continuation), mobility and
closed-loop Jacobians, what a configuration must be, the tool point, and ``Linkage``, which holds them.

``pmstiff.core.kinematics`` was one module in 0.3; its names now live in :mod:`pmstiff.core.kinematics.mobility`
and resolve from here with a ``DeprecationWarning`` until 0.5.
"""

from ...deprecation import moved_names

__getattr__ = moved_names(__name__, "pmstiff.core.kinematics.mobility")
