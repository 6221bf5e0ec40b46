"""One error family for the whole project, and its warning category.

Every message names the value that was received and what was expected, so a
user can fix the input without reading a traceback. Pose lengths and angles in
messages go through :mod:`pmstiff.units`, so the same error reads in SI from
the Python API and in the command line's units (mm, deg) from ``pmstiff``.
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
    """A wrench, pose array, option or file is malformed."""


class ConvergenceError(PmStiffError, RuntimeError):
    """A numerical solve (forward kinematics) did not converge."""


class PmStiffWarning(UserWarning):
    """Input that is valid but suspicious: a design that looks written in mm, a pose
    outside the design's operating range. The command line prints one
    ``pmstiff: warning: ...`` line per warning."""


def shown(value):
    """``value`` as a message shows it: strings that read as numbers become numbers (PyYAML leaves
    ``210.0e9`` a string; echoing ``'210.0e9'`` would suggest it was refused for being quoted),
    inside lists, tuples and mappings too. Anything else is returned as it is."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    if isinstance(value, (list, tuple)):
        return type(value)(shown(v) for v in value)
    if isinstance(value, dict):
        return {k: shown(v) for k, v in value.items()}
    return value
