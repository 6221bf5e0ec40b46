"""Valid input that looks like a unit slip warns once, naming the file or option (issue 16, section 2)."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from pmstiff import Mechanism, gallery
from pmstiff.cli import main
from pmstiff.errors import PmStiffWarning
from tests.support import quiet

WRENCH = "0,0,-1000,0,0,0"


def _warnings(call):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = call()
    return result, [str(w.message) for w in caught if issubclass(w.category, PmStiffWarning)]


@pytest.fixture
def rps(tmp_path):
    return gallery.write("3-rps", tmp_path / "rps")


def test_the_gallery_and_its_files_do_not_warn(rps):
    for name in gallery.names():
        _, got = _warnings(lambda: gallery.build(name))
        assert got == [], name
    _, got = _warnings(lambda: Mechanism.load(rps[1]))
    assert got == []


def test_a_urdf_written_in_mm_warns_naming_the_urdf(rps, capsys):
    urdf_path, yaml_path = rps

    def scale(m):
        return 'xyz="' + " ".join(f"{1e3 * float(v):g}" for v in m.group(1).split()) + '"'

    mm = re.sub(r'xyz="([^"]*)"', scale, urdf_path.read_text())
    urdf_path.write_text(mm)
    offsets = {name: np.linalg.norm([float(v) for v in xyz.split()])
               for name, xyz in re.findall(r'<joint name="([^"]*)".*?<origin xyz="([^"]*)"', mm, re.S)}
    far = max(offsets.values())
    assert far > 100
    _, got = _warnings(lambda: Mechanism.load(yaml_path))
    assert len(got) == 1 and got[0].startswith(f"{urdf_path}: ") and "URDF written in mm" in got[0]
    assert any(f"joint {n!r} is {far:g} m from its parent link" in got[0]
               for n, v in offsets.items() if np.isclose(v, far, rtol=1e-12))
    main(["check", str(yaml_path)])
    err = capsys.readouterr().err.splitlines()
    assert [line for line in err if line.startswith("pmstiff: warning:")] == [f"pmstiff: warning: {got[0]}"]


def test_a_section_larger_than_its_member_warns_naming_the_member(rps, capsys):
    import yourdfpy
    urdf_path, yaml_path = rps
    yaml_path.write_text(yaml_path.read_text().replace("rod: {shape: solid_circle, d: 0.05}",
                                                       "rod: {shape: solid_circle, d: 12}"))
    _, got = _warnings(lambda: Mechanism.load(yaml_path))
    assert len(got) == 3 and all(g.startswith(f"{yaml_path}: member 'leg") for g in got)
    # The member's length at the start configuration, by yourdfpy from the URDF (not by Pinocchio).
    robot = yourdfpy.URDF.load(str(urdf_path), load_meshes=False)
    home = dict(_warnings(lambda: Mechanism.load(yaml_path))[0].description.home)
    robot.update_cfg({k: v for k, v in home.items() if k in robot.actuated_joint_names})
    length = np.linalg.norm(robot.get_transform("leg1_tip", "leg1_lower")[:3, 3])
    assert f"member 'leg1': its section is 12 m across, more than the member's length {length:g} m" in got[0]
    assert main(["check", str(yaml_path)]) == 0
    err = capsys.readouterr().err
    assert err.count("pmstiff: warning:") == 3 and "12 m across" in err


def test_task_in_metres_on_the_command_line_warns(capsys):
    assert main(["deform", "--machine", "3-rps", "--task", "z=650,rx=0,ry=0", "--wrench", WRENCH]) == 0
    assert quiet(capsys.readouterr().err) == ""
    assert main(["deform", "--machine", "3-rps", "--task", "z=0.65,rx=5,ry=0", "--wrench", WRENCH]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0] == ("pmstiff: warning: --task z=0.65,rx=5,ry=0: z = 0.65 mm is under 1 mm: the command line "
                      "takes mm (for those values in m, write --task z=650,rx=5,ry=0)")
    # and the platform 0.65 mm above the base puts the legs under their stroke (its URDF limits)
    assert len(err) == 2 and err[1].startswith("pmstiff: warning: 3-RPS: the configuration puts a joint "
                                               "past its URDF limits, joint leg")
    # in the command line's units: the stroke [263.059, 1183.77] mm of the gallery's legs (it said m)
    assert re.search(r"at [\d.]+ mm, outside its limits \[263\.059, 1183\.77\] mm", err[1]), err[1]


def test_task_far_from_home_on_the_command_line_says_how_far(capsys):
    """z = 650 000 mm (a slip for 650 mm): the 3-RPS's legs reach it (strokes not enforced), in at most
    MAX_STEPS steps from home (it took 10 000 steps of 0.1 machine sizes, half a minute); the line says
    how far that is from home, and the leg past its stroke."""
    assert main(["deform", "--machine", "3-rps", "--task", "z=650000,rx=0,ry=0", "--wrench", WRENCH]) == 0
    out, err = capsys.readouterr()
    m = gallery.build("3-rps")
    home_z = m.task_values(m.home)["z"]
    assert "pose: z = 650000 mm" in out
    assert f"the position is {abs(650000 - 1e3 * home_z):.4g} mm from the home pose's (z = {1e3 * home_z:.4g} mm)" in err
    assert "joint leg1_p at 650000 mm, outside its limits" in err
    from pmstiff.cli.machine import task_doubt
    assert task_doubt(m, {"z": 0.65, "rx": 0.0, "ry": 0.0}) is None
    assert task_doubt(m, {"z": 0.0, "rx": 0.1, "ry": 0.0}) is None            # zero is a position, not a slip


def test_home_and_actuator_values_in_degrees_or_mm_warn():
    """A five-bar's home angles typed in degrees assembled another configuration without a word (x = 210.6 mm
    instead of 20 mm); actuator angles in degrees too."""
    from tests.support import five_bar
    urdf, yaml = five_bar.texts()
    start = yaml.index("home: {") + len("home: {")
    end = yaml.index("}", start)
    pairs = [p.split(": ") for p in yaml[start:end].split(", ")]
    in_degrees = ", ".join(f"{k}: {np.degrees(float(v)):.6e}" for k, v in pairs)
    _, told = _warnings(lambda: Mechanism.from_texts(urdf, yaml[:start] + in_degrees + yaml[end:]))
    act1 = float(f"{np.degrees(float(dict(pairs)['act1'])):.6e}")
    home = [t for t in told if "key home:" in t]
    assert len(home) == 1 and re.search(rf"key home: act1 = {act1:g}, b1 = .*, p2 = .* rad, past 2π: .* in rad "
                                        r"\(in degrees\?\)", home[0]), told
    m = Mechanism.from_texts(urdf, yaml)
    _, told = _warnings(lambda: m.assemble(actuators=np.degrees(m.actuator_values(m.home))))
    acts = [t for t in told if t.startswith(f"{m.name}: actuator act1 = ")]
    assert len(acts) == 1 and ", act2 = " in acts[0] and "more than a full turn" in acts[0] and "in degrees?" in acts[0]
    _, told = _warnings(lambda: m.assemble(actuators=m.actuator_values(m.home)))
    assert not told                                                    # radians: no warning


def test_a_continuous_joints_home_in_degrees_warns_too():
    """A continuous joint (cos, sin in q: two coordinates) was skipped by the home check."""
    from tests.support import five_bar
    urdf, yaml = five_bar.texts()
    urdf = urdf.replace('<joint name="p2" type="revolute">', '<joint name="p2" type="continuous">')
    start = yaml.index("p2: ") + len("p2: ")
    end = yaml.index("}", start)
    _, told = _warnings(lambda: Mechanism.from_texts(urdf, yaml[:start] + "90.0" + yaml[end:]))
    assert [t for t in told if re.search(r"key home: p2 = 90 rad, past 2π", t)], told
