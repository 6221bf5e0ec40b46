"""A sweep of bad input: every command and option class ends in exit 2 with one error line
(or exit 0 with finite output), and the API raises the PmStiffError family, never a
numpy/OS error, a silent NaN or an all-NaN matrix."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pmstiff import Design
from pmstiff.cli.entry import main
from pmstiff.errors import PmStiffWarning
from tests.support import quiet

POSE = ["--z", "600", "--beta", "10", "--gamma", "5"]
W = ["--wrench", "100,100,100,100,100,100"]


@pytest.fixture
def files(tmp_path, monkeypatch):
    """A working folder with the awkward paths of the sweep."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "f").write_text("a file\n")
    (tmp_path / "DIR.png").mkdir()
    (tmp_path / "DIR.html").mkdir()
    (tmp_path / "somedir").mkdir()
    (tmp_path / "bad.toml").write_text("l1 = = 3\n")
    (tmp_path / "binary.toml").write_bytes(b"\xff\xfe\x00garbage")
    (tmp_path / "huge.toml").write_text("l1 = 1e308\n")
    (tmp_path / "tiny.toml").write_text("l1 = 1e-300\nl2 = 1e-300\n")
    (tmp_path / "bool.toml").write_text("l1 = true\n")
    (tmp_path / "text.toml").write_text('l1 = "x"\n')
    (tmp_path / "unknown.toml").write_text("length = 1.0\n")
    (tmp_path / "nan.toml").write_text("E = nan\n")
    Design(l1=0.5, l2=0.4).to_toml(tmp_path / "collapse.toml")
    (tmp_path / "designs.toml").write_text('[[design]]\nname = "a"\n\n[[design]]\nl = 0.62\n')
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    yield tmp_path
    ro.chmod(0o755)


# Root ignores permission bits; /proc refuses new files to everyone.
READ_ONLY = "ro/x.png" if os.geteuid() != 0 else "/proc/x.png"

