"""The generated URDF and its closures sidecar: files, names, frames, limits.

Frame placements are checked with two independent URDF readers (Pinocchio and
yourdfpy) and against the closed-form kinematics.
"""

from __future__ import annotations

import importlib.metadata
import io
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
import yourdfpy

from pmstiff.errors import DesignError
from pmstiff.machines.upr_pru import urdf
from pmstiff.machines.upr_pru.design import Design
from pmstiff.machines.upr_pru.kinematics import JOINTS, LIMBS, assemble, random_reachable_poses

REPO_URDF = Path(__file__).resolve().parents[2] / "urdf"
EXPECTED_NAMES = [
    "upr1_u1", "upr1_u2", "upr1_p", "upr1_r", "upr2_u1", "upr2_u2", "upr2_p", "upr2_r",
    "pru3_p", "pru3_r", "pru3_u1", "pru3_u2", "pru4_p", "pru4_r", "pru4_u1", "pru4_u2",
]
# (URDF type, axis in the joint frame) of each joint kind.
EXPECTED_KIND = {
    ("upr", "u1"): ("revolute", (0, 1, 0)), ("upr", "u2"): ("revolute", (1, 0, 0)),
    ("upr", "p"): ("prismatic", (0, 0, 1)), ("upr", "r"): ("revolute", (1, 0, 0)),
    ("pru", "p"): ("prismatic", (0, 0, 1)), ("pru", "r"): ("revolute", (0, 1, 0)),
    ("pru", "u1"): ("revolute", (0, 1, 0)), ("pru", "u2"): ("revolute", (1, 0, 0)),
}
PIN_SHORTNAME = {("revolute", (0, 1, 0)): "JointModelRY", ("revolute", (1, 0, 0)): "JointModelRX",
                 ("prismatic", (0, 0, 1)): "JointModelPZ"}


@pytest.fixture(scope="module")
def texts():
    return urdf.generate(Design())


@pytest.fixture(scope="module")
def model(texts):
    return pin.buildModelFromXML(texts[0])


def test_checked_in_files_equal_regenerated(texts):
    assert (REPO_URDF / urdf.URDF_NAME).read_bytes() == texts[0].encode("utf-8")
    assert (REPO_URDF / urdf.CLOSURES_NAME).read_bytes() == texts[1].encode("utf-8")


def test_write_round_trips(tmp_path):
    design = Design.prototype()
    paths = urdf.write(design, tmp_path / "out")
    assert [p.name for p in paths] == ["2upr2pru.urdf", "2upr2pru.closures.yaml"]
    assert tuple(p.read_text(encoding="utf-8") for p in paths) == urdf.generate(design)


def test_joint_names_types_axes_in_xml(texts):
    root = ET.fromstring(texts[0])
    movable = [j for j in root.iter("joint") if j.get("type") != "fixed"]
    assert [j.get("name") for j in movable] == EXPECTED_NAMES
    for j in movable:
        limb, kind = j.get("name").split("_")
        axis = tuple(float(c) for c in j.find("axis").get("xyz").split())
        assert (j.get("type"), axis) == EXPECTED_KIND[(limb[:3], kind)]


def test_pinocchio_model_names_counts_kinds(model):
    assert (model.nq, model.nv, model.njoints) == (16, 16, 17)
    assert list(model.names)[1:] == EXPECTED_NAMES
    for jid, name in enumerate(EXPECTED_NAMES, start=1):
        limb, kind = name.split("_")
        assert model.joints[jid].shortname() == PIN_SHORTNAME[EXPECTED_KIND[(limb[:3], kind)]]
        assert model.joints[jid].idx_q == jid - 1 == model.joints[jid].idx_v
    assert urdf.joint_names() == EXPECTED_NAMES


