"""0.4's calling convention, and the shims that keep 0.3's spellings working for one release.

The convention (STYLE.md): ``q`` first, then the load, then keyword-only options in one order
(``method``, ``on_invalid``, ``gravity``, ``elements``, ``at``). A call written for 0.3, with its options
by position, still runs and gets a ``DeprecationWarning`` that names the keyword spelling; 0.5 drops it.
"""

from __future__ import annotations

import functools
import inspect
import warnings

#: The release that drops the 0.3 spellings.
REMOVED_IN = "0.5"


def deprecated(old: str, new: str, stacklevel: int = 3) -> None:
    """One ``DeprecationWarning``: ``old`` is deprecated since 0.4, use ``new``."""
    warnings.warn(f"{old} is deprecated since pmstiff 0.4 and goes in {REMOVED_IN}: use {new}", DeprecationWarning,
                  stacklevel=stacklevel)


def keyword_options(*old_order: str):
    """Decorate a method whose options became keyword-only: ``old_order`` names the options in their 0.3
    positional order, after the parameters that stay positional. Extra positional arguments are taken
    as those options, with a deprecation warning naming the keywords."""

    def wrap(fn):
        params = inspect.signature(fn).parameters.values()
        n_pos = sum(p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in params)

        @functools.wraps(fn)
        def run(*args, **kwargs):
            if len(args) > n_pos:
                extra = args[n_pos:]
                if len(extra) > len(old_order):
                    raise TypeError(f"{fn.__qualname__}() takes at most {n_pos - 1 + len(old_order)} positional "
                                    f"arguments ({len(args) - 1} given)")
                names = old_order[:len(extra)]
                for name, value in zip(names, extra):
                    if name in kwargs:
                        raise TypeError(f"{fn.__qualname__}() got multiple values for argument {name!r}")
                    kwargs[name] = value
                deprecated(f"{fn.__qualname__}() with {', '.join(names)} by position",
                           f"{fn.__name__}(..., {', '.join(f'{n}=...' for n in names)})")
                args = args[:n_pos]
            return fn(*args, **kwargs)

        return run

    return wrap
