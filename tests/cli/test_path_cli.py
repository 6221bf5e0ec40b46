"""``pmstiff path``: the result CSV against the API (units converted here), and bad input that writes nothing."""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest

from pmstiff import Mechanism, gallery
from pmstiff.cli.entry import main

W = np.array([300.0, 200.0, -800.0, 0.0, 0.0, 10.0])


def _path(tmp_path, header="z,rx,ry", n=8):
    t = np.linspace(0, 1, n)
    rows = np.column_stack([620 + 40 * t, 4.6 * np.sin(2 * np.pi * t), 4.6 * np.cos(2 * np.pi * t)])
    f = tmp_path / "p.csv"
    np.savetxt(f, rows, delimiter=",", header=header, comments="")
    return f, {"z": rows[:, 0] / 1e3, "rx": np.radians(rows[:, 1]), "ry": np.radians(rows[:, 2])}


def _read(f) -> dict:
    with open(f, encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def test_path_command_matches_the_api(tmp_path, capsys):
    f, path = _path(tmp_path)
    out = tmp_path / "r.csv"
    code = main(["path", "--machine", "3-rps", "--path", str(f), "--tool", "0,0,-120", "--wrench",
                 ",".join(map(str, W)), "--compensate", "--out", str(out), "--plot", str(tmp_path / "e.png")])
    text = capsys.readouterr().out
    assert code == 0 and "left, beyond the commands: x" in text
    got = _read(out)
    g = gallery.build("3-rps")
    m = Mechanism.from_texts(g.description.urdf_text, g.description.yaml_text + "tool: {offset: [0, 0, -0.12]}\n")
    e, c = m.path_error(path, W), m.compensate(path, W)
    assert np.allclose(got["ex_mm"], e.translation[:, 0] * 1e3, rtol=1e-9, atol=0)
    assert np.allclose(got["erz_deg"], np.degrees(e.rotation[:, 2]), rtol=1e-9, atol=0)
    assert np.allclose(got["load_leg2_p_N"], e.actuator_forces[:, 1], rtol=1e-9, atol=0)
    # every column but the counters carries its unit, the actuator loads too (they had none)
    assert [k for k in got if not re.search(r"_(mm|deg|N|Nm|per_J)$", k)] == ["point", "valid"]
    assert np.allclose(got["cmd_z_mm"], c.task["z"] * 1e3, rtol=1e-11, atol=0)
    assert np.allclose(got["cmd_leg1_p_mm"], c.actuators[:, 0] * 1e3, rtol=1e-11, atol=0)
    assert np.allclose(got["after_y_mm"], c.uncorrectable[:, 1] * 1e3, rtol=1e-9, atol=0)
    assert np.allclose(got["z_mm"], path["z"] * 1e3, rtol=1e-11)
    assert got["valid"].tolist() == [1] * 8
    assert (tmp_path / "e.png").stat().st_size > 1000


def test_the_loads_of_turning_actuators_are_labelled_in_newton_metres(tmp_path, capsys):
    """The Delta's motors turn: their loads are moments, ``load_<motor>_Nm``, equal to the API's (N·m)."""
    xyz = np.array([[0.0, 0.0, -1000.0], [30.0, -20.0, -980.0], [-40.0, 10.0, -1020.0]])      # mm
    f = tmp_path / "p.csv"
    np.savetxt(f, xyz, delimiter=",", header="x,y,z", comments="")
    out = tmp_path / "r.csv"
    assert main(["path", "--machine", "delta", "--path", str(f), "--wrench", "20,-30,-150,0,0,0",
                 "--out", str(out)]) == 0
    got = _read(out)
    m = gallery.build("delta")
    e = m.path_error({c: xyz[:, k] / 1e3 for k, c in enumerate("xyz")}, np.array([20.0, -30, -150, 0, 0, 0]))
    assert [k for k in got if k.startswith("load_")] == [f"load_{a}_Nm" for a in m.actuators]
    for k, a in enumerate(m.actuators):
        assert np.allclose(got[f"load_{a}_Nm"], e.actuator_forces[:, k], rtol=1e-9, atol=0)
    assert np.abs(e.actuator_forces).max() > 1.0                       # the motors do carry the load


@pytest.mark.parametrize("header,extra,match", [
    ("z,rx,speed", [], r"unknown \['speed'\], missing \['ry'\]"),
    ("z,rx,ry", [], r"no wrench columns fx,fy,fz,mx,my,mz .*; expected them, or --wrench .* or --milling"),
    ("z,rx,ry", ["--tool", "0,0"], "--tool '0,0': expected three"),
    ("z,rx,ry", ["--wrench", "1,2,3,4,5,6", "--gravity=1,2"], "--gravity=1,2: expected three"),
    ("z,rx,ry", ["--wrench", "1,2,3,4,5,6", "--plot", "e.txt"], "--plot 'e.txt': unknown extension"),
])
def test_bad_input_writes_nothing(tmp_path, capsys, header, extra, match):
    f, _ = _path(tmp_path, header)
    out = tmp_path / "r.csv"
    code = main(["path", "--machine", "3-rps", "--path", str(f), "--out", str(out), *extra])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("pmstiff: error: ") and len(err.strip().splitlines()) == 1
    assert re.search(match, err)
    assert not out.exists()


MILLING = """K_tc = 796.1
K_rc = 168.8
K_ac = 222.0
K_te = 27.7
K_re = 30.8
K_ae = 1.7
teeth = 3
feed_per_tooth = 0.1
axial_depth = 5
radial_depth = 5
diameter = 20
mode = "down"
"""


def test_milling_wrench_from_a_toml(tmp_path, capsys):
    from pmstiff.core.machining.milling import Cut, wrenches
    f, path = _path(tmp_path)
    toml = tmp_path / "cut.toml"
    toml.write_text(MILLING, encoding="utf-8")
    out = tmp_path / "r.csv"
    assert main(["path", "--machine", "3-rps", "--path", str(f), "--milling", str(toml), "--out", str(out)]) == 0
    got = _read(out)
    m = gallery.build("3-rps")
    cut = Cut(K_tc=796.1e6, K_rc=168.8e6, K_ac=222.0e6, K_te=27.7e3, K_re=30.8e3, K_ae=1.7e3, teeth=3,
              feed_per_tooth=0.1e-3, axial_depth=5e-3, radial_depth=5e-3, diameter=20e-3, mode="down")
    w = wrenches(m.path_error(path, np.zeros(6)).position, cut)
    assert np.allclose(np.column_stack([got[k] for k in ("fx_N", "fy_N", "fz_N", "mx_Nm", "my_Nm", "mz_Nm")]), w,
                       rtol=1e-10, atol=1e-9)
    assert np.allclose(got["ex_mm"], m.path_error(path, w).translation[:, 0] * 1e3, rtol=1e-10, atol=0)
    toml.write_text(MILLING.replace("teeth = 3", "tooth = 3"), encoding="utf-8")
    out.unlink()
    assert main(["path", "--machine", "3-rps", "--path", str(f), "--milling", str(toml), "--out", str(out)]) == 2
    assert "unknown keys ['tooth'], missing ['teeth']" in capsys.readouterr().err and not out.exists()


def test_milling_lengths_that_look_like_metres_or_micrometres_warn_in_the_files_units(tmp_path, capsys):
    """A --milling file written in SI (N/m², m) gives the same forces (the products are unit-invariant) and a
    torque 1000× too small, without a word; a diameter in µm was told "in m here" (the file takes mm)."""
    f, _ = _path(tmp_path)
    toml, out = tmp_path / "cut.toml", tmp_path / "r.csv"
    si = MILLING.replace("K_tc = 796.1", "K_tc = 796.1e6").replace("feed_per_tooth = 0.1", "feed_per_tooth = 0.1e-3")
    toml.write_text(si.replace("diameter = 20", "diameter = 20e-3").replace("radial_depth = 5", "radial_depth = 5e-3"),
                    encoding="utf-8")
    assert main(["path", "--machine", "3-rps", "--path", str(f), "--milling", str(toml), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert ("diameter = 0.02 mm (under 0.1 mm), feed_per_tooth = 0.0001 mm (under 0.001 mm): the file's lengths "
            "are in mm (values in m?)") in err
    toml.write_text(MILLING.replace("diameter = 20", "diameter = 20000"), encoding="utf-8")
    assert main(["path", "--machine", "3-rps", "--path", str(f), "--milling", str(toml), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "diameter = 20000 mm, over 1000 mm: the file's lengths are in mm (values in µm?)" in err
    assert "in m here" not in err and err.count("pmstiff: warning:") == 1
    toml.write_text(MILLING, encoding="utf-8")
    assert main(["path", "--machine", "3-rps", "--path", str(f), "--milling", str(toml), "--out", str(out)]) == 0
    assert "warning" not in capsys.readouterr().err


def test_place_moves_the_path_first(tmp_path, capsys):
    f, path = _path(tmp_path)
    out = tmp_path / "r.csv"
    assert main(["path", "--machine", "3-rps", "--path", str(f), "--wrench", ",".join(map(str, W)),
                 "--place", "rx=-10:10,ry=-10:10", "--out", str(out)]) == 0
    assert "placement: rx " in capsys.readouterr().out
    m = gallery.build("3-rps")
    p = m.place_path(path, W, over={"rx": (-np.radians(10), np.radians(10)), "ry": (-np.radians(10), np.radians(10))})
    got = _read(out)
    assert np.allclose(got["rx_deg"], np.degrees(path["rx"] + p.offset["rx"]), rtol=1e-10, atol=1e-9)
    assert abs(np.sqrt(got["ex_mm"] ** 2 + got["ey_mm"] ** 2 + got["ez_mm"] ** 2).max() - p.error * 1e3) <= 1e-8 * p.error * 1e3
    assert main(["path", "--machine", "3-rps", "--path", str(f), "--wrench", ",".join(map(str, W)),
                 "--place", "rx=-10", "--out", str(tmp_path / "s.csv")]) == 2
    assert "--place 'rx=-10': 'rx=-10' is not name=low:high" in capsys.readouterr().err
