"""The machine gallery: every generated description passes check_urdf, loads in Pinocchio and
yourdfpy, closes its loops at home, shows its mobility, and its closed-form inverse kinematics
agrees with the engine's closed-loop assembly. 6-UPS and 3-RPS stiffness against SPEC's closed forms."""

from __future__ import annotations

import importlib.util
import io
import math
import subprocess

import numpy as np
import pinocchio as pin
import pytest
import yaml

from pmstiff.core.mechanism import Mechanism
from pmstiff.errors import DesignError, InputError, UnreachablePoseError
from pmstiff.machines import gallery
from tests.support import need, require_binary

NAMES = gallery.names()
#: machine → (task coordinates of the table in issue 11, mobility with the actuators free)
EXPECTED = {"2upr-2pru": (("z", "ry", "rx"), 3), "6-ups": (("x", "y", "z", "rx", "ry", "rz"), 6),
            "3-rps": (("z", "rx", "ry"), 3), "3-prs": (("z", "rx", "ry"), 3), "tricept": (("x", "y", "z"), 3),
            "exechon": (("z", "rx", "ry"), 3), "delta": (("x", "y", "z"), 3)}
#: half-width of the random poses about home: lengths (m), angles (rad)
SPAN = {"2upr-2pru": (0.08, 0.4), "6-ups": (0.2, 0.15), "3-rps": (0.08, 0.35), "3-prs": (0.08, 0.35),
        "tricept": (0.15, 0.0), "exechon": (0.1, 0.25), "delta": (0.25, 0.0)}


@pytest.fixture(scope="module")
def texts():
    return {name: gallery.files(name) for name in NAMES}


@pytest.fixture(scope="module")
def mechanisms(texts):
    return {name: Mechanism.from_texts(*texts[name], source=name) for name in NAMES}


def random_poses(name: str, count: int, seed: int = 0) -> list[dict[str, float]]:
    mod = gallery.machine(name)
    home, (lin, ang) = mod.home_task(mod.Params()), SPAN[name]
    rng = np.random.default_rng(seed)
    return [{k: v + rng.uniform(-1, 1) * (ang if k.startswith("r") else lin) for k, v in home.items()}
            for _ in range(count)]


def home_q(model: pin.Model, home: dict) -> np.ndarray:
    q = pin.neutral(model)
    for name, value in home.items():
        q[model.joints[model.getJointId(name)].idx_q] = value
    return q


