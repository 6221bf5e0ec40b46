"""What a fit that runs away looks like, for :func:`pmstiff.identification.fit.solve`.

A fit diverges when the records ask for what no positive value gives: displacements in mm (1000× the
described machine's) send stiffnesses towards 0, and displacements of the wrong sign, or smaller than the
rest of the machine alone allows, send one towards infinity. Towards 0, K_M turns singular and the
sensitivities say so (:class:`~pmstiff.errors.SingularPoseError`); towards infinity nothing breaks,
the cost just keeps falling, so the estimate ends wherever the solver stops (1e13× the start, or inf).

That end is told from a spring that is truly stiffer than the records can tell by the compliance the
records ask for: linearise the prediction in the parameter's compliance share c = v₀/v about the estimate
(c → 0 is v → ∞), refit c with the determined parameters, and compare the best c with its standard error.
A spring out of the records' sight gives c within a few standard errors of 0; a runaway asks for a clearly
negative compliance (−775 ± 0.2 for the wrong-sign records of the tests), which no stiffness has.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConvergenceError

__all__ = ["diverged", "check_far", "measured_scale", "NEGATIVE_Z", "CLAMP", "SLIP"]

NEGATIVE_Z = 5.0          # best compliance share this many standard errors below 0: the records ask for c < 0
CLAMP = 1.0e12            # the linearisation of a parameter fitted past this many times its start is taken here
SLIP = 30.0               # measurements this many times the prediction: a unit slip (mm for m) is the first guess


def measured_scale(prob, y_meas: np.ndarray) -> float:
    """The least-squares scale of the measured displacements over the described machine's (1000: mm for m)."""
    y0 = prob.predict(prob.start, False)[0][:, prob.translation]
    return float(np.sum(y0 * y_meas[:, prob.translation]) / max(np.sum(y0 * y0), 1e-300))


def diverged(prob, y_meas: np.ndarray, cause: str) -> ConvergenceError:
    """The ConvergenceError of a fit that ``cause`` (``"it sent ..."``), with the measurements against
    what the described machine predicts: the least-squares scale (a unit slip shows as 1000, a reversed
    difference as −1) and the RMS.

    Args:
        prob: the :class:`~pmstiff.identification.fit.Problem`; ``y_meas`` ``(N, rows)`` m, rad.
    """
    scale = measured_scale(prob, y_meas)
    tr = y_meas[:, prob.translation]
    if scale < 0:
        hint = "measurements of the wrong sign? loaded minus unloaded expected, or a model that cannot explain them"
    elif scale > SLIP:
        hint = ("measurements in mm, or loads in kN? SI units (m, N) expected, or a model that cannot explain the "
                "data")
    elif scale < 1.0 / SLIP:
        hint = "loads in mN, or measurements in km? SI units (m, N) expected, or poses far from where they were taken"
    else:
        hint = ("poses other than where the records were taken (degrees for radians, mm for m?), or a model "
                "that cannot explain the data (values it does not fit far from the machine's, a compliance it "
                "leaves out)")
    return ConvergenceError(f"the fit diverged: {cause}; the measured displacements are {scale:.3g}× what the "
                            f"described machine predicts (RMS {np.sqrt(np.mean(tr ** 2)):.3g} m): {hint}")


def check_far(prob, y_meas: np.ndarray, logv: np.ndarray, far, determined, scale: float | None) -> None:
    """Raise for parameters that went far stiffer than described (indices ``far``) because the records ask
    for a negative compliance (the module docstring), or whose estimate is not a finite positive number.

    Args:
        logv: ``(L,)`` the fit's log-values; ``determined``: ``(L,)`` which are determined.
        scale: the noise scale of the weighted residual (1 with a stated noise), None to estimate it from
            the refit's residual.

    Raises:
        ConvergenceError: naming the parameter, the compliance the records ask for and its standard error.
    """
    labels = [p.label for p in prob.params]
    with np.errstate(over="ignore"):
        est = np.exp(logv)
    bad = [k for k in range(len(est)) if not (np.isfinite(est[k]) and est[k] > 0)]
    if bad:
        where = "infinity" if np.isinf(est[bad[0]]) or np.isnan(est[bad[0]]) else "0"
        raise diverged(prob, y_meas, f"it sent {', '.join(labels[k] for k in bad)} to {where}")
    far = list(far)
    if not far:
        return
    at = logv.copy()
    at[far] = np.minimum(at[far], prob.start[far] + np.log(CLAMP))
    c = np.exp(prob.start[far] - at[far])                       # compliance shares v₀/v, ≪ 1
    y, J = prob.predict(at)
    sig = prob.sigma[None, :]
    r = ((y_meas - y) / sig).ravel()
    J = (J / sig[..., None]).reshape(len(r), -1)
    keep = [k for k in np.flatnonzero(determined) if k not in far]
    A = np.column_stack([-J[:, far] / c, J[:, keep]])           # ∂y/∂c = −∂y/∂log v / c
    delta = np.linalg.lstsq(A, r, rcond=None)[0]
    if scale is None:
        scale = float(np.sqrt(np.sum((r - A @ delta) ** 2) / max(len(r) - A.shape[1], 1)))
    cov = np.linalg.pinv(A.T @ A) * scale ** 2
    best = c + delta[:len(far)]
    se = np.sqrt(np.clip(np.diag(cov)[:len(far)], 0, None))
    for k, b, s in zip(far, best, se):
        if b < -NEGATIVE_Z * s:
            raise diverged(prob, y_meas, f"it sent {labels[k]} to {est[k] / prob.params[k].start:.3g}× its "
                           f"described value and the records ask for more: a compliance of {b:.3g} ± {s:.2g} "
                           "times the described one fits them, and no stiffness is that stiff")
