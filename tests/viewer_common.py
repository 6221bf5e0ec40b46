"""Shared by the viewer tests: the paper's case 3 and the platform joints moved by D_M."""

from __future__ import annotations

import numpy as np

from pmstiff.data import paper_tables
from pmstiff.machines.upr_pru.stiffness import deformation

CASE3 = paper_tables()["table2_cases"][2]
POSE3 = (CASE3["z"] / 1e3, CASE3["beta"], CASE3["gamma"])
HINT = "install it: apt-get install -y --no-install-recommends chromium"


def _expected_platform_joints(manip, pose, wrench, scale):
    """A_i + scale·(δ + δθ × (A_i − o)): the platform joints moved with the platform, from D_M."""
    A, _, o = manip.link_endpoints(*pose)
    D = deformation(manip, *pose, wrench)
    return A + scale * (D[:3] + np.cross(D[3:], A - o)), scale * np.linalg.norm(
        D[:3] + np.cross(D[3:], A - o), axis=-1)
