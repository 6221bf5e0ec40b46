"""The nonlinear model of ``identify(..., nonlinear=True)``: each record's targets at the engine's geometrically
nonlinear equilibrium (:meth:`pmstiff.Mechanism.equilibrium`), fitted by defect correction.

Round k holds the offset δ_k = y_NL(v_k) − y_lin(v_k) of the nonlinear prediction from the linear one at the
estimate v_k (round 0: the described values) and fits y_lin(v) + δ_k with the linear model's exact
derivatives, batched and cheap; the next round takes the offset at the new estimate. The offset changes little
with v, so the rounds settle fast (each moves the estimate by a few % of the previous move on the 3-RPS of
tests/fe). At the fixed point the residual is the nonlinear model's, y − y_NL(v), and the normal equations are
J_linᵀ·W·r = 0: the linear Jacobian stands in for the nonlinear one. They differ by about the share of the
nonlinearity ε (the offset over the deflection), so this estimate and the nonlinear least-squares one differ by
about ε·σ (r is noise at the fixed point), and with noiseless data of the model itself both are the true values.
The standard errors are the linear Jacobian's at the estimate (off by the same share ε). The springs per member are refined once, at the described values, and kept (as
:meth:`pmstiff.Mechanism.compensate` does), or pinned by the caller (``elements``).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from ..errors import PmStiffWarning
from .parameters import fitted_yaml
from .prediction import equilibrium_prediction
from .records import Records

__all__ = ["refit", "ROUND_TOL", "MAX_ROUNDS"]

ROUND_TOL = 0.1      # a round that moves no determined parameter by more than this share of its σ is the last
MAX_ROUNDS = 8


def refit(m, prob, recs: Records, y_meas: np.ndarray, noise: float | None, solve, elements: int | None = None):
    """:func:`pmstiff.identify` with ``nonlinear=True``: rounds of ``solve(m, prob, y_meas, noise)`` with the
    offset of the nonlinear prediction from the linear one held in ``prob.offset`` (module docstring);
    ``elements`` springs per member, or None: refined at the described values, then kept.

    Returns:
        the :class:`~pmstiff.identification.fit.Identification` of the last round, with ``model`` "nonlinear",
        ``rounds``, and ``prediction_start`` the nonlinear model at the described values.

    Warns:
        PmStiffWarning: the rounds did not settle in :data:`MAX_ROUNDS` (the last move is named).

    Raises:
        ConvergenceError, SingularPoseError: as :func:`equilibrium_prediction`, at the start or an estimate.
    """
    from ..core.mechanism import Mechanism  # deferred: pinocchio
    v = np.exp(prob.start)
    mech, y_start = m, None
    for k in range(MAX_ROUNDS):
        y_nl, used = equilibrium_prediction(mech, recs, elements)
        if y_start is None:
            elements, y_start = used, y_nl
        prob.offset = 0.0
        prob.offset = y_nl - prob.predict(np.log(v), False)[0]
        res = solve(m, prob, y_meas, noise)
        with np.errstate(invalid="ignore", divide="ignore"):
            moved = np.abs(np.log(res.estimate / v)) / (res.std_error / res.estimate)
        moved = float(np.max(moved[res.determined], initial=0.0))
        v = res.estimate
        if moved <= ROUND_TOL:
            break
        mech = Mechanism.from_texts(m.description.urdf_text, fitted_yaml(m, prob.params, v),
                                    source=f"{m.description.source} (round {k + 1})")
    else:
        warnings.warn(f"{m.name}: the nonlinear fit did not settle in {MAX_ROUNDS} rounds: the last one moved an "
                      f"estimate by {moved:.3g} of its standard error (expected under {ROUND_TOL}); loads near the "
                      "machine's limit load?", PmStiffWarning, stacklevel=3)
    return dataclasses.replace(res, prediction_start=y_start, model="nonlinear", rounds=k + 1)
