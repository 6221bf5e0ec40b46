"""One error family for the whole project.

Every message names the value that was received and what was expected, so a
user can fix the input without reading a traceback.
"""

from __future__ import annotations


class PmStiffError(Exception):
    """Base of every error pmstiff raises on bad input or an impossible request."""


class DesignError(PmStiffError, ValueError):
    """A design field is missing, malformed or out of its physical range."""


class UnreachablePoseError(PmStiffError, ValueError):
    """The pose cannot be assembled: a limb is too short (negative root in paper Eq. 4)."""


class SingularPoseError(PmStiffError, ValueError):
    """The pose is singular: the stiffness matrix cannot be inverted there."""


class InputError(PmStiffError, ValueError):
    """A wrench, pose array or file is malformed."""


class ConvergenceError(PmStiffError, RuntimeError):
    """A numerical solve (forward kinematics) did not converge."""


class PmStiffWarning(UserWarning):
    """A value that is legal but looks wrong (a length in mm, a modulus in MPa)."""
