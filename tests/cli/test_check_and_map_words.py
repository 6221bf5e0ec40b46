"""The command line's words for a machine the gallery does not have (a 3-RRR spherical wrist, tests/support/agile_eye.py):
``check --machine``, a map of a machine rigid in translation, a task key that is not a coordinate."""

from __future__ import annotations

import pytest

from pmstiff.cli import main
from tests.support import agile_eye as ae


def _write(tmp_path, members: bool) -> str:
    urdf, yaml = ae.texts(members)
    (tmp_path / "agile_eye.urdf").write_text(urdf, encoding="utf-8")
    (tmp_path / "eye.yaml").write_text(yaml, encoding="utf-8")
    return str(tmp_path / "eye.yaml")


def test_check_takes_the_machine_as_the_other_commands_do(tmp_path, capsys):
    path = _write(tmp_path, True)
    assert main(["check", "--machine", path]) == 0
    assert "mechanism 'agile_eye'" in capsys.readouterr().out
    assert main(["check", path, "--machine", path]) == 2
    assert "expected the machine once" in capsys.readouterr().err


def test_a_map_of_a_machine_rigid_in_translation_says_why(tmp_path, capsys):
    """Rigid links, actuator springs: K_M is infinite at every pose; the line said only "--task the home pose: no
    pose of the grid assembles and is regular" (no --task was given)."""
    path = _write(tmp_path, False)
    code = main(["map", "--machine", path, "--axes", "rx,ry", "--limit", "10", "--step", "5",
                 "--wrench", "0,0,0,1,0,0", "--out", str(tmp_path / "k.csv")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert err[0].startswith("pmstiff: error: around the home pose")
    assert "at its centre: agile_eye: the platform is rigid in x, y, z" in err[0]
    assert not (tmp_path / "k.csv").exists()


@pytest.mark.parametrize("task,words", [("rx=1,ry=2,rz=3,z=5", "z is not a task coordinate of agile_eye; expected"),
                                        ("rx=1,ry=2", "no value for rz; expected")])
def test_a_task_key_that_is_not_a_coordinate_is_named(tmp_path, capsys, task, words):
    path = _write(tmp_path, True)
    assert main(["deform", "--machine", path, "--task", task, "--wrench", "0,0,0,1,0,0"]) == 2
    assert words in capsys.readouterr().err
