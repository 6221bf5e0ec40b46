"""The description format (docs/format.md): loading, Gepetto and 0.1 files, errors naming file and key."""

from __future__ import annotations

import re
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import pmstiff
from pmstiff import InputError, PmStiffWarning
from tests.support.machines import NU, E, rps3

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "format.md"
EXAMPLES = ROOT / "docs" / "examples"


def _blocks(kind: str) -> list[str]:
    return re.findall(rf"```{kind}\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)


def test_doc_example_is_the_shipped_file_and_loads():
    yaml_text = (EXAMPLES / "rps.yaml").read_text(encoding="utf-8")
    assert yaml_text in _blocks("yaml")
    m = pmstiff.Mechanism.load(EXAMPLES / "rps.yaml")
    assert m.name == "3-RPS example"
    assert m.closure_residual(m.home) < 1e-12
    assert (m.mobility().free, m.mobility().locked) == (3, 0)
    assert m.task_coordinates == ("z", "rx", "ry")
    m2 = pmstiff.Mechanism.load(EXAMPLES / "rps.yaml", urdf=EXAMPLES / "rps.urdf")
    np.testing.assert_array_equal(m2.home, m.home)


def test_doc_urdf_snippet_matches_the_file():
    snippet = _blocks("xml")[0].replace("  ...\n", "")
    shown = {j.get("name"): j for j in ET.fromstring(snippet).iter("joint")}
    full = {j.get("name"): j for j in ET.parse(EXAMPLES / "rps.urdf").getroot().iter("joint")}
    assert len(shown) >= 6
    for name, j in shown.items():
        f = full[name]
        assert (j.get("type"), j.find("parent").get("link"), j.find("child").get("link")) == \
            (f.get("type"), f.find("parent").get("link"), f.find("child").get("link"))
        for tag in ("origin", "axis"):
            if j.find(tag) is not None:
                got = {k: np.array(v.split(), float) for k, v in j.find(tag).attrib.items()}
                ref = {k: np.array(v.split(), float) for k, v in f.find(tag).attrib.items()}
                assert all(np.allclose(got[k], ref[k]) for k in got), (name, tag)


def test_doc_example_stiffness_is_the_closed_form():
    m = pmstiff.Mechanism.load(EXAMPLES / "rps.yaml")
    q = m.home
    o = m.placement(q, "platform").translation
    d, E_, nu = 0.03, 210.0e9, 0.3
    A, I, G, k = np.pi * d**2 / 4, np.pi * d**4 / 64, E_ / (2 * (1 + nu)), 6 * (1 + nu) / (7 + 6 * nu)
    K = np.zeros((6, 6))
    for i in (1, 2, 3):
        B = m.placement(q, f"leg{i}_lower")
        P = m.placement(q, f"leg{i}_tip").translation
        L = np.linalg.norm(P - B.translation)
        s, r = (P - B.translation) / L, B.rotation[:, 1]                 # R axis: local y
        w1, w2 = (np.concatenate([u, np.cross(P - o, u)]) for u in (s, r))
        K += E_ * A / L * np.outer(w1, w1) + np.outer(w2, w2) / (L**3 / (3 * E_ * I) + L / (k * G * A))
    assert np.abs(m.stiffness(q) - K).max() < 1e-10 * np.abs(K).max()


def test_gepetto_keys_load_and_kinematics_work():
    urdf, yaml_text, _ = rps3()
    # Gepetto's files: lower-case types in quotes, name_mot, joint_name/joint_type, no elastic data.
    gepetto = ("closed_loop: [['leg1_tip', 'platform_s1'], ['leg2_tip', 'platform_s2']]\n"
               "type: ['3d', '3D']\nname_mot: ['leg0_p', 'leg1_p', 'leg2_p']\n"
               "joint_name: ['leg0_s']\njoint_type: ['SPHERICAL']\n")
    m = pmstiff.Mechanism.from_texts(urdf, gepetto, source="robot.yaml")
    assert [c.kind for c in m.closures] == ["3d", "3d"]
    assert "JointModelSpherical" in [m.model.joints[j].shortname() for j in range(1, m.model.njoints)]
    ref = pmstiff.Mechanism.from_texts(urdf, yaml_text)
    qa = ref.actuator_values(ref.home) + np.array([0.01, -0.02, 0.0])
    q = m.assemble(actuators=qa, q0=ref.home)
    assert m.closure_residual(q) < 1e-12
    np.testing.assert_allclose(m.actuator_values(q), qa, atol=1e-14)
    assert m.describe_missing_elastic() is not None
    with pytest.raises(InputError, match="robot.yaml"):
        m.stiffness(q)


def test_pmstiff_01_sidecar_without_task_loads():
    text = (ROOT / "urdf" / "2upr2pru.closures.yaml").read_text(encoding="utf-8")
    old = "\n".join(line for line in text.splitlines() if not line.startswith(("task:", "# paper Eq. 1")))
    m = pmstiff.Mechanism.from_texts((ROOT / "urdf" / "2upr2pru.urdf").read_text(), old)
    assert m.task is None and len(m.members) == 4
    assert m.members[0].material.G == 80.0e9 and m.members[0].material.nu == 0.33


def test_universal_and_fixed_rebuilt_joints():
    urdf, yaml_text, _ = rps3()
    y = yaml_text.replace("joint_name: [leg0_s]\njoint_type: [SPHERICAL]",
                          "joint_name: [leg0_s, leg1_tip_joint]\njoint_type: [UJOINT_XY, FIXED]")
    m = pmstiff.Mechanism.from_texts(urdf, y)
    kinds = {m.model.names[j]: m.model.joints[j].shortname() for j in range(1, m.model.njoints)}
    assert kinds["leg0_s"] == "JointModelUniversal" and "leg1_tip_joint" not in kinds


_BAD = [
    ("elastc: {}\n", None, "unknown key"),
    (None, ("[['leg1_tip', 'platform_s1']", "[['leg1_tipp', 'platform_s1']"), r"closed_loop\[0\]\[0\].*leg1_tipp"),
    (None, ("type: [3d, 3d]", "type: [3d, revolute]"), r"type\[1\]"),
    (None, ("type: [3d, 3d]", "type: [3d]"), "type"),
    (None, ("'leg1_p', 'leg2_p']", "'leg1_q', 'leg2_p']"), r"name_mot\[1\].*leg1_q"),
    (None, ("joint_type: [SPHERICAL]", "joint_type: [BALL]"), r"joint_type\[0\]"),
    (None, ("joint_name: [leg0_s]", "joint_name: [leg9_s]"), r"joint_name\[0\]"),
    (None, ("from: leg1_lower", "from: leg1_low"), r"members\[1\]\.from"),
    (None, ("from: leg1_lower", "from: leg2_lower"), "not on one chain"),
    (None, ("shape: solid_circle", "shape: hexagon"), r"sections\.rod\.shape"),
    (None, ("d: 0.03}", "d: -0.03}"), r"sections\.rod\.d"),
    (None, (f"nu: {NU!r}", "rho: 7800"), r"materials\.steel"),
    (None, ("material: steel}\n", "material: iron}\n"), "iron"),
    (None, ("coordinates: [z, rx, ry]", "coordinates: [z, rx, q]"), r"task\.coordinates"),
    (None, ("rotation_order: xyz", "rotation_order: xxz"), r"task\.rotation_order"),
    ("  springs: {}\n", None, "elastic.*springs"),
    ("  joints: {leg0_r: {stiffness: [1.0, 2.0]}}\n", None, r"joints\.leg0_r"),
    ("  actuators: {leg0_r: 1.0e6}\n", None, r"actuators\.leg0_r.*not actuated"),
    (None, (f"E: {E!r}", "E: abc"), r"materials\.steel\.E.*abc"),
    (None, ("platform: platform", "platform: plate"), "platform.*plate"),
    (None, ("home: {", "home: {leg9_p: 0.1, "), r"home\.leg9_p"),
    (None, ("[['leg1_tip', 'platform_s1']", "[['leg1_tip', 'leg1_tip']"), "itself"),
    (None, ("name_mot:", "actuated: [leg0_p]\nname_mot:"), "exactly one of"),
]


@pytest.mark.parametrize("append, replace, match", _BAD)
def test_errors_name_file_and_key(append, replace, match):
    urdf, yaml_text, _ = rps3()
    if replace:
        assert replace[0] in yaml_text, replace[0]
        yaml_text = yaml_text.replace(replace[0], replace[1], 1)
    if append:
        yaml_text += append
    with pytest.raises(InputError) as err:
        pmstiff.Mechanism.from_texts(urdf, yaml_text, source="my_robot.yaml")
    assert "my_robot.yaml" in str(err.value)
    assert re.search(match, str(err.value)), str(err.value)


def test_not_a_mapping_and_not_yaml():
    urdf, _, _ = rps3()
    with pytest.raises(InputError, match="bad.yaml.*mapping"):
        pmstiff.Mechanism.from_texts(urdf, "- a\n- b\n", source="bad.yaml")
    with pytest.raises(InputError, match="bad.yaml.*YAML"):
        pmstiff.Mechanism.from_texts(urdf, "a: [1, 2\n", source="bad.yaml")


def test_missing_files_are_named(tmp_path):
    y = tmp_path / "robot.yaml"
    y.write_text("urdf: nowhere.urdf\nclosed_loop: []\nname_mot: []\n")
    with pytest.raises(InputError, match="nowhere.urdf"):
        pmstiff.Mechanism.load(y)
    with pytest.raises(InputError, match="absent.yaml"):
        pmstiff.Mechanism.load(tmp_path / "absent.yaml")


def test_millimetres_and_megapascals_warn():
    urdf, yaml_text, _ = rps3()
    with pytest.warns(PmStiffWarning, match=r"sections\.rod\.d.*mm"):
        pmstiff.Mechanism.from_texts(urdf, yaml_text.replace("d: 0.03}", "d: 300.0}"), source="w.yaml")
    with pytest.warns(PmStiffWarning, match=r"materials\.steel\.E.*MPa"):
        pmstiff.Mechanism.from_texts(urdf, yaml_text.replace(f"E: {E!r}", "E: 210000.0"), source="w.yaml")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pmstiff.Mechanism.from_texts(urdf, yaml_text)


def test_yaml11_float_strings_are_numbers():
    urdf, yaml_text, _ = rps3()
    m = pmstiff.Mechanism.from_texts(urdf, yaml_text.replace(f"E: {E!r}", "E: 210e9"))
    assert m.members[0].material.E == 210e9


def test_every_urdf_pinocchio_reads_in_example_robot_data_passes_the_python_check():
    """The URDF check that keeps urdfdom's C++ lines off the terminal refuses nothing Pinocchio reads: it
    refused go2's and tiago_pro's visuals (material name="", which urdfdom takes)."""
    import importlib.metadata
    import os

    import pinocchio as pin

    from pmstiff.core.description.urdf_check import check_urdf
    share = Path(importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share"))
    files = sorted((share / "example-robot-data" / "robots").rglob("*.urdf"))
    assert len(files) > 30
    read = 0
    saved, null = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        for f in files:
            text = f.read_text(encoding="utf-8")
            os.dup2(null, 2)                                # urdfdom's own lines, for the files it refuses
            try:
                pin.buildModelFromXML(text)
            except Exception:                               # Pinocchio refuses it too: nothing to hold
                continue
            finally:
                os.dup2(saved, 2)
            check_urdf(text, str(f))
            read += 1
    finally:
        os.close(null)
        os.close(saved)
    assert read > 30


_TINY = ('<robot name="r"{attrs}>{materials}<link name="a"/><link name="b"/><joint name="j" type="revolute">'
         '<parent link="a"/><child link="b"/><origin xyz="{xyz}"/><axis xyz="0 0 1"/>'
         '<limit lower="-1" upper="1" effort="{effort}" velocity="1"/></joint></robot>')


@pytest.mark.parametrize("change", [
    {"attrs": ' xmlns="http://www.ros.org"'},                              # a default namespace: read
    {"attrs": ' version="1.0"'},
    {"materials": '<xacro:property name="a" value="1"/>'},                # xacro's leftover, undeclared
    {"attrs": ' xacro:version="1"'},
    {"materials": '<material name="m"><color rgba="1 0 0 1"/></material>'},
    {"attrs": ' version="2.0"'},                                           # refused by urdfdom
    {"effort": "1 "},                                                      # a trailing space
    {"effort": "\u0661"},                                                  # an Arabic-Indic digit
    {"xyz": "0\t0 0"},                                                     # a tab is not a separator
    {"xyz": "0&#9;0 0"},
    {"materials": '<material name="m"/><material name="m"/>'},            # defined twice
    {"materials": '<material name="m"><color rgba="red"/></material>'},
])
def test_the_urdf_check_agrees_with_pinocchio(change):
    """What the Python check refuses is what urdfdom refuses (and prints its own lines for), and the other way
    round (found by a hostile sweep: a default namespace was refused; trailing spaces, non-ASCII digits, tabs,
    twice-defined materials and a version 2.0 passed to urdfdom's lines)."""
    import os

    import pinocchio as pin

    from pmstiff.core.description.urdf_check import check_urdf
    text = _TINY.format(**{"attrs": "", "materials": "", "xyz": "0 0 0", "effort": "1", **change})
    saved, null = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 2)
    try:
        pin.buildModelFromXML(text)
        pinocchio_reads = True
    except Exception:
        pinocchio_reads = False
    finally:
        os.dup2(saved, 2)
        os.close(null)
        os.close(saved)
    try:
        check_urdf(text, "t.urdf")
        refused = None
    except InputError as exc:
        refused = str(exc)
    if "rgba" in change.get("materials", "") and "red" in change["materials"]:
        assert refused and "rgba" in refused                               # urdfdom logs and drops it
    else:
        assert (refused is None) == pinocchio_reads, refused


def test_a_namespaced_or_xacro_marked_urdf_builds_the_machine_it_describes():
    """A default xmlns on <robot> and an undeclared xacro prefix: urdfdom reads both; so does pmstiff, to the
    same machine (the check refused both; the model's own parse too)."""
    from tests.support import five_bar
    urdf, yaml = five_bar.texts()
    plain = pmstiff.Mechanism.from_texts(urdf, yaml)
    for marked in (urdf.replace('<robot name="five_bar">', '<robot name="five_bar" xmlns="http://www.ros.org">'),
                   urdf.replace('<link name="base"/>', '<link name="base"/><xacro:property name="l" value="1"/>')):
        m = pmstiff.Mechanism.from_texts(marked, yaml)
        assert np.array_equal(m.home, plain.home)
        assert np.allclose(m.stiffness(m.home), plain.stiffness(plain.home), rtol=1e-14, atol=0)
