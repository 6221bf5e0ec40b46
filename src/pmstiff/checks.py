"""The input checks that the core's readers share."""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError, shown


def positive(value, where: str, allow_inf: bool = False) -> float:
    """A finite number > 0, or also +inf (a rigid part) if ``allow_inf``; strings that read as
    numbers are accepted, as PyYAML leaves '1e9'.

    Raises:
        InputError: naming ``where`` and the value.
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{where}: got {shown(value)!r}; expected a positive number in SI units") from None
    if isinstance(value, bool) or math.isnan(x) or x <= 0 or (math.isinf(x) and not allow_inf):
        kind = "a number > 0 (inf for rigid)" if allow_inf else "a finite positive number"
        raise InputError(f"{where}: got {shown(value)!r}; expected {kind} in SI units")
    return x


def positive_array(value, where: str) -> np.ndarray:
    """A number or an array of numbers, each finite and > 0, as a float array.

    Raises:
        InputError: naming ``where`` and the value.
    """
    try:
        a = np.asarray(value, float)
    except (TypeError, ValueError):
        raise InputError(f"{where}: got {shown(value)!r}; expected a number or an array of numbers") from None
    if not np.isfinite(a).all() or not (a > 0).all():
        raise InputError(f"{where}: got {shown(value)!r}; expected finite values > 0 in SI units")
    return a


def flag(value, where: str) -> bool:
    """A yes/no option: ``True`` or ``False`` (numpy's too), never a truthy stand-in such as ``"no"``,
    which Python would take for True.

    Raises:
        InputError: naming ``where`` and the value.
    """
    if not isinstance(value, (bool, np.bool_)):
        raise InputError(f"{where} = {value!r}: expected True or False")
    return bool(value)
