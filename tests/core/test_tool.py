"""The tool point (docs/format.md 2.4): the YAML key, and results carried from o to the tool, against
hand-written rigid-body carrying (cross products) and the energy's invariance."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pmstiff import Mechanism, gallery
from pmstiff.core.spatial.screws import shift_twist, shift_wrench, twist_shift_matrix
from pmstiff.errors import InputError, PmStiffWarning

OFFSET = np.array([0.05, -0.02, -0.15])
W = np.array([300.0, -200.0, -1000.0, 5.0, 6.0, 7.0])


@pytest.fixture(scope="module")
def rps():
    return gallery.build("3-rps")


def with_tool(base, text: str) -> Mechanism:
    return Mechanism.from_texts(base.description.urdf_text, base.description.yaml_text + text)


@pytest.fixture(scope="module")
def tooled(rps):
    return with_tool(rps, f"tool: {{offset: {OFFSET.tolist()}, rpy: [0.1, 0.2, 0.3]}}\n")


def test_carrying_formulas_by_hand():
    rng = np.random.default_rng(4)
    t, w, r = rng.normal(size=6), rng.normal(size=6), rng.normal(size=3)
    v, om, f, m = t[:3], t[3:], w[:3], w[3:]
    assert np.allclose(shift_twist(t, r), np.r_[v + np.cross(om, r), om], rtol=0, atol=1e-15)
    assert np.allclose(shift_wrench(w, r), np.r_[f, m - np.cross(r, f)], rtol=0, atol=1e-15)
    T = twist_shift_matrix(r)
    assert np.allclose(T @ t, shift_twist(t, r), rtol=0, atol=1e-15)
    # a wrench at b carried to a is Tᵀ·w_b, and the power is the same at both points
    assert np.allclose(T.T @ w, shift_wrench(w, -r), rtol=0, atol=1e-15)
    assert abs(shift_wrench(w, -r) @ t - w @ shift_twist(t, r)) < 1e-14


def test_results_at_the_tool(rps, tooled):
    q = tooled.home
    M = tooled.placement(q, "platform")
    r = M.rotation @ OFFSET
    w_o = np.r_[W[:3], W[3:] + np.cross(r, W[:3])]
    D_o = rps.deformation(q, w_o)
    by_hand = np.r_[D_o[:3] + np.cross(D_o[3:], r), D_o[3:]]
    D_t = tooled.deformation(q, W, at="tool")
    assert np.abs(D_t - by_hand).max() < 1e-12 * np.abs(by_hand).max()
    C_t = tooled.compliance(q, at="tool")
    assert np.abs(C_t @ W - by_hand).max() < 1e-12 * np.abs(by_hand).max()
    K_t = tooled.stiffness(q, at="tool")
    assert np.abs(K_t @ C_t - np.eye(6)).max() < 1e-9
    assert abs(W @ D_t - w_o @ D_o) < 1e-12 * abs(w_o @ D_o)            # the same work at both points
    # the default stays at o, and a tool key changes nothing there
    assert np.array_equal(tooled.deformation(q, W), rps.deformation(q, W))
    assert np.array_equal(tooled.stiffness(q), rps.stiffness(q))
    # batches, and gravity
    qs = np.stack([q, q])
    assert np.allclose(tooled.deformation(qs, W, at="tool"), [D_t, D_t], rtol=1e-14, atol=0)
    g = np.array([0.0, 0.0, -9.81])
    D_og = rps.deformation(q, w_o, gravity=g)
    assert np.allclose(tooled.deformation(q, W, gravity=g, at="tool"),
                       np.r_[D_og[:3] + np.cross(D_og[3:], r), D_og[3:]], rtol=1e-12, atol=0)
    # without a tool key the tool is o
    assert np.array_equal(rps.deformation(q, W, at="tool"), rps.deformation(q, W))
    # rows that are not configurations stay NaN rows (on_invalid="nan"), the others are untouched
    bad = np.stack([q, np.full(q.shape, np.nan), q])
    D_bad = tooled.deformation(bad, W, on_invalid="nan", at="tool")
    assert np.isnan(D_bad[1]).all() and np.array_equal(D_bad[0], D_t) and np.array_equal(D_bad[2], D_t)
    assert np.isnan(tooled.stiffness(bad, on_invalid="nan", at="tool")[1]).all()
    with pytest.raises(InputError, match=r"2 wrenches \(shape \(2, 6\)\) for 3 configurations"):
        tooled.deformation(bad, np.stack([W, W]), on_invalid="nan", at="tool")
    with pytest.raises(InputError, match="at = 'tip'"):
        tooled.stiffness(q, at="tip")


def test_the_summary_names_the_tool(rps, tooled):
    assert "tool point: offset (50, -20, -150) mm from the platform frame, rpy (0.1, 0.2, 0.3) rad" in tooled.summary()
    assert "tool point" not in rps.summary()


def test_tool_frame_and_its_orientation(rps, tooled):
    from pmstiff.core.kinematics import tool
    p, R, r = tool.pose(tooled.linkage, tooled.home[None])
    M = tooled.placement(tooled.home, "platform")
    assert np.allclose(p[0], M.translation + M.rotation @ OFFSET, atol=1e-15)
    R_local = Rotation.from_euler("xyz", [0.1, 0.2, 0.3]).as_matrix()           # URDF rpy: Rz·Ry·Rx
    assert np.allclose(R[0], M.rotation @ R_local, atol=1e-15)
    # a URDF frame on the platform body gives the same tool as its offset
    framed = with_tool(rps, "tool: {frame: platform_s2}\n")
    s2 = framed.placement(framed.home, "platform_s2").translation
    assert np.allclose(tool.pose(framed.linkage, framed.home[None])[0][0], s2, atol=1e-15)


@pytest.mark.parametrize("text,match", [
    ("tool: {offset: [0, 0]}\n", r"key tool.offset: got \[0, 0\]; expected a list of three numbers"),
    ("tool: {offset: [0, 0, .inf]}\n", "key tool.offset.*expected three finite numbers"),
    ("tool: {frame: platform, offset: [0, 0, 0]}\n", "key tool: got keys.*exactly one of"),
    ("tool: {fram: platform}\n", r"key tool: unknown key\(s\) \['fram'\]"),
    ("tool: {frame: platform, rpy: [0, 0, 0]}\n", "key tool.rpy"),
    ("tool: [0, 0, 0.1]\n", "key tool: got.*expected a mapping"),
    ("tool: {frame: nowhere}\n", "key tool.frame: frame 'nowhere' is not in the URDF"),
    ("tool: {frame: leg1_tip}\n", "key tool.frame: frame 'leg1_tip' moves with joint"),
])
def test_bad_tool_keys(rps, text, match):
    with pytest.raises(InputError, match=match):
        with_tool(rps, text)


@pytest.mark.parametrize("text,match", [
    ("tool: {offset: [0, 0, -120]}\n", r"key tool.offset: \[0.0, 0.0, -120.0\] is 120 m .*over 43.3 m .*in mm\?"),
    ("tool: {offset: [0, 0, -1.0e6]}\n", r"key tool.offset: .* is 1e\+06 m .*in mm\?"),
    ("tool: {offset: [0, 0, -0.12], rpy: [0, 0, 90]}\n", r"key tool.rpy: \[0.0, 0.0, 90.0\] has 90 rad, past 2π.*"
                                                          r"in degrees\?"),
])
def test_tool_keys_in_the_wrong_units_warn(rps, text, match):
    with pytest.warns(PmStiffWarning, match=match) as caught:
        with_tool(rps, text)
    assert caught[0].filename == __file__                      # the warning points at the caller's line


def test_a_tool_in_si_is_quiet(rps):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with_tool(rps, "tool: {offset: [0, 0, -40], rpy: [0, 0, 6.28]}\n")    # under 100 machine sizes, 2π
