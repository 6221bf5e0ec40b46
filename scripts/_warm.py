"""Compile pmstiff's numba kernels into the cache beside the sources, split in two groups that run in two
processes at once (``scripts/test`` and ``scripts/demo`` start both before their job): a fresh clone then
compiles each kernel once, on every core, instead of once in every test worker or in one process. With the
cache current each group only loads it (a few seconds of imports).

    python scripts/_warm.py assembly | stiffness
"""

from __future__ import annotations

import sys
import warnings

import numpy as np


def _grid(m, n: int = 8) -> dict:
    home = m.task_values(m.home)
    a, b = list(home)[:2]
    span = lambda c: 0.02 * m.length_scale if c in ("x", "y", "z") else 0.1
    A, B = np.meshgrid(home[a] + span(a) * np.linspace(-1, 1, n), home[b] + span(b) * np.linspace(-1, 1, n))
    return {c: (A.ravel() if c == a else B.ravel() if c == b else np.full(n * n, v)) for c, v in home.items()}


W = np.array([0.0, 0.0, -100.0, 0.0, 1.0, 0.0])


def assembly() -> None:
    """The batched assembly's Newton (compiled and the numpy reference's steps), the continuation's
    helpers and extrapolation, the closure Jacobians of a batch and the paper machine's pose kernels (the groups take
    about as long)."""
    from pmstiff import Design, gallery
    from pmstiff.core.kinematics import compiled_closure, compiled_newton, motions
    from pmstiff.machines.upr_pru import batch

    m = gallery.build("6-ups")
    Q = m.assemble(task=_grid(m))                              # 64 poses: compiled
    motions.jacobians(m.linkage, Q, m.frame_id(m.platform_frame))
    compiled_newton.secant(m.linkage.compiled_kinematics, Q, Q[:, None], -np.ones((len(Q), 1)))   # spherical joints' starts
    compiled_closure.numpy_reference(m).assemble(task=_grid(m, 3))
    batch.kappa(Design(), np.full(64, 0.7), np.linspace(-0.3, 0.3, 64), np.zeros(64), W, with_deformation=True)


def stiffness() -> None:
    """K_M of a batch (screw view and energy method, with the closure check), from configurations assembled
    on the numpy path (a small batch: nothing compiled there), and the paper machine's grid kernels."""
    from pmstiff import Design, gallery
    from pmstiff.core.kinematics import compiled_closure
    from pmstiff.machines.upr_pru import batch

    compiled_closure._TOLD.append(True)            # the other group says that numba compiles: once is enough
    for name in ("6-ups", "delta"):
        m = gallery.build(name)
        Q = np.tile(m.assemble(task=_grid(m, 3)), (8, 1))        # 72 poses: compiled
        m.stiffness(Q, method="energy" if name == "delta" else "auto")
    batch.kappa_grid(Design(), np.linspace(0.6, 0.8, 4), np.linspace(-0.3, 0.3, 8), np.linspace(-0.3, 0.3, 8), W)


if __name__ == "__main__":
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        {"assembly": assembly, "stiffness": stiffness}[sys.argv[1]]()
