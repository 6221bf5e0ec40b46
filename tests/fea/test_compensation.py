"""Compensation against the FE as the plant: the engine's compensated commands, fed with the wrench to the
linear frame FE model built from the same description (pmstiff.fea.linear), put the loaded tool on the
nominal path on the coordinates the machine controls; the rest is what the engine said it would be."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pmstiff import Mechanism, gallery
from pmstiff.core.description.sidecar import TASK_COORDINATES
from pmstiff.core.kinematics import tool
from pmstiff.core.machining.compensation import tool_coordinates
from tests.support import require_module

pytestmark = pytest.mark.fe

HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"
OFFSET = [0.04, -0.03, -0.12]


def _plant_error(m, linear, q, w, y_nominal) -> np.ndarray:
    """(N, 6) loaded − nominal tool coordinates with the FE model's deformation at configurations ``q``."""
    p_t, R_t, r = tool.pose(m.linkage, q)
    w_o = np.column_stack([np.broadcast_to(w[:3], r.shape), w[3:] + np.cross(r, w[:3])])
    D = linear.deformation(m, q, w_o)
    D_t = np.column_stack([D[:, :3] + np.cross(D[:, 3:], r), D[:, 3:]])
    y = tool_coordinates(m, p_t + D_t[:, :3], Rotation.from_rotvec(D_t[:, 3:]).as_matrix() @ R_t)
    e = y - y_nominal
    e[:, 3:] = (e[:, 3:] + np.pi) % (2 * np.pi) - np.pi
    return e


@pytest.mark.parametrize("name,w,size", [
    ("3-rps", np.array([1500.0, -1000.0, -6000.0, 40.0, 60.0, 30.0]), 0.04),
    ("6-ups", np.array([3.0e4, -2.0e4, -6.0e4, 4.0e3, 3.0e3, 2.0e3]), 0.1),
    ("2upr-2pru", np.array([3000.0, -2000.0, -1.0e4, 100.0, -150.0, 80.0]), 0.03),    # redundantly actuated
])
def test_compensated_commands_on_the_fe_plant(name, w, size):
    require_module("openseespy.opensees", HINT)
    from pmstiff.fea import linear
    g = gallery.build(name)
    m = Mechanism.from_texts(g.description.urdf_text, g.description.yaml_text + f"tool: {{offset: {OFFSET}}}\n")
    t = np.linspace(0.0, 1.0, 20)
    home = m.task_values(m.home)
    path = {c: v + (size if c in ("x", "y", "z") else 2 * size) * np.sin(2 * np.pi * t + k)
            for k, (c, v) in enumerate(home.items())}
    comp = m.compensate(path, w)
    q_nom = m.assemble(task=path)
    y_nom = tool_coordinates(m, *tool.pose(m.linkage, q_nom)[:2])
    before = _plant_error(m, linear, q_nom, w, y_nom)
    after = _plant_error(m, linear, comp.q, w, y_nom)
    assert (np.linalg.norm(before[:, :3], axis=1) >= 50e-6).all()           # loads that move the tool
    ctrl = [TASK_COORDINATES.index(c) for c in comp.controlled]
    free = [TASK_COORDINATES.index(c) for c in comp.uncontrolled]
    removed = 1 - np.abs(after[:, ctrl]).max(0) / np.abs(before[:, ctrl]).max(0)
    print(f"{name}: error removed on {comp.controlled}: {removed}")
    assert (removed >= 0.98).all()
    if free:
        gap = np.abs(after[:, free] - comp.uncorrectable).max(0) / np.abs(comp.uncorrectable).max(0)
        print(f"{name}: uncorrectable {comp.uncontrolled}: FE against the engine {gap}")
        assert (gap <= 0.02).all()
        # and that part is not small: compensation did not remove it
        assert np.abs(after[:, free]).max() > 0.5 * np.abs(before[:, free]).max()


def test_nonlinear_compensation_on_the_corotational_fe_plant():
    """The issue's plant: the corotational FE model (geometrically nonlinear) of the 6-UPS under a large
    load at the tool (its arm turning with the platform, as the engine's), fed the commands of the nonlinear
    compensation. Two points: each costs refined equilibria and corotational solves."""
    require_module("openseespy.opensees", HINT)
    from pmstiff.fea import corotational
    g = gallery.build("6-ups")
    m = Mechanism.from_texts(g.description.urdf_text, g.description.yaml_text + f"tool: {{offset: {OFFSET}}}\n")
    t = np.linspace(0.0, 0.5, 2)
    path = {c: v + (0.04 if c in ("x", "y", "z") else 0.08) * np.sin(2 * np.pi * t + k)
            for k, (c, v) in enumerate(m.task_values(m.home).items())}
    w = np.array([5e4, -4e4, -1e5, 5e3, 8e3, 3e3])
    comp = m.compensate(path, w, nonlinear=True)
    assert comp.model == "nonlinear"

    def plant(q):
        p_t, R_t, r = tool.pose(m.linkage, q)
        y = []
        for i in range(len(q)):
            D = corotational.deformation(m, q[i], w, point=r[i])          # the wrench at the tool node
            turn = Rotation.from_rotvec(D[3:]).as_matrix()
            y.append(tool_coordinates(m, (p_t[i] + D[:3] + turn @ r[i] - r[i])[None], (turn @ R_t[i])[None])[0])
        return np.array(y)

    q_nom = m.assemble(task=path)
    y_nom = tool_coordinates(m, *tool.pose(m.linkage, q_nom)[:2])
    before, after = plant(q_nom) - y_nom, plant(comp.q) - y_nom
    assert (np.linalg.norm(before[:, :3], axis=1) >= 50e-6).all()
    removed = 1 - np.abs(after).max(0) / np.abs(before).max(0)
    print(f"6-UPS on the corotational FE: error removed {removed}")
    assert (removed >= 0.98).all()
