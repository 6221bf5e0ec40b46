"""The paper's unit wrenches of the 2UPR–2PRU limbs (paper Sections 3.1–3.2, Eq. 18).

Each limb matrix ``W_L`` holds three columns in the paper's order: the actuation
force, the constraint force, the constraint couple. Wrenches at o, base axes,
linear part first (:mod:`pmstiff.core.spatial.screws`).
"""

from __future__ import annotations

import numpy as np

from ...core.spatial.screws import couple_wrench, line_wrench
from .kinematics import Assembly


def analytic_wrenches(asm: Assembly) -> np.ndarray:
    """The paper's twelve unit wrenches, at o with base axes, shape ``(..., 4, 6, 3)``.

    UPR i: actuation force along B_iA_i through B_i; constraint force along u
    through B_i; constraint couple along n = y × u. PRU i: actuation force along
    B_iA_i through B_i; constraint force along y through A_i; couple along n.
    """
    p = asm.p[..., None, :]
    s = (asm.A - asm.B) / asm.link_length[..., None]
    u = np.broadcast_to(asm.R[..., None, :, 0], s.shape)                  # platform u axis
    y = np.broadcast_to(np.array([0.0, 1.0, 0.0]), s.shape)
    n = np.cross(y, u)                                                    # unit: u ⟂ y always
    actuation = line_wrench(s, asm.B, p)
    force_point = np.concatenate([asm.B[..., :2, :], asm.A[..., 2:, :]], -2)
    force_dir = np.concatenate([u[..., :2, :], y[..., 2:, :]], -2)
    constraint = line_wrench(force_dir, force_point, p)
    return np.stack([actuation, constraint, couple_wrench(n)], -1)