BAD = [
    # pose values and singular / unreachable poses (deform)
    (["deform", "--z", "0.01", "--beta", "0", "--gamma", "0", *W], "singular"),
    (["deform", "--z", "1e308", "--beta", "0", "--gamma", "0", *W], "z <= 1e+06 mm"),
    (["deform", "--z", "1e200", "--beta", "0", "--gamma", "0", *W], "z = 1e+200 mm"),
    (["deform", "--z", "nan", "--beta", "0", "--gamma", "0", *W], "finite"),
    (["deform", "--z", "inf", "--beta", "0", "--gamma", "0", *W], "finite"),
    (["deform", "--z", "abc", "--beta", "0", "--gamma", "0", *W], "expected a number"),
    (["deform", "--z", "-1", "--beta", "0", "--gamma", "0", *W], "z > 0"),
    (["deform", "--z", "0", "--beta", "0", "--gamma", "0", *W], "z > 0"),
    (["deform", "--z", "600", "--beta", "90", "--gamma", "0", *W],
     "beta = 90 deg: expected |beta| < 90 deg"),
    (["deform", "--z", "600", "--beta", "0", "--gamma", "-95", *W], "gamma = -95 deg"),
    (["deform", "--z", "750", "--beta", "40", "--gamma", "0", *W], "limb 3 (PRU)"),
    (["deform", "--z", "600", "--beta", "39.98750881246467", "--gamma", "0", *W], "parallel to x"),
    (["deform", "--design", "collapse.toml", "--z", "300", "--beta", "0", "--gamma", "36.87", *W],
     "limb 1 (UPR)"),
    (["deform", "--design", "collapse.toml", "--z", "300", "--beta", "0", "--gamma", "36.87", *W,
      "--method", "pinocchio"], "limb 1 (UPR)"),
    (["deform", *POSE, *W, "--method", "fem"], "invalid choice"),
    (["deform", "--z", "600"], "required"),
    # wrenches
    (["deform", *POSE, "--wrench", "1e-300,0,0,0,0,0", "--json"], "Fx = 1e-300 N"),
    (["deform", *POSE, "--wrench", "1e308,1e308,1e308,1e308,1e308,1e308"], "1e+100"),
    (["deform", *POSE, "--wrench", "0,0,0,0,0,0"], "non-zero"),
    (["deform", *POSE, "--wrench", "1,2,3"], "six comma-separated"),
    (["deform", *POSE, "--wrench", "a,b,c,d,e,f"], "six comma-separated"),
    (["deform", *POSE, "--wrench", "1,1,1,1,1,nan"], "six comma-separated"),
    (["deform", *POSE, "--wrench", "1j,0,0,0,0,0"], "six comma-separated"),
    (["deform", *POSE, "--wrench", ""], "six comma-separated"),
    # design files
    (["deform", "--design", "somedir", *POSE, *W], "is a folder"),
    (["deform", "--design", "missing.toml", *POSE, *W], "does not exist"),
    (["deform", "--design", "bad.toml", *POSE, *W], "not valid TOML"),
    (["deform", "--design", "binary.toml", *POSE, *W], "not valid TOML"),
    (["deform", "--design", "huge.toml", *POSE, *W], "'l1' = 1e+308 m"),
    (["deform", "--design", "tiny.toml", *POSE, *W], "'l1' = 1e-300 m"),
    (["deform", "--design", "bool.toml", *POSE, *W], "'l1' = True"),
    (["deform", "--design", "text.toml", *POSE, *W], "'l1' = 'x'"),
    (["deform", "--design", "unknown.toml", *POSE, *W], "unknown field"),
    (["deform", "--design", "nan.toml", *POSE, *W], "'E' = nan"),
    (["deform", "--design", "", *POSE, *W], None),
    # map: options and output files
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "DIR.png"], "is a folder"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", ""], "expected a file name"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "noext"], "no extension"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "a.xyz"], "unknown extension '.xyz'"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "f/x.png"], "'f' is a file, not a folder"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "f/g/x.png"], "'f' is a file, not a folder"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "nowhere/x.png"], "does not exist"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "/proc/x.png"], "cannot write"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", READ_ONLY], "cannot write"),
    (["map", "--z", "600", "--wrench", "1e-300,0,0,0,0,0", "--out", "m.png"], "1e-300"),
    (["map", "--z", "600", "--wrench", "1e308,0,0,0,0,0", "--out", "m.png"], "1e+308"),
    (["map", "--z", "1e308", "--wrench", "1,0,0,0,0,0", "--out", "m.png"], "z <= 1e+06 mm"),
    (["map", "--z", "nan", "--wrench", "1,0,0,0,0,0", "--out", "m.png"], "finite"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--step", "0", "--out", "m.png"], "> 0"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--step", "-1", "--out", "m.png"], "> 0"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--limit", "nan", "--out", "m.png"], "finite"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--design", "tiny.toml", "--out", "m.png"],
     "'l1' = 1e-300 m"),
    # urdf and report output folders
    (["urdf", "--out", "f"], "is a file"),
    (["urdf", "--out", "f/sub"], "'f' is a file, not a folder"),
    (["urdf", "--out", ""], "expected a folder"),
    (["urdf", "--out", "/proc/x"], "cannot write"),
    (["urdf", "--design", "somedir"], "is a folder"),
    (["urdf", "--design", "huge.toml"], "'l1' = 1e+308 m"),
    (["report", "--out", "f"], "is a file"),
    (["report", "--out", ""], "expected a folder"),
    (["report", "--out", "/proc/x"], "cannot write"),
    (["report", "--design", "somedir", "--out", "rep"], "is a folder"),
    (["report", "--design", "tiny.toml", "--out", "rep"], "'l1' = 1e-300 m"),
    # validate options (checked before OpenSees starts)
    (["validate", "--poses", "1", "--seed", "-1"], "--seed"),
    (["validate", "--poses", "0"], "--poses"),
    (["validate", "--poses", "-3"], "--poses"),
    (["validate", "--poses", "1.5"], "whole number"),
    (["validate", "--poses", "abc"], "whole number"),
    (["validate", "--seed", "x"], "whole number"),
    (["validate", "--design", "somedir"], "is a folder"),
    # view output page
    (["view", *POSE, "--html", "a.xyz"], "unknown extension"),
    (["view", *POSE, "--html", ""], "expected a file name"),
    (["view", *POSE, "--html", "DIR.html"], "is a folder"),
    (["view", *POSE, "--html", "f/x.html"], "'f' is a file, not a folder"),
    (["view", "--design", "somedir", *POSE, "--html", "v.html"], "is a folder"),
    (["view", "--z", "0.01", "--beta", "0", "--gamma", "0", "--html", "v.html"], "singular"),
    # commands of other modules: their output paths are checked the same way
    (["sweep", "--designs", "designs.toml", "--out", "/proc/x.nc", "--quiet"], "cannot write"),
    (["sweep", "--designs", "designs.toml", "--out", "", "--quiet"], "expected a file name"),
    (["sweep", "--designs", "designs.toml", "--out", "DIR.png", "--quiet"], "is a folder"),
    (["sweep", "--designs", "designs.toml", "--out", "f/r.nc", "--quiet"], "'f' is a file"),
    (["sweep", "--designs", "somedir", "--out", "r.nc", "--quiet"], "somedir"),
    (["sweep", "--designs", "designs.toml", "--out", "r.nc", "--z", "nan", "--quiet"], None),
    (["optimize", "--out", "", "--quiet"], "expected a folder"),
    (["optimize", "--out", "f/x", "--quiet"], "'f' is a file, not a folder"),
    (["optimize", "--out", "opt", "--generations", "0", "--quiet"], None),
    (["check", "somedir"], None),
    (["check", "f"], None),
    # the top level
    (["frobnicate"], "invalid choice"),
    ([], "required"),
]


