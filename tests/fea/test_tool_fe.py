"""The engine's nonlinear equilibrium with the wrench at the tool (``at="tool"``) against the corotational FE model
built from the same description, its load on a node at the tool joined to o by a stiff beam (so that its arm turns
with the platform): the gallery 3-RPS, whose members bend, with a tool 0.5 m below the platform, 8 springs and 8 elements per member."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pmstiff import Mechanism, gallery
from pmstiff.core.spatial.screws import shift_wrench
from tests.support import require_module

pytestmark = pytest.mark.fe

HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"
OFFSET = [0.04, -0.03, -0.5]


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def _tool_motion(D_o, r) -> np.ndarray:
    """The tool's displacement (translation, rotation vector) of a rigid platform moved by D_o at o."""
    return np.r_[D_o[:3] + (Rotation.from_rotvec(D_o[3:]).as_matrix() - np.eye(3)) @ r, D_o[3:]]


def test_the_equilibrium_at_the_tool_follows_the_corotational_fe_with_the_load_at_the_tool():
    require_module("openseespy.opensees", HINT)
    from pmstiff.fea.corotational import deformation
    g = gallery.build("3-rps")
    m = Mechanism.from_texts(g.description.urdf_text, g.description.yaml_text + f"tool: {{offset: {OFFSET}}}\n")
    q = m.home
    w = np.array([2e4, -1e4, -5e4, 0.0, 0.0, 0.0])         # a force: its arm is what is tested
    r = m.placement(q, "platform").rotation @ np.array(OFFSET)
    eight = {"steps": 5, "elements": 8, "estimate": False}
    eq = m.equilibrium(q, w, at="tool", **eight)
    assert eq.at == "tool"
    fe = _tool_motion(deformation(m, q, w, elements=8, point=r), r)
    assert _rel(eq.D, fe) < 3e-3
    assert _rel(m.deformation(q, w, at="tool"), fe) > 0.05              # well past linear
    # the wrench carried to o at the unloaded pose (its arm fixed) is another answer, in both models alike
    eq_fixed = _tool_motion(m.equilibrium(q, shift_wrench(w, -r), **eight).D, r)
    fe_fixed = _tool_motion(deformation(m, q, shift_wrench(w, -r), elements=8), r)
    assert _rel(eq_fixed, fe_fixed) < 3e-3
    arm = fe - fe_fixed                                   # what the turning arm adds, in the FE: 1.1 % here
    assert np.abs(arm).max() > 5e-3 * np.abs(fe).max()
    assert _rel(eq.D - eq_fixed, arm) < 0.05              # the engine's turning arm, within 5 % of the FE's
