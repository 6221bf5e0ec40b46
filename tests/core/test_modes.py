"""Natural modes of the engine (`Mechanism.modes`, `mass_matrix`) against independent computations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg as sl
from scipy.spatial.transform import Rotation

import pmstiff
from pmstiff.errors import InputError, SingularPoseError
from tests.support.machines import ups6

C_WORLD = np.array([0.03, -0.02, 0.05])            # platform COM relative to o at home (m)
I_WORLD = np.array([[0.5, 0.05, 0.0], [0.05, 0.6, 0.02], [0.0, 0.02, 0.9]])   # about the COM (kg·m²)
MASS = 20.0
K_ACT = [1e7 * (1 + 0.1 * i) for i in range(6)]


def _inertial(mass, com, I) -> str:
    com, I = [float(v) for v in com], np.asarray(I, float).tolist()
    return (f'<inertial><origin xyz="{com[0]!r} {com[1]!r} {com[2]!r}"/><mass value="{mass!r}"/>'
            f'<inertia ixx="{I[0][0]!r}" iyy="{I[1][1]!r}" izz="{I[2][2]!r}" ixy="{I[0][1]!r}" '
            f'ixz="{I[0][2]!r}" iyz="{I[1][2]!r}"/></inertial>')


def rigid_ups(root=0, R=None, shift=(0.0, 0.0, 0.0)):
    """6-UPS, massless rigid legs on compliant actuators, a rigid platform of known inertia."""
    R = np.eye(3) if R is None else R
    u, y, g = ups6(root=root, elastic=False, platform_R=R, platform_shift=shift)
    o_frame = g["o"] + np.asarray(shift)
    lever = R.T @ (g["o"] + C_WORLD - o_frame)
    u = u.replace('<link name="platform"/>',
                  f'<link name="platform">{_inertial(MASS, lever, R.T @ I_WORLD @ R)}</link>')
    y += "elastic:\n  actuators: {" + ", ".join(f"leg{i}_p: {k!r}" for i, k in enumerate(K_ACT)) + "}\n"
    return pmstiff.Mechanism.from_texts(u, y), g


def closed_form(g):
    """ω² = eig(K_M, M_o): K_M = Σ k·w·wᵀ (leg lines through the S centres), M_o the platform at o."""
    B, P, o = g["B"], g["P"], g["o"]
    K = np.zeros((6, 6))
    for i, k in enumerate(K_ACT):
        e = (P[i] - B[i]) / np.linalg.norm(P[i] - B[i])
        w = np.concatenate([e, np.cross(P[i] - o, e)])
        K += k * np.outer(w, w)
    c = np.array([[0, -C_WORLD[2], C_WORLD[1]], [C_WORLD[2], 0, -C_WORLD[0]], [-C_WORLD[1], C_WORLD[0], 0]])
    M = np.block([[MASS * np.eye(3), -MASS * c], [MASS * c, I_WORLD - MASS * c @ c]])
    return K, M, np.sqrt(sl.eigh(K, M, eigvals_only=True)) / (2 * np.pi)


def test_rigid_platform_on_springs_closed_form():
    m, g = rigid_ups()
    K, M_o, f = closed_form(g)
    q = m.home
    modes = m.modes(q)
    assert np.abs(modes.frequencies / f - 1).max() <= 1e-9
    assert np.abs(m.mass_matrix(q) - M_o).max() <= 1e-9 * np.abs(M_o).max()
    # Mass-normalised platform shapes: Sᵀ·M_o·S = 1, and K_M·s = ω²·M_o·s for each.
    S = modes.shapes
    assert np.abs(S @ M_o @ S.T - np.eye(6)).max() <= 1e-9
    w2 = (2 * np.pi * modes.frequencies) ** 2
    assert np.abs(S @ K - w2[:, None] * (S @ M_o)).max() <= 1e-9 * w2.max()
    # Effective modal masses sum to the diagonal of M_o over all six modes.
    assert np.allclose(modes.modal_masses.sum(0), np.diag(M_o), rtol=1e-9)
    assert modes.dq.shape == (6, m.model.nv) and modes.columns[2] == "leg0_p"


@pytest.mark.parametrize("variant", [{"root": 3}, {"R": Rotation.from_euler("xyz", [0.3, -0.2, 1.0]).as_matrix(),
                                                   "shift": (0.05, 0.02, -0.1)}])
def test_frequencies_do_not_depend_on_root_or_platform_frame(variant):
    m0, _ = rigid_ups()
    f0 = m0.modes(m0.home).frequencies
    m1, _ = rigid_ups(**variant)
    assert np.abs(m1.modes(m1.home).frequencies / f0 - 1).max() <= 1e-9


def test_flexible_legs_with_mass_invariant():
    # Beams with density and leg bodies with inertia: the frequencies still ignore the tree's root.
    def build(root):
        u, y, _ = ups6(root=root)
        for i in range(6):
            u = u.replace(f'<link name="leg{i}_cyl"/>',
                          f'<link name="leg{i}_cyl">{_inertial(2.0, (0, 0, 0.2), np.diag([0.03, 0.03, 0.001]))}</link>')
        u = u.replace('<link name="platform"/>', f'<link name="platform">{_inertial(MASS, C_WORLD, I_WORLD)}</link>')
        y = y.replace("nu: 0.3}", "nu: 0.3, density: 7850.0}")
        return pmstiff.Mechanism.from_texts(u, y)
    m0, m1 = build(0), build(2)
    f0, f1 = m0.modes(m0.home, 8).frequencies, m1.modes(m1.home, 8).frequencies
    assert np.abs(f1 / f0 - 1).max() <= 1e-8
    assert np.all(np.diff(f0) >= 0)


def _slider(k=3.0e6, mass=7.5, axis=(0.3, -0.5, 0.8)):
    R = Rotation.align_vectors([axis], [[0, 0, 1]])[0].as_matrix()
    rpy = " ".join(repr(float(a)) for a in Rotation.from_matrix(R).as_euler("xyz"))
    urdf = ('<robot name="slider"><link name="base"/>'
            f'<joint name="tilt" type="fixed"><parent link="base"/><child link="guide"/>'
            f'<origin xyz="0.1 0.2 0.3" rpy="{rpy}"/></joint><link name="guide"/>'
            '<joint name="slide" type="prismatic"><parent link="guide"/><child link="carriage"/>'
            '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
            f'<link name="carriage">{_inertial(mass, (0.05, -0.1, 0.2), [[0.2, 0.01, 0], [0.01, 0.3, 0], [0, 0, 0.15]])}'
            '</link><joint name="tool_joint" type="fixed"><parent link="carriage"/><child link="tool"/>'
            '<origin xyz="0.4 0.0 -0.3" rpy="0.2 0.1 0.0"/></joint><link name="tool"/></robot>')
    yaml = f"closed_loop: []\nname_mot: [slide]\nplatform: tool\nelastic:\n  actuators: {{slide: {k!r}}}\n"
    return pmstiff.Mechanism.from_texts(urdf, yaml)


def test_one_prismatic_spring():
    k, mass = 3.0e6, 7.5
    m = _slider(k, mass)
    modes = m.modes(m.home, count=1)
    assert modes.frequencies[0] == pytest.approx(np.sqrt(k / mass) / (2 * np.pi), rel=1e-13)
    with pytest.raises(InputError, match="1 mode"):
        m.modes(m.home, count=2)


def test_mass_block_is_crba():
    # The tree block of the mass model is Pinocchio's joint-space inertia.
    u, y, _ = ups6()
    for i in range(6):
        u = u.replace(f'<link name="leg{i}_rod"/>',
                      f'<link name="leg{i}_rod">{_inertial(1.5, (0.01, 0, -0.1), np.diag([0.02, 0.03, 0.012]))}</link>')
    u = u.replace('<link name="platform"/>', f'<link name="platform">{_inertial(MASS, C_WORLD, I_WORLD)}</link>')
    m = pmstiff.Mechanism.from_texts(u, y)
    q = m.home
    M = m.modal_model.mass(q)[0]
    p = m.modal_model.sm.p_cols
    crba = pin.crba(m.model, m.linkage.data, q)
    crba = np.triu(crba) + np.triu(crba, 1).T
    assert np.abs(M[:len(p), :len(p)] - crba[np.ix_(p, p)]).max() <= 1e-12 * np.abs(crba).max()


def test_no_mass_and_bad_count():
    u, y, _ = ups6()
    with pytest.raises(InputError, match="no mass"):
        pmstiff.Mechanism.from_texts(u, y).modes(None)
    m, _ = rigid_ups()
    for bad in (0, 2.5, True):
        with pytest.raises(InputError, match="count"):
            m.modes(m.home, bad)


def test_no_stiffness_is_an_error():
    # A passive revolute that swings the carriage: a motion without deflection.
    m = _slider()
    u = m.description.urdf_text.replace(
        '<joint name="tool_joint" type="fixed">',
        '<joint name="tool_joint" type="revolute"><axis xyz="1 0 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/>')
    u = u.replace('<link name="tool"/>', f'<link name="tool">{_inertial(1.0, (0, 0.1, 0), np.eye(3) * 1e-3)}</link>')
    m2 = pmstiff.Mechanism.from_texts(u, "closed_loop: []\nname_mot: [slide]\nplatform: tool\n"
                                      "elastic:\n  actuators: {slide: 1.0e6}\n")
    with pytest.raises(SingularPoseError):
        m2.modes(m2.home, 1)


@pytest.mark.parametrize("name", ["3-rps", "delta"])
def test_effective_masses_add_up_to_the_reflected_inertia(name):
    # Every mode with mass: the effective modal masses sum to diag(M_o), on machines with flexible
    # members, member density, bodies and a payload (the Delta with its idle rod spins).
    import re

    from pmstiff import gallery
    u, y = gallery.files(name)
    y = re.sub(r"nu: ([0-9.]+)\}", r"nu: \1, density: 7850.0}", y)
    y += "payload: {mass: 5.0, com: [0.01, 0, 0.02], inertia: [0.02, 0.03, 0.04, 0, 0, 0]}\n"
    m = pmstiff.Mechanism.from_texts(u, y)
    # (the light-member model, elements=0: mass_matrix is its reflected inertia; the members weigh over 2 %)
    with pytest.raises(InputError, match=r"has \d+ mode") as info:
        m.modes(m.home, 10_000, elements=0)
    n = int(re.search(r"has (\d+) mode", str(info.value)).group(1))
    modes = m.modes(m.home, n, elements=0)
    assert np.allclose(modes.modal_masses.sum(0), np.diag(m.mass_matrix(m.home)), rtol=1e-10)
    assert np.all(np.diff(modes.frequencies) >= 0) and modes.dq.shape[1] == len(modes.columns)
