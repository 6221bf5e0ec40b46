"""The machine under load, for :class:`pmstiff.Mechanism`: self-weight, nonlinear equilibrium, K_T.

The entry points of docs/loads.md; the work is in :mod:`pmstiff.core.nonlinear` (the augmented
tree's statics) and :mod:`pmstiff.core.selfweight` (payload and members' own weight).
"""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import InputError, PmStiffWarning, SingularPoseError
from .nonlinear import Statics
from .screws import check_wrench
from .selfweight import weighted_solution


def _statics(mech, q, gravity, elements: int = 1, warn: bool = True) -> Statics:
    """:class:`Statics` of ``mech`` at ``q``; with ``warn``, a PmStiffWarning when gravity is on and
    nothing that moves has mass (the weight adds nothing: usually masses missing from the description)."""
    st = Statics(mech, q, gravity, elements)
    if warn and st.gravity.any():
        model = st.model
        moving = sum(float(model.inertias[j].mass) for j in range(1, model.njoints))
        if not moving > 0:
            warnings.warn(f"{mech.name}: gravity {st.gravity.tolist()} m/s² on a machine with no moving mass (no "
                          "URDF <inertial> on a moving link, no member density, no payload: docs/format.md 3.7); "
                          "the weight adds nothing to the result", PmStiffWarning, stacklevel=4)
    return st


def _poses(mech, q):
    qs = np.asarray(mech.check_q(q, batch=True), float)
    return qs.reshape(-1, mech.model.nq), qs.ndim == 1


def solve(mech, q, wrench, gravity):
    """:meth:`pmstiff.Mechanism.solve` with weight: one :class:`Solution` per pose (a list for a batch)."""
    qs, single = _poses(mech, q)
    w = np.broadcast_to(check_wrench(wrench), (len(qs), 6))
    out = []
    for i, (qi, wi) in enumerate(zip(qs, w)):         # a loop, not a comprehension: the warning's frame
        out.append(weighted_solution(_statics(mech, qi, gravity, warn=i == 0), wi))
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
            D[i] = _statics(mech, qi, gravity, warn=i == 0).linear_deformation(wi)
        except SingularPoseError:
            if on_invalid == "raise":
                raise
    return D[0] if single else D


def equilibrium(mech, q, wrench, gravity, steps: int, elements: int):
    """:meth:`pmstiff.Mechanism.equilibrium`."""
    return _statics(mech, mech.check_q(q), gravity, elements).equilibrium(wrench, steps)


def tangent_stiffness(mech, q, wrench, gravity, elements: int) -> np.ndarray:
    """:meth:`pmstiff.Mechanism.tangent_stiffness`."""
    return _statics(mech, mech.check_q(q), gravity, elements).tangent_stiffness(wrench)