def run(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:           # only --help / --version exit from inside
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv, match", BAD, ids=lambda v: " ".join(v) if isinstance(v, list) else "")
def test_bad_command_line_one_line_exit_2(files, argv, match, capsys):
    before = sorted(p.name for p in files.rglob("*"))
    code, out, err = run(argv, capsys)
    assert code == 2, (out, err)
    assert err.count("\n") == 1 and err.startswith("pmstiff: error: "), err
    assert "np.float64" not in err and "Traceback" not in err and "unexpected" not in err
    if match is not None:
        assert match in err, err
    assert sorted(p.name for p in files.rglob("*")) == before          # no partial output


def test_check_refuses_a_negative_urdf_mass(tmp_path, capsys):
    # It used to print "bodies (URDF <inertial>): 0 kg": Pinocchio's parser dropped the platform's 40.8 kg.
    from pmstiff import gallery
    urdf, yaml_path = gallery.write("3-rps", tmp_path)
    text = urdf.read_text()
    assert '<mass value="40.76854604040516"/>' in text
    urdf.write_text(text.replace('<mass value="40.76854604040516"/>', '<mass value="-40.8"/>'))
    code, out, err = run(["check", str(yaml_path)], capsys)
    assert code == 2 and out == "", out
    assert err.count("\n") == 1 and err.startswith(f"pmstiff: error: {urdf}: link 'platform' <inertial> <mass value>: "
                                                   "got -40.8; expected a finite positive number"), err


#: edits of the gallery 3-RPS URDF that urdfdom (Pinocchio's C++ parser) refused, or read in part, after
#: printing "Error: ..." lines on the process's stderr, and the one line that reports each now
MALFORMED_URDF = [
    ("parent-link-missing", ('<parent link="leg1_lower"/>', '<parent link="nowhere"/>'),
     "joint 'leg1_p': parent link 'nowhere' is not a <link> of the URDF; expected one of 'base', 'leg1_lower', "),
    ("not-well-formed", ("</robot>", ""), "not a valid URDF (XML error: no element found: line "),
    ("child-twice", ('<child link="leg2_upper"/>', '<child link="leg1_upper"/>'),
     "joint 'leg2_p': link 'leg1_upper' is already the child of joint 'leg1_p'; expected a tree, one parent "
     "joint per link (loops close in the YAML's closed_loop)"),
    ("unknown-type", ('<joint name="leg1_p" type="prismatic">', '<joint name="leg1_p" type="slider">'),
     "joint 'leg1_p' has type 'slider'; expected one of revolute, continuous, prismatic, fixed, floating, planar"),
    ("limit-without-effort", ('effort="10000.0" velocity="1.0"/>', 'velocity="1.0"/>'),
     "joint 'leg1_r' <limit>: no effort; expected effort=\"...\" (a number)"),
    ("origin-of-two", ('<origin xyz="0.35 0.0 0.0"', '<origin xyz="0.35 0.0"'),
     "joint 'leg1_r' <origin xyz>: got '0.35 0.0'; expected 3 finite numbers separated by spaces"),
    ("visual-cylinder-without-length", ('<cylinder radius="0.4025" length="0.01"/>', '<cylinder radius="0.4025"/>'),
     "link 'base' <visual> <cylinder>: no length; expected length=\"...\""),
]


@pytest.mark.parametrize("edit, words", [c[1:] for c in MALFORMED_URDF], ids=[c[0] for c in MALFORMED_URDF])
def test_a_malformed_urdf_is_one_pmstiff_line_and_no_cpp_output(tmp_path, capfd, edit, words):
    """capfd reads file descriptor 2, where urdfdom's C++ lines went (``Error: Failed to build tree: parent link
    [nowhere] of joint [leg1_p] not found ... at line 262 in .../model.cpp``); a broken <visual> was even
    accepted after them. Now the URDF is checked in Python before Pinocchio sees it."""
    from pmstiff import gallery
    urdf, yaml_path = gallery.write("3-rps", tmp_path)
    text = urdf.read_text()
    assert edit[0] in text
    urdf.write_text(text.replace(edit[0], edit[1], 1))
    code = main(["check", str(yaml_path)])
    out, err = capfd.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"pmstiff: error: {urdf}: {words}"), err