def test_joint_origins_match_design(model):
    design = Design()
    expected = {"upr1_u1": (0, -design.l2, 0), "upr2_u1": (0, design.l2, 0),
                "pru3_p": (-design.l4, 0, 0), "pru4_p": (design.l4, 0, 0),
                "pru3_u1": (0, 0, design.l), "pru4_u1": (0, 0, design.l)}
    for name, xyz in expected.items():
        M = model.jointPlacements[model.getJointId(name)]
        np.testing.assert_array_equal(M.translation, xyz)
        np.testing.assert_array_equal(M.rotation, np.eye(3))
    tips = {"upr1_tip": (0, design.l1, 0), "upr2_tip": (0, -design.l1, 0),
            "pru3_tip": (design.l3, 0, 0), "pru4_tip": (-design.l3, 0, 0)}
    for name, xyz in tips.items():
        frame = model.frames[model.getFrameId(name)]
        assert model.names[frame.parentJoint] == name[:4] + ("_r" if name.startswith("upr") else "_u2")
        np.testing.assert_array_equal(frame.placement.translation, xyz)


def frames_agree(urdf_text: str, model: pin.Model, configs: list[dict], frames: list[str]) -> float:
    """Largest difference of yourdfpy's and Pinocchio's frame poses over ``configs``."""
    # bytes: lxml refuses a str that carries an encoding declaration
    robot = yourdfpy.URDF.load(io.BytesIO(urdf_text.encode()), load_meshes=False,
                               build_collision_scene_graph=False, load_collision_meshes=False)
    data = model.createData()
    worst = 0.0
    for cfg in configs:
        q = np.zeros(model.nq)
        for name, value in cfg.items():
            q[model.joints[model.getJointId(name)].idx_q] = value
        pin.framesForwardKinematics(model, data, q)
        robot.update_cfg(cfg)
        for frame in frames:
            worst = max(worst, np.abs(robot.get_transform(frame)
                                      - data.oMf[model.getFrameId(frame)].homogeneous).max())
    return worst


def test_yourdfpy_and_pinocchio_agree_on_frames(texts, model):
    design = Design()
    z, beta, gamma = random_reachable_poses(design, 12, seed=3)
    joints = assemble(design, z, beta, gamma).joints.reshape(-1, 16)
    configs = [dict(zip(EXPECTED_NAMES, row)) for row in joints]
    frames = ["platform"] + [f"{limb}_{end}" for limb in LIMBS for end in ("tip", "A", "B")]
    assert frames_agree(texts[0], model, configs, frames) < 1e-12


