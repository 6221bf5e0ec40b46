"""What a member carries (docs/format.md 3.1): a Delta spelled as a user writes it, against its
closed form and against the gallery's spelling; members that carry nothing are refused."""

from __future__ import annotations

import numpy as np
import pytest

from pmstiff import Mechanism, gallery
from pmstiff.cli import main
from pmstiff.errors import InputError
from tests.support import require_module, user_delta

POSES = [(0.0, 0.0, -1.0), (0.12, -0.07, -0.93), (-0.2, 0.15, -1.1)]


@pytest.fixture(scope="module")
def user():
    return Mechanism.from_texts(*user_delta.texts())


def _assemble(m, o):
    return m.assemble(task=dict(zip("xyz", o)))


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("o", POSES)
def test_a_user_delta_with_rods_hung_below_the_elbow_meets_its_closed_form(user, o):
    q = _assemble(user, o)
    assert np.allclose(user.placement(q, "platform").translation, o, atol=1e-12)
    K = user.stiffness(q, method="energy")
    assert _rel(K, user_delta.stiffness(o)) < 1e-9
    # the arms matter: the rigid-arm closed form is several times stiffer, and so is the engine without them
    assert _rel(user_delta.stiffness(o, arms=False), K) > 1.0
    rigid = Mechanism.from_texts(*user_delta.texts(arm_members=False))
    assert _rel(rigid.stiffness(_assemble(rigid, o), method="energy"), user_delta.stiffness(o, arms=False)) < 1e-9


def test_the_gallery_spelling_gives_the_same_K_M():
    """The gallery's arm member starts on the base side of the motor; the user's on the arm itself."""
    p = dict(base_radius=user_delta.A_BASE, upper_arm=user_delta.A_ARM, forearm=user_delta.B_ROD,
             platform_radius=user_delta.R_PLAT, width=user_delta.W, d_arm=user_delta.D_ARM,
             d_rod=user_delta.D_ROD, E=user_delta.E, nu=user_delta.NU)
    g = gallery.build("delta", **p)
    u = Mechanism.from_texts(*user_delta.texts())
    for o in POSES:
        Kg = g.stiffness(_assemble(g, o), method="energy")
        assert _rel(u.stiffness(_assemble(u, o), method="energy"), Kg) < 1e-9
        assert _rel(Kg, user_delta.stiffness(o)) < 1e-9


def test_deformation_under_a_load_moves_by_the_closed_form_compliance(user):
    o = POSES[1]
    w = np.array([30.0, -20.0, -500.0, 0.0, 0.0, 0.0])
    D = user.deformation(_assemble(user, o), w, method="energy")
    K = user_delta.stiffness(o)
    # the Delta is a 3-DoF translator: its K_M is finite in all six directions (rods resist rotation)
    assert np.allclose(D, np.linalg.solve(K, w), rtol=1e-8, atol=1e-15)


def _with_member(yaml: str, line: str) -> str:
    return yaml.rstrip("\n") + "\n" + line + "\n"


def test_a_member_that_carries_nothing_is_an_error():
    urdf, yaml = user_delta.texts()
    urdf = urdf.replace("</robot>", '  <joint name="mark_joint" type="fixed"><parent link="arm1"/>'
                        '<child link="arm1_mark"/><origin xyz="0.2 0 0.05"/></joint>\n'
                        '  <link name="arm1_mark"/>\n</robot>')
    bad = _with_member(yaml, "    - {name: stub, from: arm1, to: arm1_mark, section: arm, material: steel}")
    with pytest.raises(InputError, match=r"member 'stub'.*carries nothing that bears load.*3\.1"):
        Mechanism.from_texts(urdf, bad)


def test_a_member_whose_from_hangs_below_its_to_is_an_error():
    urdf, yaml = user_delta.texts()
    yaml = yaml.replace("{name: arm1, from: arm1, to: arm1_elbow,", "{name: arm1, from: arm1_elbow, to: arm1,")
    with pytest.raises(InputError, match=r"member 'arm1'.*hangs below its `to` frame 'arm1'.*swap"):
        Mechanism.from_texts(urdf, yaml)