def test_a_urdf_with_an_undefined_parent_link_prints_one_line_from_a_fresh_process(tmp_path):
    from pmstiff import gallery
    urdf, yaml_path = gallery.write("3-rps", tmp_path)
    urdf.write_text(urdf.read_text().replace('<parent link="leg1_lower"/>', '<parent link="nowhere"/>', 1))
    r = _python("import sys\nfrom pmstiff.cli import main\nsys.exit(main(sys.argv[1:]))", "check", str(yaml_path))
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.splitlines() == [f"pmstiff: error: {urdf}: joint 'leg1_p': parent link 'nowhere' is not a "
                                     "<link> of the URDF; expected one of 'base', 'leg1_lower', 'leg1_s1_link', "
                                     "'leg1_s2_link', 'leg1_s3_link', 'leg1_tip', 'leg1_upper', 'leg2_lower', ..."]


def test_no_numpy_repr_and_cli_units_in_messages(files, capsys):
    code, _, err = run(["deform", "--z", "750", "--beta", "40", "--gamma", "0", *W], capsys)
    assert code == 2
    assert "z = 750 mm, beta = 40 deg, gamma = 0 deg" in err and " rad" not in err


def finite_json(text):
    def refuse(name):
        raise AssertionError(f"non-finite {name} in JSON")
    return json.loads(text, parse_constant=refuse)