# -- the files -----------------------------------------------------------------------------------
def test_names_are_the_issue_table():
    assert NAMES == ("2upr-2pru", "6-ups", "3-rps", "3-prs", "tricept", "exechon", "delta")
    assert set(EXPECTED) == set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_check_urdf_passes(name, texts, tmp_path):
    exe = require_binary("check_urdf", "install liburdfdom-tools (Debian)")
    path = tmp_path / f"{name}.urdf"
    path.write_text(texts[name][0])
    run = subprocess.run([exe, str(path)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "Successfully Parsed XML" in run.stdout


@pytest.mark.parametrize("name", NAMES)
def test_loads_in_yourdfpy_and_pinocchio(name, texts):
    import yourdfpy
    urdf_text, yaml_text = texts[name]
    robot = yourdfpy.URDF.load(io.StringIO(urdf_text), load_meshes=False, build_scene_graph=True)
    assert robot.validate()
    model = pin.buildModelFromXML(urdf_text)
    side = yaml.safe_load(yaml_text)
    movable = [j.name for j in robot.robot.joints if j.type != "fixed"]
    assert sorted(movable) == sorted(model.names[1:])
    assert set(side["home"]) <= set(movable)
    for a, b in side["closed_loop"]:
        assert model.existFrame(a) and model.existFrame(b), (a, b)
    assert model.existFrame(side["platform"])


@pytest.mark.parametrize("name", NAMES)
def test_frames_meet_at_closures_at_home(name, texts):
    """Pinocchio alone (not the engine): the home values of the YAML close every loop."""
    urdf_text, yaml_text = texts[name]
    side = yaml.safe_load(yaml_text)
    model = pin.buildModelFromXML(urdf_text)
    data = model.createData()
    pin.framesForwardKinematics(model, data, home_q(model, side["home"]))
    types = side.get("type", ["6d"] * len(side["closed_loop"]))
    worst = 0.0
    for (a, b), kind in zip(side["closed_loop"], types):
        Ma, Mb = data.oMf[model.getFrameId(a)], data.oMf[model.getFrameId(b)]
        worst = max(worst, np.abs(Ma.translation - Mb.translation).max())
        if kind.lower() == "6d":
            worst = max(worst, np.abs(Ma.rotation - Mb.rotation).max())
    assert worst < 1e-12


@pytest.mark.parametrize("name", NAMES)
def test_deterministic_text(name, texts):
    assert gallery.files(name) == texts[name]


def test_write_then_load(tmp_path):
    for name in ("3-prs", "2upr-2pru"):
        urdf_path, yaml_path = gallery.write(name, tmp_path / name)
        assert urdf_path.read_text() == gallery.files(name)[0]
        m = Mechanism.load(yaml_path)
        assert m.actuators == gallery.machine(name).ACTUATORS
    assert sorted(p.name for p in (tmp_path / "3-prs").iterdir()) == ["3-prs.urdf", "3-prs.yaml"]
    from_file = gallery.resolve(tmp_path / "3-prs" / "3-prs.yaml")
    assert from_file.actuators == gallery.resolve("3-prs").actuators
    with pytest.raises(InputError, match="gallery id"):
        gallery.resolve(tmp_path / "missing.yaml")
    with pytest.raises(InputError, match="apply to gallery ids only"):
        gallery.resolve(tmp_path / "3-prs" / "3-prs.yaml", d=0.04)


# -- the engine: mobility, FK∘IK, task round trip ---------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_mobility_free_and_locked(name, mechanisms):
    m = mechanisms[name]
    mob = m.mobility(m.home)
    assert (mob.free, mob.locked) == (EXPECTED[name][1], 0)
    assert m.task_coordinates == EXPECTED[name][0]
    assert len(m.actuators) == len(gallery.machine(name).ACTUATORS)


@pytest.mark.parametrize("name", NAMES)
def test_forward_of_inverse_kinematics(name, mechanisms):
    """assemble(actuators=IK(pose)) returns the pose's task values: the generator's closed form
    against the engine's Gauss-Newton on the Pinocchio closures."""
    m, mod = mechanisms[name], gallery.machine(name)
    for pose in random_poses(name, 4):
        q = m.assemble(actuators=mod.inverse_kinematics(mod.Params(), pose))
        assert m.closure_residual(q) < 1e-12
        got = m.task_values(q)
        assert max(abs(got[k] - pose[k]) for k in pose) < 1e-9, (pose, got)


@pytest.mark.parametrize("name", NAMES)
def test_task_coordinates_round_trip(name, mechanisms):
    """assemble(task=pose) gives back the pose and the closed-form actuator values: the task
    coordinates named are independent (the assembly would not converge otherwise)."""
    m, mod = mechanisms[name], gallery.machine(name)
    for pose in random_poses(name, 3, seed=1):
        q = m.assemble(task=pose)
        assert m.closure_residual(q) < 1e-12
        assert max(abs(m.task_values(q)[k] - pose[k]) for k in pose) < 1e-9
        np.testing.assert_allclose(m.actuator_values(q), mod.inverse_kinematics(mod.Params(), pose),
                                   rtol=0, atol=1e-9)


def test_delta_platform_only_translates(mechanisms):
    m = mechanisms["delta"]
    for pose in random_poses("delta", 3, seed=2):
        R = m.placement(m.assemble(task=pose), "platform").rotation
        assert np.abs(R - np.eye(3)).max() < 1e-10


def test_radial_legs_stay_in_their_planes():
    """3-RPS/3-PRS parasitic motion: each S centre on its leg's radial plane (t_i·s_i = 0)."""
    for name in ("3-rps", "3-prs"):
        mod = gallery.machine(name)
        p = mod.Params()
        poses = random_poses(name, 50, seed=3)
        R, o = mod.platform_pose(p, {k: np.array([q[k] for q in poses]) for k in mod.TASK})
        base, top = mod.joint_points(p)
        s = o[:, None, :] + np.einsum("nij,kj->nki", R, top)
        t = np.cross([0.0, 0.0, 1.0], base)
        assert np.abs(np.einsum("nki,ki->nk", s, t)).max() < 1e-14


# -- stiffness against SPEC's closed forms ---------------------------------------------------------
def _need_stiffness():
    if importlib.util.find_spec("pmstiff.core.stiffness.cartesian") is None:
        need("the engine's stiffness (pmstiff.core.stiffness.cartesian) is not merged yet")


def _line(point, direction, o):
    n = np.asarray(direction, float) / np.linalg.norm(direction)
    return np.concatenate([n, np.cross(point - o, n)])


@pytest.mark.parametrize("name", NAMES)
def test_stiffness_symmetric_positive_definite(name, mechanisms):
    _need_stiffness()
    m = mechanisms[name]
    for pose in random_poses(name, 2, seed=4):
        K = m.stiffness(m.assemble(task=pose))
        assert np.abs(K - K.T).max() <= 1e-9 * np.abs(K).max()
        assert np.linalg.eigvalsh((K + K.T) / 2).min() > 0


@pytest.mark.parametrize("name", [n for n in NAMES if n != "delta"])
def test_screw_view_agrees_with_energy(name, mechanisms):
    """Serial limbs: K_M = Σ W·C⁻¹·Wᵀ from limb_wrenches equals the energy method's K_M."""
    _need_stiffness()
    m = mechanisms[name]
    q = m.assemble(task=random_poses(name, 1, seed=7)[0])
    K = m.stiffness(q)
    Ks = sum(limb.W @ np.linalg.solve(limb.C, limb.W.T) for limb in m.limb_wrenches(q))
    assert np.abs(Ks - K).max() < 1e-9 * np.abs(K).max()


def test_delta_has_no_serial_limb_view(mechanisms):
    """The Delta's forearms are sub-loops: the screw view refuses, naming the shared joints."""
    _need_stiffness()
    with pytest.raises(InputError, match="share joints"):
        mechanisms["delta"].limb_wrenches(mechanisms["delta"].home)


@pytest.mark.parametrize("scale, k_act", [(1.0, None), (0.2, None), (1.0, 2.0e8)])
def test_6ups_stiffness_closed_form(mechanisms, scale, k_act):
    """K = Σ (E·A/L)·w·wᵀ, w the leg's unit line through the S centre (SPEC, closed forms); also
    for the machining-hexapod size (scale 0.2), and with compliant actuators: each leg's axial
    compliance gains exactly the series term 1/k."""
    _need_stiffness()
    mod = gallery.machine("6-ups")
    m = mechanisms["6-ups"] if (scale, k_act) == (1.0, None) else \
        gallery.build("6-ups", scale=scale, actuator_stiffness=k_act)
    p = mod.Params(scale=scale, actuator_stiffness=k_act)
    series = 0.0 if k_act is None else 1 / k_act
    base, top = mod.joint_points(p)
    EA = p.E * math.pi * p.d**2 / 4
    for pose in random_poses("6-ups", 5, seed=5):
        pose = {k: v * scale if k in "xyz" else v for k, v in pose.items()}
        q = m.assemble(task=pose)
        M = m.placement(q, "platform")
        s = M.translation + top @ M.rotation.T
        K = sum(np.outer(w, w) / (np.linalg.norm(s[i] - base[i]) / EA + series)
                for i in range(6) for w in [_line(s[i], s[i] - base[i], M.translation)])
        np.testing.assert_allclose(m.stiffness(q), K, rtol=1e-9, atol=1e-9 * np.abs(K).max())


@pytest.mark.parametrize("k_act", [None, 5.0e7])
def test_3rps_stiffness_closed_form(mechanisms, k_act):
    """Each leg: its axial line with E·A/L (in series with a compliant actuator's 1/k), and the line
    through the S centre parallel to the R axis with 1/(L³/3EI + L/kGA), Cowper's k (SPEC)."""
    _need_stiffness()
    mod = gallery.machine("3-rps")
    m = mechanisms["3-rps"] if k_act is None else gallery.build("3-rps", actuator_stiffness=k_act)
    p = mod.Params(actuator_stiffness=k_act)
    series = 0.0 if k_act is None else 1 / k_act
    base, top = mod.joint_points(p)
    A, I = math.pi * p.d**2 / 4, math.pi * p.d**4 / 64
    G, k = p.E / (2 * (1 + p.nu)), 6 * (1 + p.nu) / (7 + 6 * p.nu)
    axes = np.cross([0.0, 0.0, 1.0], base)
    for pose in random_poses("3-rps", 5, seed=6):
        q = m.assemble(task=pose)
        M = m.placement(q, "platform")
        s = M.translation + top @ M.rotation.T
        K = np.zeros((6, 6))
        for i in range(3):
            L = np.linalg.norm(s[i] - base[i])
            wa, wb = _line(s[i], s[i] - base[i], M.translation), _line(s[i], axes[i], M.translation)
            K += np.outer(wa, wa) / (L / (p.E * A) + series) + np.outer(wb, wb) / (L**3 / (3 * p.E * I)
                                                                                 + L / (k * G * A))
        np.testing.assert_allclose(m.stiffness(q), K, rtol=1e-9, atol=1e-9 * np.abs(K).max())


# -- the API's errors -------------------------------------------------------------------------------
def test_unknown_machine_and_parameter_are_named():
    with pytest.raises(InputError, match=r"'hexapod'.*6-ups"):
        gallery.build("hexapod")
    with pytest.raises(InputError, match=r"'radius'.*base_radius"):
        gallery.files("3-rps", radius=0.3)
    with pytest.raises(DesignError, match=r"d_rod = -0.05"):
        gallery.files("delta", d_rod=-0.05)
    with pytest.raises(InputError, match=r"d=0.04"):
        gallery.parse_params("3-rps", ["d"])
    assert gallery.parse_params("6-ups", ["d=0.04", "demo_sections=true", "actuator_stiffness=2e8"]) == \
        {"d": 0.04, "demo_sections": True, "actuator_stiffness": 2e8}
    with pytest.raises(DesignError, match="actuator_stiffness = -1"):
        gallery.files("3-rps", actuator_stiffness=-1.0)


def test_parameters_change_the_machine():
    small = gallery.build("6-ups", scale=0.2, demo_sections=True)
    assert small.task_values(small.home)["z"] == pytest.approx(0.4, abs=1e-12)
    assert [mb.name for mb in small.members] == [f"leg{i}" for i in range(1, 7)]
    with pytest.raises(UnreachablePoseError, match="arm1"):
        gallery.machine("delta").inverse_kinematics(gallery.machine("delta").Params(),
                                                    {"x": 0.0, "y": 0.0, "z": -3.0})


def test_exechon_worked_example():
    """Zoppi, Zlatanov & Molfino (DETC2010-28668): spindle point (0.02, 0.7, 1.02) m in their frame
    (ours turned by 90° about z: (−0.7, 0.02, 1.02)) gives strokes 0.9122, 1.492, 1.633 m. In this
    generator's reading leg B's length and the difference C − A (free of the strokes' origin) match
    to the printed digits."""
    from scipy.optimize import fsolve
    mod = gallery.machine("exechon")
    p = mod.Params()
    target = np.array([-0.7, 0.02, 1.02])

    def spindle(u):
        return mod.points(p, *mod.platform_pose(p, dict(zip(mod.TASK, u))))["S"] - target

    u = fsolve(spindle, [1.1, 0.0, 0.0], xtol=1e-12)
    assert np.abs(spindle(u)).max() < 1e-10
    qa, qb, qc = mod.inverse_kinematics(p, dict(zip(mod.TASK, u)))
    assert qb == pytest.approx(1.492, abs=5e-4)
    assert qc - qa == pytest.approx(1.633 - 0.9122, abs=5e-4)
