"""Natural modes with the actuators locked: the light-member model, and heavy members as springs in a
row carrying their mass (docs/loads.md, section 7); the ``Modes`` record.

``pmstiff.core.modes`` was one module in 0.3; its names now live in :mod:`pmstiff.core.modes.natural`
and resolve from here with a ``DeprecationWarning`` until 0.5.
"""

from ...deprecation import moved_names

__getattr__ = moved_names(__name__, "pmstiff.core.modes.natural")
