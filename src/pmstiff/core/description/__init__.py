"""The machine description (docs/format.md): the YAML sidecar read and checked against its URDF, the
elastic and mass data, and the unit-slip warnings.

``pmstiff.core.description`` was one module in 0.3; its names now live in :mod:`pmstiff.core.description.sidecar`
and resolve from here with a ``DeprecationWarning`` until 0.5.
"""

from ...deprecation import moved_names

__getattr__ = moved_names(__name__, "pmstiff.core.description.sidecar")
