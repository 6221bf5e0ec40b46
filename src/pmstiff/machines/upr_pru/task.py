"""The one mapping between the paper's pose (z, β, γ) and the described mechanism's task coordinates.

The 2UPR–2PRU's sidecar names its task coordinates ``[z, ry, rx]`` with ``rotation_order: yxz``
(R = Ry(β)·Rx(γ), paper Eq. 1): ``z`` is the height of o, ``ry`` = β, ``rx`` = γ. Every caller that
assembles the generic :class:`~pmstiff.Mechanism` at a paper pose goes through :func:`task_of`, and back
through :func:`pose_of`. Batch first: arrays broadcast; one pose gives floats.
"""

from __future__ import annotations

import numpy as np

from .._legs import task_arrays
from .kinematics import check_pose_arrays

#: The task coordinates of the sidecar, in its order (m, rad, rad).
TASK = ("z", "ry", "rx")


def task_of(z, beta, gamma) -> dict:
    """``{"z": z, "ry": beta, "rx": gamma}`` for ``Mechanism.assemble(task=...)``.

    Args:
        z: height of o (m); beta: rotation about y (rad); gamma: about the moved x (rad). Arrays
            broadcast together.

    Returns:
        floats for one pose, else arrays of the broadcast shape (m, rad, rad).

    Raises:
        InputError: as :func:`pmstiff.machines.upr_pru.kinematics.check_pose_arrays` (not real numbers,
            not broadcastable, not finite, z outside (0, 1000] m, |β| or |γ| >= 90°).
    """
    z, beta, gamma = check_pose_arrays(z, beta, gamma)
    if z.ndim == 0:
        return {"z": float(z), "ry": float(beta), "rx": float(gamma)}
    return {"z": z, "ry": beta, "rx": gamma}


def pose_of(task) -> tuple:
    """(z, beta, gamma) of a task mapping ``{"z", "ry", "rx"}``: the inverse of :func:`task_of`.

    Returns:
        (z, beta, gamma) in m, rad, rad: floats for one pose, broadcast arrays for a batch.

    Raises:
        InputError: a coordinate is missing, unknown, not a number or not finite.
    """
    z, ry, rx = task_arrays(task, TASK)
    if z.ndim == 0:
        return float(z), float(ry), float(rx)
    return np.array(z), np.array(ry), np.array(rx)


__all__ = ["TASK", "task_of", "pose_of"]
