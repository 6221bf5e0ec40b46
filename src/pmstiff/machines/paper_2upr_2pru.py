"""The paper's 2UPR–2PRU, as a gallery machine: the existing generator
:mod:`pmstiff.machines.upr_pru.urdf` (its :class:`~pmstiff.machines.upr_pru.design.Design`), with the
task coordinates and the home configuration added to its sidecar; 3 DoF (z, β about y, γ about the
moved x: R = Ry(β)·Rx(γ), paper Eq. 1).

Parameters are the fields of ``Design`` (paper Table 1 by default); the home pose is the middle of
``z_range`` with β = γ = 0, its joint values from the closed-form assembly (paper Eqs. 1–4).
"""

from __future__ import annotations

import numpy as np

from ._description import yaml_number
from .upr_pru import kinematics, urdf
from .upr_pru.design import Design
from .upr_pru.task import TASK, pose_of, task_of

NAME = "2upr-2pru"
ACTUATORS = ("upr1_p", "upr2_p", "pru3_p", "pru4_p")
Params = Design


def home_task(params: Design = Design()) -> dict[str, float]:
    """Task coordinates of the home pose: z in the middle of ``z_range``, β = γ = 0 (m, rad)."""
    return task_of(0.5 * (params.z_range[0] + params.z_range[1]), 0.0, 0.0)


def inverse_kinematics(params: Design, pose) -> np.ndarray:
    """Actuator values (m), ``(..., 4)`` in ``name_mot`` order, for task z (m), ry = β, rx = γ (rad):
    paper Eq. 4 (UPR strokes, PRU slider heights).

    Raises:
        InputError: a coordinate is missing, unknown or not finite.
        UnreachablePoseError: a PRU link is too short (names the limb).
    """
    z, beta, gamma = pose_of(pose)
    return kinematics.inverse_displacement(params, z, beta, gamma)


def generate(params: Design = Design()) -> tuple[str, str]:
    """URDF and YAML sidecar texts (deterministic): the upr_pru generator's, plus ``home`` (and ``task``
    when that generator does not write it)."""
    urdf_text, closures = urdf.generate(params)
    home = home_task(params)
    joints = kinematics.assemble(params, *pose_of(home)).joints
    values = {f"{limb}_{joint}": float(joints[k, j]) + 0.0
              for k, limb in enumerate(kinematics.LIMBS) for j, joint in enumerate(kinematics.JOINTS[limb])}
    lines = [] if any(line.startswith("task:") for line in closures.splitlines()) else \
        ["task: {coordinates: [z, ry, rx], rotation_order: yxz}"]            # paper Eq. 1
    lines += ["home: {" + ", ".join(f"{name}: {yaml_number(v)}" for name, v in values.items()) + "}"]
    return urdf_text, closures + "\n".join(lines) + "\n"


__all__ = ["NAME", "TASK", "ACTUATORS", "Params", "home_task", "inverse_kinematics", "generate"]
