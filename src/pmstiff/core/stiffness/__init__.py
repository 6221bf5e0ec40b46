"""The stiffness of a described mechanism: the energy method (K_M by the strain energy over every
closure-keeping motion), the screw view of serial limbs, the Cartesian stiffness of a batch, the one
singularity threshold, and stacked linear algebra on tiny matrices.

``pmstiff.core.stiffness`` was one module in 0.3; its names now live in :mod:`pmstiff.core.stiffness.cartesian`
and resolve from here with a ``DeprecationWarning`` until 0.5.
"""

from ...deprecation import moved_names

__getattr__ = moved_names(__name__, "pmstiff.core.stiffness.cartesian")
