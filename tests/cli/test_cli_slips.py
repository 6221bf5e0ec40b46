"""Command-line slips a user writing a machine of their own made (found by a new user's run): each is one line
in the command line's words and units, exit 2 for an error, a warning for a value that looks like a unit slip."""

from __future__ import annotations

import json

from pmstiff.cli.entry import main


def test_a_task_coordinate_given_twice_is_refused(capsys):
    code = main(["deform", "--machine", "3-rps", "--task", "z=650,z=660,rx=0,ry=0", "--wrench", "0,0,-1000,0,0,0"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "z is given twice; expected each coordinate once" in err


def test_a_tool_point_in_metres_or_far_away_is_told_in_mm(capsys):
    """--tool is in mm: 0,0,-0.1 (m typed) was silent; 0,0,-100000 was told as the YAML key tool.offset in m."""
    for tool, words in (("0,0,-0.1", "the tool is 0.1 mm from the platform frame's origin; --tool is in mm (a point "
                                     "in m?)"),
                        ("0,0,-100000", "the tool is 100000 mm from the platform frame's origin, over 100 times the "
                                        "machine's size")):
        code = main(["deform", "--machine", "3-rps", "--task", "z=650,rx=0,ry=0", "--wrench", "0,0,-1000,0,0,0",
                     "--tool", tool, "--json"])
        out, err = capsys.readouterr()
        assert code == 0 and json.loads(out)["at"] == "tool"
        assert f"pmstiff: warning: --tool {tool}: {words}" in err and "tool.offset" not in err
    code = main(["deform", "--machine", "3-rps", "--task", "z=650,rx=0,ry=0", "--wrench", "0,0,-1000,0,0,0",
                 "--tool", "0,0,-120"])
    assert code == 0 and "warning" not in capsys.readouterr().err


def test_the_paper_machines_method_next_to_a_machine_is_refused(capsys):
    """--method analytic next to --machine was accepted without a word (the JSON said "auto"); --method pinocchio
    was refused with words about the pose. Both are refused, naming the option only."""
    for method in ("analytic", "pinocchio"):
        code = main(["deform", "--machine", "3-rps", "--task", "z=650,rx=0,ry=0", "--wrench", "0,0,-1000,0,0,0",
                     "--method", method])
        err = capsys.readouterr().err
        assert code == 2 and "--method: options of the paper's 2UPR-2PRU, not of --machine 3-rps\n" in err
    assert main(["deform", "--z", "600", "--beta", "0", "--gamma", "0", "--wrench", "0,0,-100,0,0,0"]) == 0
    assert "method: analytic" in capsys.readouterr().out


def test_the_librarys_keyword_words_are_said_as_flags(capsys, tmp_path):
    """Messages are written once, in the library, with its keywords (elements=None, Mechanism.load(yaml,
    urdf=...)); the command line says its flags instead."""
    from pmstiff.cli.args import cli_words

    assert cli_words("e.g. elements=8, or elements=None to choose") == "e.g. --elements 8, or no --elements to choose"
    assert cli_words("expected fewer modes (count) or an explicit elements= up to 32") == \
        "expected fewer modes (--count) or an explicit --elements N up to 32"
    code = main(["modes", "--machine", "3-rps", "--elements", "64"])
    err = capsys.readouterr().err
    assert code == 2 and "elements=" not in err and "None" not in err and "--elements" in err
    (tmp_path / "m.yaml").write_text("name: x\nclosed_loop: []\n")
    code = main(["check", str(tmp_path / "m.yaml")])
    err = capsys.readouterr().err
    assert code == 2 and "no key urdf" in err and "Mechanism.load" not in err


def test_a_task_angle_over_a_turn_is_told_in_degrees_without_the_radians_hint(capsys):
    """The command line reads degrees: rz = 400 is told as 400 deg, without the API's "in degrees?" hint."""
    code = main(["deform", "--machine", "6-ups", "--task", "x=0,y=0,z=2000,rx=0,ry=0,rz=400",
                 "--wrench", "0,0,0,0,0,500"])
    err = capsys.readouterr().err
    assert code == 0 and "task rz = 400 deg is more than a full turn\n" in err and "radians" not in err
