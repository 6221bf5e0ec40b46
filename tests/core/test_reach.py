"""An unreachable task pose names the limb that does not reach it (pmstiff.core.kinematics.reach), checked
against the closed form of a five-bar's reach: a limb reaches the end point only within L1 + L2 of its
pivot."""

from __future__ import annotations

import numpy as np
import pytest

from pmstiff import ConvergenceError, Mechanism
from pmstiff.cli.entry import main
from tests.support import five_bar


@pytest.fixture(scope="module")
def machine():
    return Mechanism.from_texts(*five_bar.texts())


def _reaches(P):
    return np.linalg.norm(np.asarray(P) - five_bar.PIVOTS, axis=1) <= five_bar.L1 + five_bar.L2


def test_the_limb_out_of_reach_is_named(machine):
    beyond_2, beyond_1 = (-0.35, 0.30), (0.35, 0.30)
    assert list(_reaches(beyond_2)) == [True, False] and list(_reaches(beyond_1)) == [False, True]
    with pytest.raises(ConvergenceError, match=r"the limb of joints act2, b2, p2 does not close its loop \[tip2, ee\]"):
        machine.assemble(task=dict(zip("xy", beyond_2)))
    # limb 1 carries the platform frame: the tree alone does not reach the pose
    with pytest.raises(ConvergenceError, match=r"the chain that carries the task frame 'ee' \(joints act1, b1\) does "
                                               "not reach it"):
        machine.assemble(task=dict(zip("xy", beyond_1)))
    q = machine.assemble(task={"x": -0.30, "y": 0.30})             # both within reach: it assembles
    assert abs(machine.task_values(q)["x"] + 0.30) < 1e-12 and _reaches((-0.30, 0.30)).all()


def _deform(folder, task: str, capsys) -> tuple[int, list[str]]:
    """``pmstiff deform`` of the five-bar (its files written to ``folder``) at ``--task``: (code, stderr lines)."""
    urdf, yaml = five_bar.texts()
    (folder / "five_bar.urdf").write_text(urdf)
    (folder / "five_bar.yaml").write_text(f"urdf: five_bar.urdf\n{yaml}")
    code = main(["deform", "--machine", str(folder / "five_bar.yaml"), "--task", task, "--wrench", "1,0,0,0,0,0"])
    return code, capsys.readouterr().err.strip().splitlines()


def test_the_command_line_names_it_in_its_one_line(machine, tmp_path, capsys):
    code, err = _deform(tmp_path, "x=-350,y=300", capsys)
    assert code == 2 and len(err) == 1
    assert "does not assemble there (the loops do not close: the limb of joints act2, b2, p2" in err[0]


def test_check_exits_1_when_the_home_pose_does_not_assemble(tmp_path, capsys):
    """Limb 2's pivot 5 m away: no configuration closes the loop (each limb reaches 0.5 m); `check` prints
    what the description means and says so, then exits 1 (it exited 0)."""
    urdf, yaml = five_bar.texts()
    (tmp_path / "far.urdf").write_text(urdf.replace(f'<origin xyz="{five_bar.A} 0 0"/>', '<origin xyz="5 0 0"/>'))
    (tmp_path / "far.yaml").write_text(f"urdf: far.urdf\n{yaml}")
    assert main(["check", str(tmp_path / "far.yaml")]) == 1
    assert "home pose: not assembled (" in capsys.readouterr().out
    (tmp_path / "near.urdf").write_text(urdf)
    (tmp_path / "near.yaml").write_text(f"urdf: near.urdf\n{yaml}")
    assert main(["check", str(tmp_path / "near.yaml")]) == 0


def test_a_pose_in_metres_on_the_command_line_is_told_once_in_its_units(tmp_path, capsys):
    """--task in m on the five-bar (mm expected): the error said the hint twice (its own doubt and the warning
    before it) and labelled its lengths-only task (mm, deg)."""
    code, err = _deform(tmp_path, "x=0.02,y=0.35", capsys)
    assert code == 2 and len(err) == 1
    assert err[0].startswith("pmstiff: error: --task x=0.02,y=0.35 (mm): ") and err[0].count("is under 1 mm") == 1


def test_a_records_pose_in_mm_that_does_not_assemble_says_mm(machine):
    """A five-bar's record at x = 20, y = 350 "m" (mm typed for m): out of reach, and the error hints at the
    unit (it gave the closure residual only: the position, under 100 m, does not warn)."""
    from pmstiff import PmStiffWarning, UnreachablePoseError
    from pmstiff.identification import records
    with pytest.warns(PmStiffWarning, match=r"task y = 350 m is over 100 times"), pytest.raises(UnreachablePoseError, match=r"record 1 \(x = 20, y = 350\) is out of reach \(a position over "
                                                    r"10 machine sizes, .* in mm\? the records' poses are in m\)"):
        records(machine, task={"x": [0.02, 20.0], "y": [0.35, 350.0]}, wrench=[1.0, 0, 0, 0, 0, 0],
                targets=[[0.0, 0.0, 0.0]])


def test_a_batch_names_the_limb_of_its_first_pose_out_of_reach(machine):
    xs = np.r_[np.linspace(-0.05, 0.05, 70), -0.35]
    with pytest.raises(ConvergenceError, match=r"pose 70 of the batch .*; the limb of joints act2, b2, p2 does not close"):
        machine.assemble(task={"x": xs, "y": np.r_[np.full(70, 0.35), 0.30]})
    Q = machine.assemble(task={"x": xs, "y": np.r_[np.full(70, 0.35), 0.30]}, on_invalid="nan")
    assert np.isnan(Q[70]).all() and np.isfinite(Q[:70]).all()
