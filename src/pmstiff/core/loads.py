"""The machine under load, for :class:`pmstiff.Mechanism`: self-weight, nonlinear equilibrium, K_T.

The entry points of docs/loads.md; the work is in :mod:`pmstiff.core.nonlinear` (the augmented
tree's statics) and :mod:`pmstiff.core.selfweight` (payload and members' own weight).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError, SingularPoseError
from .nonlinear import Statics
from .refine import refined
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


def equilibrium(mech, q, wrench, gravity, steps: int, elements: int | None, estimate: bool = True,
                stacklevel: int = 5):
    """:meth:`pmstiff.Mechanism.equilibrium`: the springs per member refined or checked (:mod:`.refine`)."""
    q = mech.check_q(q)
    if wrench is not None:
        check_wrench(wrench)
    if not isinstance(steps, (int, np.integer)) or isinstance(steps, bool) or steps < 1:
        raise InputError(f"steps = {steps!r}: expected a positive whole number of load steps")
    joints = sum(int(np.isfinite(np.diag(K)).sum()) for K in mech.joint_compliances.values())
    return refined(lambda n: Statics(mech, q, gravity, n).equilibrium(wrench, steps), elements, mech.name,
                   bool(mech.members), mech.length_scale, estimate, stacklevel,
                   size=lambda n: mech.model.nv + 6 * n * len(mech.members) + joints)


def tangent_stiffness(mech, q, wrench, gravity, elements: int | None, estimate: bool = True) -> np.ndarray:
    """:meth:`pmstiff.Mechanism.tangent_stiffness`."""
    eq = equilibrium(mech, q, wrench, gravity, 10, elements, estimate, stacklevel=6)
    if eq.limit:
        raise SingularPoseError(f"{mech.name}: {eq.message}; no equilibrium under the full load")
    return eq.K_T
