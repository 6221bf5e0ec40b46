"""The machine under load, for :class:`pmstiff.Mechanism`: self-weight, nonlinear equilibrium, K_T.

The entry points of docs/loads.md; the work is in :mod:`pmstiff.core.loads.nonlinear` (the augmented
tree's statics) and :mod:`pmstiff.core.loads.selfweight` (payload and members' own weight).
"""

from __future__ import annotations

import warnings

import numpy as np

from ...checks import flag
from ...errors import InputError, PmStiffWarning, SingularPoseError
from ..kinematics import tool
from ..spatial.screws import check_gravity, check_wrench, shift_twist, shift_wrench, wrench_rows
from ..stiffness.cartesian import Solution
from .nonlinear import Statics, check_steps
from .refine import refined
from .selfweight import weighted_solution


def _statics(mech, q, gravity, elements: int = 1, warn: bool = True, stacklevel: int = 4, at: str = "o") -> Statics:
    """:class:`Statics` of ``mech`` at ``q``; with ``warn``, a PmStiffWarning when gravity is on and
    nothing that moves has mass (the weight adds nothing: usually masses missing from the description)."""
    st = Statics(mech, q, gravity, elements, at)
    if warn and st.gravity.any():
        model = st.model
        moving = sum(float(model.inertias[j].mass) for j in range(1, model.njoints))
        if not moving > 0:
            warnings.warn(f"{mech.name}: gravity {st.gravity.tolist()} m/s² on a machine with no moving mass (no "
                          "URDF <inertial> on a moving link, no member density, no payload: docs/format.md 3.7); "
                          "the weight adds nothing to the result", PmStiffWarning, stacklevel=stacklevel)
    return st


def _poses(mech, q, on_invalid: str = "raise"):
    qs = mech.check_q(q, batch=True, assembled=True, on_invalid=on_invalid)
    return qs.reshape(-1, mech.model.nq), qs.ndim == 1


def _stacked(solutions) -> Solution:
    """One batched :class:`Solution` of per-pose ones: every field gains the leading N."""
    first = solutions[0]

    def rows(get):
        return np.stack([np.asarray(get(s), float) for s in solutions])

    def per_key(name):
        return {k: rows(lambda s: getattr(s, name)[k]) for k in getattr(first, name)}

    return Solution(rows(lambda s: s.D), rows(lambda s: s.dq), per_key("member_twists"), per_key("member_wrenches"),
                    per_key("joint_twists"), per_key("joint_wrenches"), per_key("actuator_forces"),
                    rows(lambda s: s.energy))


def solve(mech, q, wrench, gravity):
    """:meth:`pmstiff.Mechanism.solve` with weight: a :class:`Solution`, batched as without weight (one pose:
    its fields without the leading N; a batch: every field with it)."""
    qs, single = _poses(mech, q)
    w = wrench_rows(wrench, len(qs))
    g = check_gravity(gravity, stacklevel=4)
    out = []
    for i, (qi, wi) in enumerate(zip(qs, w)):         # a loop, not a comprehension: the warning's frame
        out.append(weighted_solution(_statics(mech, qi, g, warn=i == 0), wi))
    return out[0] if single else _stacked(out)


def deformation(mech, q, wrench, gravity, on_invalid: str, method: str) -> np.ndarray:
    """:meth:`pmstiff.Mechanism.deformation` with weight (the energy method on the augmented tree)."""
    if method not in ("auto", "energy"):
        raise InputError(f"method = {method!r} with gravity: the weight of the links and members needs the "
                         "energy method; expected method='auto' or 'energy'")
    qs, single = _poses(mech, q, on_invalid)
    w = wrench_rows(wrench, len(qs))
    g = check_gravity(gravity, stacklevel=4)
    D = np.full((len(qs), 6), np.nan)
    for i, (qi, wi) in enumerate(zip(qs, w)):
        if not np.isfinite(qi).all():                  # not a configuration (on_invalid="nan")
            continue
        try:
            D[i] = _statics(mech, qi, g, warn=i == 0).linear_deformation(wi)
        except SingularPoseError:
            if on_invalid == "raise":
                raise
    return D[0] if single else D



def deformation_at_tool(mech, q, wrench, on_invalid: str, method: str, gravity) -> np.ndarray:
    """:meth:`pmstiff.Mechanism.deformation` with ``at="tool"``: the wrench at the tool in, its twist out."""
    q = tool.checked(mech.linkage, q, on_invalid)
    w = wrench_rows(wrench, 1 if q.ndim == 1 else len(q))          # the counts checked before carrying
    r = tool.pose(mech.linkage, q)[2]
    r_safe = np.where(np.isfinite(r), r, 0.0)                        # NaN rows (on_invalid="nan") stay NaN below
    w_o = shift_wrench(w, -r_safe)
    D = mech.deformation(q, w_o[0] if q.ndim == 1 else w_o, method=method, on_invalid=on_invalid, gravity=gravity)
    return shift_twist(D, r[0] if q.ndim == 1 else r)

def _checked(mech, q, wrench, gravity, steps: int | None = None, stacklevel: int = 5):
    """The inputs of :func:`equilibrium` and :func:`tangent_stiffness`, checked before any work."""
    q = mech.check_q(q, assembled=True)
    check_wrench(wrench)
    if steps is not None:
        check_steps(steps)
    return q, check_gravity(gravity, stacklevel=stacklevel)


def equilibrium(mech, q, wrench, gravity, steps: int, elements: int | None, estimate: bool = True,
                stacklevel: int = 4, at: str = "o", start=None):
    """:meth:`pmstiff.Mechanism.equilibrium`: the springs per member refined or checked (:mod:`.refine`).

    ``start``: an :class:`Equilibrium` of a nearby problem (the previous point of a path, the same point at a
    corrected command; the same ``at``) whose solution each discretisation with as many coordinates tries first
    (:meth:`Statics.equilibrium`); the answer is the same equilibrium to Newton's tolerance, in fewer iterations.
    """
    estimate = flag(estimate, "estimate")
    tool.check_at(at)
    q, g = _checked(mech, q, wrench, gravity, steps, stacklevel + 1)
    joints = sum(int(np.isfinite(np.diag(K)).sum()) for K in mech.joint_stiffness.values())
    built = []                                    # the no-mass warning once, on the first discretisation
    state = None if start is None or start.at != at else start.state

    def solve(n):
        built.append(n)
        st = _statics(mech, q, g, n, warn=len(built) == 1, stacklevel=stacklevel + 2, at=at)
        return st.equilibrium(wrench, steps, start=state)

    return refined(solve, elements, mech.name,
                   bool(mech.members), mech.length_scale, estimate, stacklevel,
                   size=lambda n: mech.model.nv + 6 * n * len(mech.members) + joints)


def tangent_stiffness(mech, q, wrench, gravity, elements: int | None, estimate: bool = True,
                      at: str = "o") -> np.ndarray:
    """:meth:`pmstiff.Mechanism.tangent_stiffness`."""
    eq = equilibrium(mech, q, wrench, gravity, 10, elements, estimate, stacklevel=5, at=at)
    if eq.limit:
        raise SingularPoseError(f"{mech.name}: {eq.message}; no equilibrium under the full load")
    return eq.K_T
