"""The machine under load: the members' mass and weight, the elastic mechanism as a rigid tree with its
virtual joints made real, the nonlinear equilibrium with its analytic tangent, springs per member
until converged, limit points, self-weight, and the first-order deformed shape (docs/loads.md).

``pmstiff.core.loads`` was one module in 0.3; its names now live in :mod:`pmstiff.core.loads.entry`
and resolve from here with a ``DeprecationWarning`` until 0.5.
"""

from ...deprecation import moved_names

__getattr__ = moved_names(__name__, "pmstiff.core.loads.entry")
