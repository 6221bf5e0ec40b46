import json

import numpy as np
import pytest

from pmstiff import Design
from pmstiff.cli.args import parse_wrench
from pmstiff.cli.entry import main
from pmstiff.data import paper_tables
from pmstiff.machines.upr_pru.stiffness import deformation, stiffness_index


def test_deform_json_in_paper_units(capsys):
    assert main(["deform", "--z", "600", "--beta", "30", "--gamma", "30",
                 "--wrench", "100,100,100,100,100,100", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    D = deformation(Design(), 0.6, np.pi / 6, np.pi / 6, np.full(6, 100.0))
    assert out["deformation"]["translation_mm"] == pytest.approx((1e3 * D[:3]).tolist(), rel=1e-12)
    assert out["deformation"]["rotation_rad"] == pytest.approx(D[3:].tolist(), rel=1e-12)
    assert out["kappa_per_J"] == pytest.approx(
        float(stiffness_index(Design(), 0.6, np.pi / 6, np.pi / 6, np.full(6, 100.0))), rel=1e-12)
    # Case 3 of the paper, within its tolerance (Table 3 theory column, mm).
    ref = paper_tables()["table3_deformation"]["theory"]["3"]
    assert out["deformation"]["translation_mm"] == pytest.approx(ref[:3], rel=1.5e-2)


def test_deform_pinocchio_text(capsys):
    assert main(["deform", "--z", "550", "--beta", "-10", "--gamma", "20", "--wrench", "0,0,100,0,0,0",
                 "--method", "pinocchio"]) == 0
    text = capsys.readouterr().out
    k = float(stiffness_index(Design(), 0.55, np.radians(-10), np.radians(20), [0, 0, 100, 0, 0, 0]))
    assert f"kappa = {k:.6g} J^-1" in text and "mm" in text and "rad" in text


@pytest.mark.parametrize("argv, match", [
    (["deform", "--z", "600", "--beta", "0", "--gamma", "0", "--wrench", "1,2,3"], "six comma-separated"),
    (["deform", "--z", "600", "--beta", "0", "--gamma", "0", "--wrench", "a,b,c,d,e,f"], "wrench 'a,b"),
    (["deform", "--z", "750", "--beta", "40", "--gamma", "0", "--wrench", "1,1,1,1,1,1"], "limb 3"),
    (["deform", "--z", "600", "--beta", "39.98750881246467", "--gamma", "0", "--wrench", "1,1,1,1,1,1"],
     "singular"),
    (["deform", "--z", "600", "--beta", "0", "--gamma", "0", "--wrench", "0,0,0,0,0,0"], "non-zero"),
    (["deform", "--z", "-1", "--beta", "0", "--gamma", "0", "--wrench", "1,1,1,1,1,1"], "z > 0"),
    (["deform", "--z", "600", "--beta", "0", "--gamma", "0", "--wrench", "1,1,1,1,1,1",
      "--method", "fem"], "invalid choice"),
    (["deform", "--z", "600"], "required"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "/no/such/dir/m.png"], "does not exist"),
    (["report", "--design", "/no/such.toml"], "does not exist"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_one_line_exit_2(argv, match, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:           # argparse's own errors exit from inside
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("pmstiff: error: ") and match in err


def test_bad_design_file(tmp_path, capsys):
    f = tmp_path / "d.toml"
    f.write_text("nu = 0.7\n")
    assert main(["deform", "--design", str(f), "--z", "600", "--beta", "0", "--gamma", "0",
                 "--wrench", "1,1,1,1,1,1"]) == 2
    err = capsys.readouterr().err
    assert "'nu' = 0.7" in err and err.count("\n") == 1


def test_map_and_design_file(tmp_path, capsys):
    f = tmp_path / "d.toml"
    Design(l=0.7, name="longer links").to_toml(f)
    png = tmp_path / "m.png"
    assert main(["map", "--design", str(f), "--z", "600", "--wrench", "100,0,0,0,0,0", "--step", "10",
                 "--out", str(png), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert png.stat().st_size > 10000 and png.read_bytes()[:4] == b"\x89PNG"
    from pmstiff.machines.upr_pru import workspace
    g = workspace.orientation_grid(Design(l=0.7), 0.6, [100, 0, 0, 0, 0, 0], step_deg=10)
    assert f"max {np.nanmax(g.kappa):.5g}" in out


def test_urdf_command_regenerates_checked_in_files(tmp_path, capsys):
    from pathlib import Path
    assert main(["urdf", "--out", str(tmp_path)]) == 0
    root = Path(__file__).resolve().parents[2] / "urdf"
    for name in ("2upr2pru.urdf", "2upr2pru.closures.yaml"):
        assert (tmp_path / name).read_text() == (root / name).read_text()


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and "pmstiff 0.4.0.dev0" in capsys.readouterr().out


def test_parse_wrench():
    assert parse_wrench("1, 2,3,4,5,6e2").tolist() == [1, 2, 3, 4, 5, 600]
