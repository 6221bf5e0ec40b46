"""What a model predicts for measurement records: the targets' displacements under the records' wrenches.

The linear model: a target r (platform frame) moves by δt + δθ × (R·r) (base axes) with D = (δt, δθ) = C_M·w
(:func:`observation` maps D to the measured numbers). The nonlinear model: the engine's equilibrium
(:meth:`pmstiff.Mechanism.equilibrium`) D = (t, θ), θ the log of the rotation, and a target moves by
t + (exp(θ) − I)·R·r.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..checks import flag
from ..core.loads.refine import check_elements
from ..core.spatial.screws import skew
from ..errors import ConvergenceError, InputError
from .records import Records

__all__ = ["observation", "predict", "equilibrium_prediction", "model_options"]


def observation(m, qs: np.ndarray, recs: Records) -> np.ndarray:
    """``(N, rows, 6)``: per record, what each measured number is of the platform deflection D (m, rad at o):
    a target r (platform frame) moves by δt + δθ × (R·r) (base axes), then the rotation rows if measured."""
    pid = m.platform_frame
    N, T = recs.targets.shape[:2]
    rows = 3 * T + (3 if recs.rotation is not None else 0)
    O = np.zeros((N, rows, 6))
    for i, q in enumerate(qs):
        R = m.placement(q, pid).rotation
        for t in range(T):
            O[i, 3 * t:3 * t + 3, :3] = np.eye(3)
            O[i, 3 * t:3 * t + 3, 3:] = -skew(R @ recs.targets[i, t])
        if recs.rotation is not None:
            O[i, 3 * T:, 3:] = np.eye(3)
    return O


def predict(m, recs: Records, *, nonlinear: bool = False, elements: int | None = None) -> np.ndarray:
    """``(N, T, 3)`` the targets' displacements (base axes, m) that ``m``'s linear model (``nonlinear``: its
    nonlinear equilibrium with ``elements`` springs per member, None refined,
    :func:`equilibrium_prediction`) predicts for the records' poses and
    wrenches; with ``(N, T·3 + 3)`` rows flattened when the records measure the rotation (then last).

    Raises:
        InputError: bad ``nonlinear`` or ``elements``. ConvergenceError, SingularPoseError: at a record.
    """
    if not isinstance(recs, Records):
        raise InputError(f"predict: recs = {type(recs).__name__}; expected Records (records(...) or read_records)")
    elements = model_options(nonlinear, elements)
    if nonlinear:
        y = equilibrium_prediction(m, recs, elements)[0]
    else:
        y = np.einsum("nrj,nj->nr", observation(m, recs.q, recs), m.deformation(recs.q, recs.wrench))
    T = recs.targets.shape[1]
    return y if recs.rotation is not None else y.reshape(len(recs), T, 3)


def equilibrium_prediction(m, recs: Records, elements=None) -> tuple[np.ndarray, np.ndarray]:
    """``(N, rows)`` what ``m``'s nonlinear model predicts for the records (targets' displacements, base axes,
    m, then the rotation vector, rad, when measured) and ``(N,)`` the springs per member each equilibrium used.

    A target r (platform frame) at the equilibrium D = (t, θ) (translation at o, log of the rotation) moves by
    t + (exp(θ) − I)·R·r. ``elements``: springs per member, one number or ``(N,)`` per record, pinned (no
    estimate of their error); None refines each record's (docs/loads.md 5).

    Raises:
        ConvergenceError: a record's load passes a limit point (named) or finds no equilibrium.
        SingularPoseError: as :meth:`pmstiff.Mechanism.equilibrium`.
    """
    N, T = recs.targets.shape[:2]
    rows = 3 * T + (3 if recs.rotation is not None else 0)
    y = np.empty((N, rows))
    used = np.zeros(N, int)
    pid = m.platform_frame
    if elements is not None:
        elements = np.broadcast_to(np.asarray(elements, int), (N,))
    for i, (q, w) in enumerate(zip(recs.q, recs.wrench)):
        if elements is None:
            eq = m.equilibrium(q, w)
        else:
            eq = m.equilibrium(q, w, elements=int(elements[i]), estimate=False)
        if eq.limit or eq.load_factor < 1.0:
            raise ConvergenceError(f"{m.name}: record {i}: {eq.message}; expected loads well below the machine's "
                                   "limit load for a nonlinear fit")
        R = m.placement(q, pid).rotation
        turn = Rotation.from_rotvec(eq.D[3:]).as_matrix() - np.eye(3)
        y[i, :3 * T] = (eq.D[:3] + (turn @ R @ recs.targets[i].T).T).ravel()
        if recs.rotation is not None:
            y[i, 3 * T:] = eq.D[3:]
        used[i] = eq.elements
    return y, used


def model_options(nonlinear, elements) -> int | None:
    """The checked ``elements`` of the nonlinear model (None: refined); InputError on bad options."""
    flag(nonlinear, "nonlinear")
    if elements is not None and not nonlinear:
        raise InputError(f"elements = {elements!r} with the linear model: springs per member are the nonlinear "
                         "model's (nonlinear=True); expected None")
    return check_elements(elements)