def test_check_lists_what_each_member_carries(tmp_path, capsys):
    path = user_delta.write(tmp_path)
    assert main(["check", str(path)]) == 0
    out = capsys.readouterr().out
    arm1 = out[out.index("    arm1:"):].splitlines()
    carries = next(line for line in arm1 if "carries" in line)
    # arm 1 carries both of its rods, hence the platform (rod 1a holds it) and the other legs' closures
    assert "joints rod1a_u1, rod1b_u1;" in carries and "the platform frame platform" in carries
    assert "closure frames platform_2a, platform_2b, platform_3a, platform_3b" in carries
    arm2 = out[out.index("    arm2:"):].splitlines()
    carries2 = next(line for line in arm2 if "carries" in line)
    assert "joints rod2a_u1, rod2b_u1; closure frames rod2a_tip, rod2b_tip" in carries2
    assert "platform frame" not in carries2


@pytest.mark.fe
def test_the_fe_model_of_the_user_delta_agrees():
    """A second method: the OpenSees frame model built from the same description."""
    require_module("openseespy.opensees", "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3")
    from pmstiff import fea
    m = Mechanism.from_texts(*user_delta.texts())
    o = POSES[1]
    q = _assemble(m, o)
    w = np.array([40.0, -25.0, -600.0, 3.0, -2.0, 1.0])
    D_fe = fea.deformation(m, q, w)
    assert np.abs(D_fe - np.linalg.solve(user_delta.stiffness(o), w)).max() < 1e-4 * np.abs(D_fe).max()


@pytest.mark.fe
def test_the_fe_modes_put_the_crossbars_mass_where_the_engine_does():
    """Links hung below the elbow ride on the arm member's deflection in the FE modal model too."""
    require_module("openseespy.opensees", "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3")
    from pmstiff import fea
    m = Mechanism.from_texts(*user_delta.texts(masses=True))
    q = _assemble(m, POSES[0])
    f_engine = m.modes(q, count=3).frequencies
    f_fe = fea.modes(m, q, count=3).frequencies
    assert np.abs(f_fe / f_engine - 1).max() < 0.02
    # the crossbars' mass matters: without it the first frequency is well above
    light = Mechanism.from_texts(*user_delta.texts())
    light_yaml = user_delta.texts()[1] + "payload: {mass: 4.0, com: [0, 0, 0], inertia: [0.002, 0.002, 0.002, 0, 0, 0]}\n"
    light = Mechanism.from_texts(user_delta.texts()[0], light_yaml)
    assert light.modes(q, count=1).frequencies[0] > 1.05 * f_engine[0]


def test_both_spellings_give_the_same_nonlinear_equilibrium():
    """Under load the arm's spring must carry the same bodies in both spellings, rods split or not."""
    p = dict(base_radius=user_delta.A_BASE, upper_arm=user_delta.A_ARM, forearm=user_delta.B_ROD,
             platform_radius=user_delta.R_PLAT, width=user_delta.W, d_arm=user_delta.D_ARM,
             d_rod=user_delta.D_ROD, E=user_delta.E, nu=user_delta.NU)
    g, u = gallery.build("delta", **p), Mechanism.from_texts(*user_delta.texts())
    qg, qu = _assemble(g, POSES[1]), _assemble(u, POSES[1])
    w = np.array([300.0, -200.0, -3000.0, 20.0, 30.0, -10.0])
    for elements in (1, 2):
        eg, eu = g.equilibrium(qg, w, steps=1, elements=elements, estimate=False), u.equilibrium(qu, w, steps=1, elements=elements, estimate=False)
        assert _rel(eu.D, eg.D) < 1e-9 and _rel(eu.K_T, eg.K_T) < 1e-9
        assert _rel(eg.D, g.deformation(qg, w)) > 1e-4              # the load is past linear
