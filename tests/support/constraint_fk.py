"""The 2UPR–2PRU's forward kinematics on its own Pinocchio constraint models: the independent second
computation the engine's (``Manipulator.forward_kinematics``, which is ``Mechanism.assemble``) is held to.

The three 6D closures of the sidecar as ``pin.RigidConstraintModel`` (LOCAL frames), their stacked
``log6(c1Mc2)`` residual and its derivative, and damped Gauss–Newton (Levenberg–Marquardt) on the 12
passive joints with an SVD pseudo-inverse (the 18 closure equations are rank-deficient by design),
from the closed-form home configuration. None of it goes through :mod:`pmstiff.core`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pmstiff.errors import ConvergenceError
from pmstiff.machines.upr_pru.kinematics import angles_from_rotation

FK_TOL = 1e-12          # closure residual (m | rad) accepted
FK_POLISH = 1e-15       # keep iterating below FK_TOL while steps still help, up to this
FK_MAX_ITER = 60
SVD_RTOL = 1e-10        # singular values below rtol·s_max are dropped (rank-deficient closures)


def closure_error(manip, q: np.ndarray, data=None) -> tuple[np.ndarray, np.ndarray]:
    """Stacked log6(c1Mc2) of the closures ``(18,)`` and its derivative ``(18, nv)``."""
    model = manip.model
    data = model.createData() if data is None else data
    cms = manip.constraint_models
    pin.computeJointJacobians(model, data, q)              # also runs forwardKinematics
    err, jac = np.empty(6 * len(cms)), np.empty((6 * len(cms), model.nv))
    for k, cm in enumerate(cms):
        cd = cm.createData()
        cm.calc(model, data, cd)                           # SPEC: else the Jacobian is stale
        M = cd.c1Mc2
        err[6 * k:6 * k + 6] = pin.log6(M).vector
        # Jc·v is the velocity of c1 relative to c2, in c1; hence
        # d log6(c1Mc2)/dq = -Jlog6(M)·Ad(M⁻¹)·Jc (checked against differences).
        Jc = pin.getConstraintJacobian(model, data, cm, cd)
        jac[6 * k:6 * k + 6] = -pin.Jlog6(M) @ M.inverse().action @ Jc
    return err, jac


def forward_kinematics(manip, values) -> np.ndarray:
    """``(3,)`` (z, β, γ) (m, rad, rad) of the ``(4,)`` actuator values (m), by closing the loops.

    Raises:
        ConvergenceError: the loops do not close to 1e-12.
    """
    model = manip.model
    data = model.createData()
    values = np.asarray(values, float)
    # Every joint has one coordinate, so idx_q = idx_v and one index serves q and v.
    passive = np.setdiff1d(np.arange(model.nv), manip.actuation)
    q = manip.configuration(float(np.mean(manip.design.z_range)), 0.0, 0.0)
    q[manip.actuation] = values
    err, jac = closure_error(manip, q, data)
    norm, lam = np.linalg.norm(err), 1e-9
    for _ in range(FK_MAX_ITER):
        if norm < FK_POLISH:
            break
        U, s, Vt = np.linalg.svd(jac[:, passive], full_matrices=False)
        keep = s > SVD_RTOL * s[0]
        s, U, Vt = s[keep], U[:, keep], Vt[keep]
        step = -Vt.T @ ((s / (s**2 + lam)) * (U.T @ err))
        trial = q.copy()
        trial[passive] += step
        trial_err, trial_jac = closure_error(manip, trial, data)
        trial_norm = np.linalg.norm(trial_err)
        if trial_norm < norm:                              # accept; trust Gauss–Newton more
            q, err, jac, norm = trial, trial_err, trial_jac, trial_norm
            lam = max(lam * 0.1, 1e-15)
        elif norm < FK_TOL:                                # converged; polishing stalled
            break
        else:                                              # reject; damp (Levenberg–Marquardt)
            lam *= 100.0
            if lam > 1e6:
                break
    if not norm < FK_TOL:
        raise ConvergenceError(f"constraint-model forward kinematics of q = {values.tolist()!r} m: closure "
                               f"residual {norm:.3g} (m | rad) > {FK_TOL:g}")
    pin.forwardKinematics(model, data, q)
    M = pin.updateFramePlacement(model, data, model.getFrameId(manip.platform_frame))
    beta, gamma = angles_from_rotation(M.rotation)
    return np.array([M.translation[2], beta, gamma])