def test_comparison_harness_on_example_robot_data_ur5():
    # The same harness on a third-party URDF: guards against a comparison that
    # would pass by construction (e.g. a wrong name-to-index mapping).
    robots = Path(importlib.metadata.distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots"))
    text = (robots / "ur_description/urdf/ur5_robot.urdf").read_text()
    ur5 = pin.buildModelFromXML(text)
    names = list(ur5.names)[1:]
    assert names[0] == "shoulder_pan_joint" and ur5.nq == 6
    rng = np.random.default_rng(0)
    configs = [dict(zip(names, rng.uniform(-np.pi, np.pi, 6))) for _ in range(5)]
    assert frames_agree(text, ur5, configs, ["ee_link", "wrist_3_link", "forearm_link"]) < 1e-12
    # and it does see a wrong mapping: reversed joint values on one side only
    reversed_cfgs = [dict(zip(names, list(c.values())[::-1])) for c in configs]
    robot = yourdfpy.URDF.load(io.BytesIO(text.encode()), load_meshes=False,
                               build_collision_scene_graph=False, load_collision_meshes=False)
    robot.update_cfg(reversed_cfgs[0])
    data = ur5.createData()
    pin.framesForwardKinematics(ur5, data, np.array(list(configs[0].values())))
    assert np.abs(robot.get_transform("ee_link") - data.oMf[ur5.getFrameId("ee_link")].homogeneous).max() > 1e-3


def test_closures_yaml(texts, model):
    design = Design()
    doc = yaml.safe_load(texts[1])
    assert doc["closed_loop"] == [["platform", "upr2_tip"], ["platform", "pru3_tip"], ["platform", "pru4_tip"]]
    assert doc["type"] == ["6D", "6D", "6D"]
    assert doc["actuated"] == ["upr1_p", "upr2_p", "pru3_p", "pru4_p"]
    assert list(doc["flexible_links"]) == list(LIMBS)
    for limb in LIMBS:
        entry = doc["flexible_links"][limb]
        assert (entry["from"], entry["to"], entry["tip"]) == (f"{limb}_B", f"{limb}_A", f"{limb}_tip")
        assert entry["joints"] == [f"{limb}_{j}" for j in JOINTS[limb]]
        assert entry["section"] == {"shape": "solid_circle", "d": design.d,
                                    "shear_coefficient": design.k_shear}
        assert entry["material"] == {"E": design.E, "G": design.G, "nu": design.nu, "density": 7850.0}
        for key in ("from", "to", "tip"):
            assert model.existFrame(entry[key])
    assert doc["design"] == design.to_dict()
    assert Design(**{**doc["design"], "z_range": tuple(doc["design"]["z_range"])}) == design


def test_yaml_floats_stay_floats():
    # PyYAML (YAML 1.1) reads "1e-05" as a string: the writer must add a dot
    # (E above 1e13 Pa is refused by Design, so the large case is its top, 1e13.)
    design = Design(E=1e13, d=2e-5)
    doc = yaml.safe_load(urdf.generate(design)[1])
    assert doc["design"]["E"] == 1e13 and isinstance(doc["design"]["E"], float)
    assert doc["design"]["d"] == 2e-5 and isinstance(doc["design"]["d"], float)
    assert doc["flexible_links"]["pru3"]["section"]["d"] == 2e-5


def test_unreachable_design_is_refused():
    with pytest.raises(DesignError, match="no reachable pose"):
        urdf.generate(Design(l=0.1))


def test_link_end_frames_at_joint_points(model):
    design = Design()
    z, beta, gamma = random_reachable_poses(design, 10, seed=5)
    asm = assemble(design, z, beta, gamma)
    data = model.createData()
    for n, q in enumerate(asm.joints.reshape(-1, 16)):
        pin.framesForwardKinematics(model, data, q)
        for k, limb in enumerate(LIMBS):
            np.testing.assert_allclose(data.oMf[model.getFrameId(f"{limb}_A")].translation, asm.A[n, k], atol=1e-12)
            np.testing.assert_allclose(data.oMf[model.getFrameId(f"{limb}_B")].translation, asm.B[n, k], atol=1e-12)
            # the base-side frame's z axis runs along the link, B to A
            axis = data.oMf[model.getFrameId(f"{limb}_B")].rotation[:, 2]
            link = asm.A[n, k] - asm.B[n, k]
            np.testing.assert_allclose(axis, link / np.linalg.norm(link), atol=1e-12)


@pytest.mark.parametrize("design", [Design(), Design.prototype()], ids=["table1", "prototype"])
def test_joint_limits_hold_reachable_poses(design):
    model = pin.buildModelFromXML(urdf.generate(design)[0])
    z, beta, gamma = random_reachable_poses(design, 3000, seed=11)
    # the box corners and edges, where extremes sit
    corners = np.stack(np.meshgrid(design.z_range, [-design.beta_limit, 0, design.beta_limit],
                                   [-design.gamma_limit, 0, design.gamma_limit]), -1).reshape(-1, 3)
    asm = assemble(design, np.r_[z, corners[:, 0]], np.r_[beta, corners[:, 1]],
                   np.r_[gamma, corners[:, 2]], on_unreachable="nan")
    q = asm.joints[asm.reachable].reshape(-1, 16)
    assert len(q) > 3000
    assert (q >= model.lowerPositionLimit).all() and (q <= model.upperPositionLimit).all()
    # and not vacuous: random samples miss the steep edge of reach, so allow 50 %
    span = model.upperPositionLimit - model.lowerPositionLimit
    assert (span < 1.5 * (q.max(0) - q.min(0)) + 0.01).all()


def test_visual_geometry_parses(texts, model):
    geom = pin.buildGeomFromUrdfString(model, texts[0], pin.GeometryType.VISUAL)
    names = {g.name for g in geom.geometryObjects}
    # one cylinder + piston per UPR, a link cylinder per PRU, platform plate, rails
    assert {"upr1_B_0", "upr1_piston_0", "pru3_B_0", "platform_0", "pru4_mount_0"} <= names
    assert geom.ngeoms == 19
