"""`pmstiff modes`: the frequency table of a machine at a pose, and where each mode moves."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pmstiff.cli import main
from pmstiff.cli.modes import describe


def test_modes_json_is_the_api(capsys):
    from pmstiff.machines.gallery import resolve
    assert main(["modes", "--machine", "3-rps", "--task", "z=600,rx=5,ry=0", "--count", "4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    m = resolve("3-rps")
    q = m.assemble(task={"z": 0.6, "rx": np.radians(5.0), "ry": 0.0})
    modes = m.modes(q, 4)
    assert [r["mode"] for r in out["modes"]] == [1, 2, 3, 4]
    assert np.allclose([r["frequency_Hz"] for r in out["modes"]], modes.frequencies, rtol=1e-12)
    assert out["schema"] == "pmstiff.modes/1"
    assert out["pose"] == pytest.approx({"z_mm": 600.0, "rx_deg": 5.0, "ry_deg": 0.0})          # as deform --json
    for r, s in zip(out["modes"], modes.shapes):
        assert r == {**r, **describe(s, m.length_scale)}


def test_table_names_the_motion(capsys):
    assert main(["modes", "--machine", "3-rps", "--count", "3"]) == 0
    text = capsys.readouterr().out
    assert "mode   frequency (Hz)" in text and len(text.strip().splitlines()) == 3 + 3
    # The 3-RPS's three lowest modes at home: two sways in the xy-plane (one frequency, so any two
    # perpendicular directions) and the spin about z (its soft ones). A direction off the base axes is
    # named by its components, a rotation "about" its axis.
    rows = text.splitlines()[3:]
    assert all("translation along (" in r for r in rows[:2]) and "rotation about +z (100 %" in rows[2]
    d = [np.array([float(v.replace("−", "-")) for v in r.split("along (")[1].split(")")[0].split(", ")]) for r in rows[:2]]
    assert abs(d[0] @ d[1]) < 0.02 and abs(d[0][2]) < 0.01 and abs(d[1][2]) < 0.01


def test_describe():
    r = describe(np.array([0.0, 0.0, -2.0, 0.01, 0.0, 0.0]), 0.5)     # |v|² = 4 against (0.005)²
    assert r["kind"] == "translation" and r["axis"] == "-z"
    assert r["share"] == pytest.approx(4 / (4 + 0.005 ** 2), rel=1e-12)
    r = describe(np.array([0.01, 0.0, 0.0, 0.0, 3.0, 4.0]), 1.0)
    assert r["kind"] == "rotation" and r["axis"] == "+z" and np.allclose(r["direction"], [0, 0.6, 0.8])


@pytest.mark.parametrize("argv, words", [(["modes"], "--machine"), (["modes", "--machine", "3-rps", "--count", "0"],
                                                                        "--count 0"),
                                          (["modes", "--machine", "3-rps", "--count", "40"], "count = 40")])
def test_bad_input_is_one_line(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("pmstiff: error:") and words in err and "\n" not in err


def test_elements_option_and_json_fields(capsys):
    from pmstiff.machines.gallery import resolve
    assert main(["modes", "--machine", "3-rps", "--count", "3", "--elements", "0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    m = resolve("3-rps")
    light = m.modes(m.home, 3, elements=0)
    assert out["elements"] == 0 and out["discretisation_error"] is None
    assert np.allclose([r["frequency_Hz"] for r in out["modes"]], light.frequencies, rtol=1e-12)
    assert np.allclose([r["platform_energy_share"] for r in out["modes"]], light.platform_share, rtol=1e-12)
    # the gallery 3-RPS's legs weigh 14 % of the moving mass: by default they carry it along them
    assert main(["modes", "--machine", "3-rps", "--count", "6"]) == 0
    text = capsys.readouterr().out
    assert "each member 16 springs carrying its mass" in text and "a mode of member leg" in text
    assert main(["modes", "--machine", "3-rps", "--elements", "40"]) == 2
    assert "elements = 40" in capsys.readouterr().err


def test_tool_describes_the_tools_motion(capsys):
    """``--tool X,Y,Z``: each mode described by the tool's twist, the platform's at o carried by hand
    (v_t = v_o + ω × r, r = R·offset); the frequencies do not change."""
    from pmstiff.machines.gallery import resolve
    argv = ["modes", "--machine", "3-rps", "--task", "z=600,rx=5,ry=0", "--count", "4", "--json"]
    assert main(argv + ["--tool", "0,0,-300"]) == 0
    out = json.loads(capsys.readouterr().out)
    m = resolve("3-rps")
    q = m.assemble(task={"z": 0.6, "rx": np.radians(5.0), "ry": 0.0})
    modes = m.modes(q, 4)
    r = m.placement(q, "platform").rotation @ np.array([0.0, 0.0, -0.3])
    assert out["at"] == "tool"
    assert np.allclose([row["frequency_Hz"] for row in out["modes"]], modes.frequencies, rtol=1e-12)
    for row, s in zip(out["modes"], modes.shapes):
        carried = np.r_[s[:3] + np.cross(s[3:], r), s[3:]]
        d = describe(carried, m.length_scale)
        assert row["kind"] == d["kind"] and row["share"] == pytest.approx(d["share"], abs=1e-9)
        assert abs(abs(np.dot(row["direction"], d["direction"])) - 1) < 1e-9
    assert main(argv) == 0 and json.loads(capsys.readouterr().out)["at"] == "o"
