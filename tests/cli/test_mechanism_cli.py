"""`pmstiff check` and the --machine helpers (pmstiff.cli.machine)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pmstiff
from pmstiff.cli import machine as cli_machine
from pmstiff.cli import task_map
from pmstiff.cli.entry import main

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "rps.yaml"


def test_check_prints_limbs_mobility_and_member_compliances(capsys):
    assert main(["check", str(EXAMPLE)]) == 0
    out = capsys.readouterr().out
    assert "RPS      leg2_r -> leg2_p  (3d closure at leg2_tip)" in out
    assert "mobility at home: 3 DoF with actuators free, 0 locked" in out
    m = pmstiff.Mechanism.load(EXAMPLE)
    L = np.linalg.norm(m.placement(m.home, "leg2_tip").translation - m.placement(m.home, "leg2_lower").translation)
    ea_l = 210.0e9 * np.pi * 0.03**2 / 4 / L
    assert f"axial EA/L = {ea_l:.4g} N/m" in out


def test_check_without_elastic_says_which_keys(tmp_path, capsys):
    text = EXAMPLE.read_text().split("elastic:")[0]
    (tmp_path / "rps.urdf").write_text((EXAMPLE.parent / "rps.urdf").read_text())
    (tmp_path / "bare.yaml").write_text(text)
    assert main(["check", str(tmp_path / "bare.yaml")]) == 0
    assert "elastic.members" in capsys.readouterr().out


def test_check_bad_file_is_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(EXAMPLE.read_text().replace("name_mot", "name_motor"))
    (tmp_path / "rps.urdf").write_text((EXAMPLE.parent / "rps.urdf").read_text())
    assert main(["check", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("pmstiff: error: ") and "bad.yaml" in err


def test_deform_and_task_parsing():
    m = cli_machine.load(str(EXAMPLE))
    task = cli_machine.parse_task("z=640,rx=2,ry=-3", m)
    assert task == pytest.approx({"z": 0.64, "rx": np.radians(2), "ry": np.radians(-3)})
    w = [0.0, 0.0, -500.0, 0.0, 0.0, 0.0]
    out = cli_machine.deform(m, task, w)
    q = m.assemble(task=task)
    D = m.deformation(q, w)
    assert out["D_mm_rad"] == pytest.approx(list(D[:3] * 1e3) + list(D[3:]))
    assert out["pose"] == pytest.approx({"z": 640.0, "rx": 2.0, "ry": -3.0})
    with pytest.raises(pmstiff.InputError, match="expected a value for each of"):
        cli_machine.parse_task("z=640,rx=2", m)


def test_kappa_grid_matches_pointwise():
    m = cli_machine.load(str(EXAMPLE))
    w = np.array([0.0, 0.0, -500.0, 0.0, 0.0, 0.0])
    centre = {"z": 0.64, "rx": np.radians(1.0), "ry": 0.0}
    a, b, kappa = task_map.kappa_grid(m, centre, ("rx", "ry"), np.radians(4), np.radians(4), w)
    assert kappa.shape == (3, 3) and np.isfinite(kappa).all()
    assert a[1] == pytest.approx(np.radians(1.0)) and b[1] == 0.0
    q = m.assemble(task={"z": 0.64, "rx": a[0], "ry": b[2]})
    assert kappa[0, 2] == pytest.approx(m.stiffness_index(q, w), rel=1e-12)


def test_write_files_copies_a_loadable_pair(tmp_path):
    m = cli_machine.load(str(EXAMPLE))
    urdf, yaml_path = cli_machine.write_files(m, tmp_path)
    again = pmstiff.Mechanism.load(yaml_path)
    np.testing.assert_allclose(again.stiffness(again.home), m.stiffness(m.home), rtol=1e-12)