@pytest.mark.slow
def test_good_command_lines_finite(files, capsys):
    code, out, err = run(["deform", *POSE, *W, "--json"], capsys)
    assert code == 0 and quiet(err) == ""
    doc = finite_json(out)
    assert doc["design"]["digest"] == Design().digest()
    K = np.array(doc["K_M"]["matrix"])
    C = np.array(doc["C_M"]["matrix"])
    # C_M·K_M = I in the CLI's units (D in mm and rad), and D_M = C_M·W_M.
    assert np.allclose(C @ K, np.eye(6), atol=1e-9)
    D = np.r_[doc["deformation"]["translation_mm"], doc["deformation"]["rotation_rad"]]
    assert np.allclose(C @ np.full(6, 100.0), D, rtol=1e-10, atol=0)
    assert doc["K_M"]["block_units"] == [["N/mm", "N/rad"], ["N·m/mm", "N·m/rad"]]
    code, out, err = run(["deform", *POSE, *W], capsys)
    assert code == 0 and quiet(err) == "" and "K_M (blocks" in out and "C_M (blocks" in out
    assert "nan" not in out.lower() and "inf" not in out.lower()
    code, out, err = run(["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--step", "20",
                          "--out", "m.svg", "--quiet"], capsys)
    assert code == 0 and quiet(err) == "" and (files / "m.svg").read_text().lstrip().startswith("<?xml")
    assert not [p for p in files.iterdir() if p.name.startswith(".m.")]    # no temporary left


def test_warnings_are_one_line_each_after_success(files, capsys):
    with pytest.warns(PmStiffWarning):
        Design(l1=250.0).to_toml("mm.toml")
    code, out, err = run(["deform", "--design", "mm.toml", "--z", "300", "--beta", "0",
                          "--gamma", "0", "--wrench", "1,0,0,0,0,0"], capsys)
    lines = err.splitlines()
    assert code == 0 and np.isfinite([float(v) for v in out.split("dx = ")[1].split()[:1]]).all()
    assert [l.split(": ")[1] for l in lines] == ["warning", "warning"]
    assert "l1 = 250.0 m is over 100 m" in lines[0]
    assert "z = 300 mm is outside the design's z_range [450 mm, 750 mm]" in lines[1]
    # An error replaces the warnings: still one line.
    code, out, err = run(["deform", "--design", "mm.toml", "--z", "300", "--beta", "0",
                          "--gamma", "0", "--wrench", "0,0,0,0,0,0"], capsys)
    assert code == 2 and err.count("\n") == 1 and err.startswith("pmstiff: error: ")


# -- processes: what reaches the terminal, what gets imported -------------------------------

def _python(code: str, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "src")}
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          env=env, timeout=300)


def test_single_pose_deform_does_not_import_numba():
    r = _python("import sys\nfrom pmstiff.cli import main\n"
                "code = main(['deform', '--z', '600', '--beta', '30', '--gamma', '30', "
                "'--wrench', '100,100,100,100,100,100'])\n"
                "import pmstiff.machines.upr_pru.stiffness as s\n"
                "s.stiffness_index(s.Design(), [0.6] * 10, 0.1, 0.1, [1] * 6)\n"
                "print(code, sorted(m for m in sys.modules if m.split('.')[0] == 'numba'))")
    assert r.returncode == 0 and quiet(r.stderr) == "", r.stderr
    assert r.stdout.splitlines()[-1] == "0 []"


@pytest.mark.parametrize("argv, code, lines", [
    (["validate", "--poses", "1"], 0, 0),
    (["validate", "--poses", "0"], 2, 1),
    (["validate", "--poses", "1", "--seed", "-1"], 2, 1),
])
@pytest.mark.fe
def test_opensees_says_nothing_on_stderr(argv, code, lines):
    from tests.support import require_module
    require_module("openseespy.opensees", "pip install 'pmstiff[fea]'")
    r = _python("import sys\nfrom pmstiff.cli import main\n"
                "import openseespy.opensees\n"                     # loaded even before a refusal
                "sys.exit(main(sys.argv[1:]))", *argv)
    assert r.returncode == code
    assert len(r.stderr.splitlines()) == lines, r.stderr
    assert "Process 0 Terminating" not in r.stderr and "Traceback" not in r.stderr
    if code == 0:
        assert "Finite-element check" in r.stdout
