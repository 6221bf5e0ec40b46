"""The machine under load, for :class:`pmstiff.Mechanism`: self-weight, nonlinear equilibrium, K_T.

The entry points of docs/loads.md; the work is in :mod:`pmstiff.core.nonlinear` (the augmented
tree's statics) and :mod:`pmstiff.core.selfweight` (payload and members' own weight).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError, SingularPoseError
from .nonlinear import Statics
from .screws import check_wrench
from .selfweight import weighted_solution


def _poses(mech, q):
    qs = np.asarray(mech.check_q(q, batch=True), float)
    return qs.reshape(-1, mech.model.nq), qs.ndim == 1


def solve(mech, q, wrench, gravity):
    """:meth:`pmstiff.Mechanism.solve` with weight: one :class:`Solution` per pose (a list for a batch)."""
    qs, single = _poses(mech, q)
    w = np.broadcast_to(check_wrench(wrench), (len(qs), 6))
    out = [weighted_solution(Statics(mech, qi, gravity), wi) for qi, wi in zip(qs, w)]
    return out[0] if single else out


def deformation(mech, q, wrench, gravity, on_invalid: str, method: str) -> np.ndarray:
    """:meth:`pmstiff.Mechanism.deformation` with weight (the energy method on the augmented tree)."""
    if method not in ("auto", "energy"):
        raise InputError(f"method = {method!r} with gravity: the weight of the links and members needs the "
                         "energy method; expected method='auto' or 'energy'")
    if on_invalid not in ("raise", "nan"):
        raise InputError(f"on_invalid = {on_invalid!r}: expected 'raise' or 'nan'")
    qs, single = _poses(mech, q)
    w = np.broadcast_to(check_wrench(wrench), (len(qs), 6))
    D = np.full((len(qs), 6), np.nan)
    for i, (qi, wi) in enumerate(zip(qs, w)):
        try:
            D[i] = Statics(mech, qi, gravity).linear_deformation(wi)
        except SingularPoseError:
            if on_invalid == "raise":
                raise
    return D[0] if single else D


def equilibrium(mech, q, wrench, gravity, steps: int, elements: int):
    """:meth:`pmstiff.Mechanism.equilibrium`."""
    return Statics(mech, mech.check_q(q), gravity, elements).equilibrium(wrench, steps)


def tangent_stiffness(mech, q, wrench, gravity, elements: int) -> np.ndarray:
    """:meth:`pmstiff.Mechanism.tangent_stiffness`."""
    return Statics(mech, mech.check_q(q), gravity, elements).tangent_stiffness(wrench)
