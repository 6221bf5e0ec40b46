"""0.4's calling convention, and the shims that keep 0.3's spellings working for one release.

The convention (STYLE.md): ``q`` first, then the load, then keyword-only options in one order
(``method``, ``on_invalid``, ``gravity``, ``elements``, ``at``). A call written for 0.3, with its options
by position, still runs and gets a ``DeprecationWarning`` that names the keyword spelling; 0.5 drops it.
"""

from __future__ import annotations

import warnings

#: The release that drops the 0.3 spellings.
REMOVED_IN = "0.5"


def deprecated(old: str, new: str, stacklevel: int = 3) -> None:
    """One ``DeprecationWarning``: ``old`` is deprecated since 0.4, use ``new``."""
    warnings.warn(f"{old} is deprecated since pmstiff 0.4 and goes in {REMOVED_IN}: use {new}", DeprecationWarning,
                  stacklevel=stacklevel)


def legacy(where: str, given: tuple, order: tuple, /, **current):
    """The option values of a method whose options became keyword-only: ``given`` the extra positional
    arguments of a 0.3-style call (``*_positional`` in the signature), ``order`` their names in 0.3's
    order, ``current`` the keyword values (in the order they are returned). With positional options a
    ``DeprecationWarning`` names the keywords. The shim runs inside the method, so that the method's own
    warnings keep pointing at the caller's line.

    Raises:
        TypeError: more positional options than 0.3 had.
    """
    if not given:
        return tuple(current.values())
    if len(given) > len(order):
        raise TypeError(f"{where}() takes at most {len(order)} options by position (0.3's {', '.join(order)}; "
                        f"{len(given)} given): pass them by keyword")
    names = order[:len(given)]
    current.update(zip(names, given))
    deprecated(f"{where}() with {', '.join(names)} by position",
               f"{where.rsplit('.', 1)[-1]}(..., {', '.join(f'{n}=...' for n in names)})", stacklevel=4)
    return tuple(current.values())
