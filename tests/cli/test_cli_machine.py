"""``--machine`` on deform, map and urdf, and ``pmstiff check`` on gallery ids: CLI units against the API."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pmstiff.cli.entry import main
from pmstiff.machines import gallery

W = [10.0, -20.0, -1000.0, 5.0, 0.0, 2.0]


def test_deform_json_is_the_api_in_cli_units(capsys):
    assert main(["deform", "--machine", "3-rps", "--task", "z=650,rx=5,ry=-3", "--wrench",
                 ",".join(map(str, W)), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    m = gallery.build("3-rps")
    q = m.assemble(task={"z": 0.65, "rx": np.radians(5), "ry": np.radians(-3)})
    D = m.deformation(q, W)
    assert np.allclose(out["deformation"]["translation_mm"], 1e3 * D[:3], rtol=1e-9, atol=0)
    assert np.allclose(out["deformation"]["rotation_rad"], D[3:], rtol=1e-9, atol=0)
    assert out["kappa_per_J"] == pytest.approx(1 / float(np.dot(W, D)), rel=1e-9)
    K = np.array(out["K_M"]["matrix"])                # maps (mm, rad) to (N, N·m)
    assert np.allclose(K @ (np.r_[1e3 * D[:3], D[3:]]), W, rtol=1e-8, atol=1e-8 * np.abs(W).max())
    assert out["pose"] == {"z_mm": 650.0, "rx_deg": 5.0, "ry_deg": -3.0}
    from pmstiff.core.stiffness.conditioning import balanced_condition
    Ks = m.stiffness(q)
    ell2 = np.trace(Ks[3:, 3:]) / np.trace(Ks[:3, :3])               # cond₂(S·K·S), S = diag(1, 1/ℓ)
    S = np.diag([1, 1, 1] + [ell2**-0.5] * 3)
    assert out["condition_K_M"] == pytest.approx(np.linalg.cond(S @ Ks @ S), rel=1e-6)
    assert out["condition_K_M"] == pytest.approx(float(balanced_condition(Ks)), rel=1e-12)


def test_deform_at_the_tool_is_the_load_carried_to_o_and_the_twist_back(capsys, tmp_path):
    """``--tool X,Y,Z``: the wrench acts at the tool and D_M, K_M, κ are the tool's. Against the answer at o
    with the carrying written out: w_o = (f, m + r × f), D_t = (d + θ × r, θ), r = R·offset; ``--tool``
    alone takes the YAML's tool."""
    offset = np.array([0.05, -0.02, -0.15])
    args = ["deform", "--machine", "3-rps", "--task", "z=650,rx=5,ry=-3", "--wrench", ",".join(map(str, W)),
            "--json", "--tool", "50,-20,-150"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    m = gallery.build("3-rps")
    q = m.assemble(task={"z": 0.65, "rx": np.radians(5), "ry": np.radians(-3)})
    r = m.placement(q, "platform").rotation @ offset
    f, mo = np.array(W[:3]), np.array(W[3:])
    D_o = m.deformation(q, np.r_[f, mo + np.cross(r, f)])
    D_t = np.r_[D_o[:3] + np.cross(D_o[3:], r), D_o[3:]]
    assert out["at"] == "tool" and out["tool_mm"] == pytest.approx([50.0, -20.0, -150.0], abs=1e-12)
    assert np.allclose(out["deformation"]["translation_mm"], 1e3 * D_t[:3], rtol=1e-9, atol=1e-12)
    assert np.allclose(out["deformation"]["rotation_rad"], D_t[3:], rtol=1e-9, atol=1e-15)
    assert out["kappa_per_J"] == pytest.approx(1 / float(np.dot(W, D_t)), rel=1e-9)
    K = np.array(out["K_M"]["matrix"])                # the tool's: maps its twist (mm, rad) to W at the tool
    assert np.allclose(K @ np.r_[1e3 * D_t[:3], D_t[3:]], W, rtol=1e-8, atol=1e-8 * np.abs(W).max())
    d = m.description
    (tmp_path / "3-rps.urdf").write_text(d.urdf_text)                  # the name the YAML's urdf key gives
    (tmp_path / "r.yaml").write_text(d.yaml_text + f"tool: {{offset: {offset.tolist()}}}\n")
    text = [a for a in args if a != "50,-20,-150"]
    text[text.index("3-rps")] = str(tmp_path / "r.yaml")
    assert main(text) == 0
    again = json.loads(capsys.readouterr().out)
    for part in ("translation_mm", "rotation_rad"):
        assert again["deformation"][part] == pytest.approx(out["deformation"][part], rel=1e-12)
    assert main(["deform", "--machine", "3-rps", "--wrench", "0,0,-100,0,0,0", "--tool"]) == 2
    assert "has no key tool; expected --tool X,Y,Z" in capsys.readouterr().err


def test_map_csv_holds_kappa_of_the_assembled_poses(tmp_path, capsys):
    out = tmp_path / "k.csv"
    assert main(["map", "--machine", "6-ups", "--task", "x=0,y=0,z=2000,rx=0,ry=0,rz=0", "--axes",
                 "x,y", "--limit", "200", "--step", "100", "--wrench", ",".join(map(str, W)),
                 "--out", str(out)]) == 0
    data = np.loadtxt(out, delimiter=",")
    assert data.shape == (25, 3)
    m = gallery.build("6-ups")
    for x_mm, y_mm, kappa in data[[0, 7, 12, 24]]:
        q = m.assemble(task={"x": x_mm / 1e3, "y": y_mm / 1e3, "z": 2.0, "rx": 0.0, "ry": 0.0, "rz": 0.0})
        assert kappa == pytest.approx(float(m.stiffness_index(q, W)), rel=1e-9)
    assert "0 of 25 poses" in capsys.readouterr().out


def test_urdf_of_a_gallery_machine_loads_and_checks(tmp_path, capsys):
    assert main(["urdf", "--machine", "delta", "--param", "forearm=1.0", "--out", str(tmp_path)]) == 0
    from pmstiff import Mechanism
    m = Mechanism.load(tmp_path / "delta.yaml")
    mob = m.mobility()
    assert (mob.free, mob.locked) == (3, 0)
    capsys.readouterr()
    assert main(["check", str(tmp_path / "delta.yaml")]) == 0
    text = capsys.readouterr().out
    assert "3 DoF with actuators free, 0 locked" in text and "3d: arm1b_tip = platform_arm1b" in text


@pytest.mark.parametrize("argv, words", [
    (["deform", "--machine", "3-rps", "--wrench", "0,0,1,0,0,0", "--task", "z=650,rx=0"],
     "e.g. z=650,rx=0,ry=0 (its home pose)"),
    (["deform", "--machine", "3-rps", "--task", "z=650", "--wrench", "0,0,1,0,0,0"], "expected a value for each"),
    (["deform", "--machine", "3-rps", "--task", "z=650,rx=0,ry=0", "--z", "600", "--wrench", "0,0,1,0,0,0"], "--z"),
    (["deform", "--machine", "nope", "--task", "z=1", "--wrench", "0,0,1,0,0,0"], "gallery id"),
    (["deform", "--machine", "delta", "--task", "x=0,y=0,z=5000", "--wrench", "0,0,1,0,0,0"],
     "--task x=0,y=0,z=5000 (mm): Delta (parallelogram forearms) does not assemble there"),
    (["deform", "--z", "600", "--wrench", "0,0,1,0,0,0"], "--beta, --gamma"),
    (["deform", "--z", "600", "--beta", "0", "--gamma", "0", "--task", "z=1", "--wrench", "0,0,1,0,0,0"], "--task"),
    (["map", "--machine", "3-rps", "--task", "z=650,rx=0,ry=0", "--axes", "z,rx", "--wrench", "0,0,1,0,0,0",
      "--out", "x.png"], "two angles or two lengths"),
    (["map", "--machine", "3-rps", "--task", "z=650,rx=0,ry=0", "--axes", "rx,rq", "--wrench", "0,0,1,0,0,0",
      "--out", "x.png"], "--axes"),
    (["map", "--machine", "3-rps", "--task", "z=650,rx=0,ry=0", "--axes", "rx,ry", "--step", "0.0001",
      "--wrench", "0,0,1,0,0,0", "--out", "x.png"], "at most"),
    (["map", "--z", "600", "--axes", "rx,ry", "--wrench", "0,0,1,0,0,0", "--out", "x.png"], "--axes"),
    (["urdf", "--machine", "3-rps", "--param", "nope=1", "--out", "o"], "nope"),
    (["check", "no-such-machine"], "gallery id"),
])
def test_machine_options_fail_in_one_line(argv, words, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("pmstiff: error: ") and words in err
    assert not list(tmp_path.iterdir())               # nothing written
