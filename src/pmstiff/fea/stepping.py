"""Load stepping of the nonlinear OpenSees models: a dead load raised in steps, the platform's
displacement and rotation read at each requested load factor.

The rotation is the best rigid rotation of a few platform points (Kabsch), not the nodal
rotation DOFs, which OpenSees accumulates additively.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import InputError


def body_rotation(x0, x1) -> np.ndarray:
    """Rotation vector (rad, (3,)) of the best rigid motion taking points x0 to x1 (Kabsch)."""
    a = np.asarray(x0, float) - np.mean(x0, 0)
    b = np.asarray(x1, float) - np.mean(x1, 0)
    u, _, vt = np.linalg.svd(b.T @ a)
    R = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
    return Rotation.from_matrix(R).as_rotvec()


def setup_static(ops, tol: float = 1e-10, iterations: int = 15) -> None:
    """Newton static analysis with a displacement-increment test (tolerance in m and rad)."""
    ops.system("UmfPack")
    ops.numberer("RCM")
    ops.constraints("Plain")
    ops.test("NormDispIncr", tol, iterations)
    ops.algorithm("Newton")
    ops.integrator("LoadControl", 0.1)
    ops.analysis("Static")


def step_to(ops, targets, max_step: float, on_step=None, min_step: float = 1e-6) -> float:
    """Load-control the pattern(s) through the load factors ``targets`` (ascending).

    The step starts at ``max_step``, is halved on a failed Newton solve and grows
    again (×1.5, up to ``max_step``) after easy ones; ``on_step`` (called with the
    factor reached) runs at each target. Returns the last converged load factor
    (below the last target when the step fell under ``min_step``).
    """
    lam, step = 0.0, max_step
    for target in targets:
        while lam < target - 1e-12:
            h = min(step, target - lam)
            ops.integrator("LoadControl", h)
            if ops.analyze(1) != 0:                  # OpenSees reverts to the last commit
                step = h / 2
                if step < min_step:
                    return lam
                continue
            lam += h
            if ops.testIter() <= 8:
                step = min(max_step, 1.5 * step)
        if on_step is not None:
            on_step(lam)
    return lam


def check_factors(factors) -> np.ndarray:
    """The load factors as a float array; positive and strictly increasing, else InputError."""
    f = np.asarray(factors, float).ravel()
    if f.size == 0 or not np.isfinite(f).all() or (f <= 0).any() or (np.diff(f) <= 0).any():
        raise InputError(f"load factors {factors!r}: expected positive, strictly increasing numbers")
    return f


def load_path(ops, frame, node: int, probes, w, factors, max_step: float, min_step: float,
              iterations: int = 15) -> dict:
    """Apply the dead load ``w`` at ``node`` in steps up to each factor and record the platform's
    displacement (its first probe point) and rotation vector (Kabsch over the probes).

    ``frame`` gives the nodes' reference positions (``xyz``) and current ones (``position``).

    Returns:
        ``{"factors": (n,), "D": (n, 6), "node": (n, 6), "reached": float, "converged": bool}``:
        the factors reached, the deformations there (m; rotation vector, rad; base axes), the
        loaded node's own displacement DOFs (m; its rotation DOFs, rad, which OpenSees adds up
        increment by increment: the rotation angle of a planar bending, past 2π too), the last
        converged load factor, and whether it is the last requested one.
    """
    x0 = np.array([frame.xyz[n] for n in probes])
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(node, *w)
    setup_static(ops, iterations=iterations)
    got, D, dofs = [], [], []

    def record(lam: float) -> None:
        x1 = np.array([frame.position(n) for n in probes])
        got.append(lam)
        D.append(np.concatenate([x1[0] - x0[0], body_rotation(x0, x1)]))
        dofs.append(ops.nodeDisp(node))

    reached = step_to(ops, factors, max_step, record, min_step)
    return {"factors": np.array(got), "D": np.array(D).reshape(-1, 6),
            "node": np.array(dofs, float).reshape(-1, 6), "reached": reached,
            "converged": bool(len(got) == len(factors))}


def threshold(factors, errors, level: float) -> float | None:
    """First load factor where ``errors`` reaches ``level`` (log–log interpolation);
    None when it never does."""
    f, e = np.asarray(factors, float), np.asarray(errors, float)
    above = np.nonzero(e >= level)[0]
    if above.size == 0:
        return None
    k = int(above[0])
    if k == 0:
        return float(f[0])
    t = (np.log(level) - np.log(e[k - 1])) / (np.log(e[k]) - np.log(e[k - 1]))
    return float(np.exp(np.log(f[k - 1]) + t * (np.log(f[k]) - np.log(f[k - 1]))))
