"""The report's sections on loads (report/loads.py): Table 2's cases against the analytic Table 3 numbers
and the API, and a load–deflection curve whose points are the API's equilibria and the corotational
FE's path (or one line when the `fea` extra is missing). Small machines and coarse steps: fast."""

from __future__ import annotations

import re

import numpy as np
import pytest

from pmstiff import Design, Manipulator, gallery
from pmstiff.data import paper_tables
from pmstiff.machines.upr_pru.stiffness import deformation
from pmstiff.report import loads

W = np.array([2e4, -1e4, -5e4, 2e3, 1e3, 0.0])


def _rows(sec):
    """{(case, component): [linear, weight, nonlinear]} of the section's table."""
    out = {}
    for line in sec.lines:
        m = re.match(r"\| (\d) \| (\S+ \(\w+\)) \| (\S+) \| (\S+) \| (\S+) \|", line)
        if m:
            out[(int(m[1]), m[2])] = [float(m[k]) for k in (3, 4, 5)]
    return out


def test_table2_columns_are_the_analytic_numbers_the_weight_and_the_equilibrium():
    manip = Manipulator(Design())
    mech = manip.mechanism
    case = paper_tables()["table2_cases"][3]
    q = mech.assemble(task={"z": case["z"] / 1e3, "ry": case["beta"], "rx": case["gamma"]})
    w = np.array(case["wrench"], float)
    nl4 = mech.equilibrium(q, w, steps=2, elements=1, estimate=False).D
    rows = _rows(loads.table2_section(manip, case4=nl4, elements=1))
    assert len(rows) == 24
    lin = deformation(Design(), case["z"] / 1e3, case["beta"], case["gamma"], w)
    weight = lin + mech.deformation(q, w, gravity=(0, 0, -9.81)) - mech.deformation(q, w)
    to = np.array([1e3, 1e3, 1e3, 1, 1, 1])
    for k, name in enumerate(("δx (mm)", "δy (mm)", "δz (mm)", "δθ (rad)", "δφ (rad)", "δψ (rad)")):
        got = rows[(4, name)]
        assert got == pytest.approx([to[k] * lin[k], to[k] * weight[k], to[k] * nl4[k]], rel=1e-4)
    # case 1: a pure axial load; the weight (81 kg down) turns the 100 N upward deflection over
    c1 = paper_tables()["table2_cases"][0]
    q1 = mech.assemble(task={"z": c1["z"] / 1e3, "ry": 0.0, "rx": 0.0})
    dz = 1e3 * mech.deformation(q1, c1["wrench"], gravity=(0, 0, -9.81))[2]
    assert rows[(1, "δz (mm)")][1] == pytest.approx(dz, rel=1e-3) and dz < 0 < rows[(1, "δz (mm)")][0]


@pytest.mark.fe
def test_curve_points_are_the_apis_equilibria_and_the_fe_path(tmp_path):
    m = gallery.build("3-rps")
    s, D, end = loads.engine_path(m, m.home, W, steps=2, elements=1)
    # steps of 5×, halved when a step finds no equilibrium: the path stops short of 10× (a limit load)
    print(s, end)
    assert s[0] == 0.0 and len(s) >= 3 and np.all(np.diff(s) > 0) and s[-1] < 10.0
    assert f"no equilibrium found beyond {s[-1]:.4g}×" in end or "limit point" in end
    for f, d in zip(s[1:], D[1:]):
        assert np.allclose(d, m.equilibrium(m.home, f * W, steps=8, elements=1, estimate=False).D, rtol=1e-7, atol=1e-12)
    sec = loads.curve_section("test curve", m, m.home, W, "W", 2, tmp_path, "curve", elements=1,
                              path=(s, D, end))
    assert sec.files[0].is_file() and sec.files[0].stat().st_size > 1000
    text = " ".join(sec.lines)
    assert ("Corotational FE" in text) or ("Skipped, the corotational FE curve" in text)
    assert "{" not in text and "from 0 to 10× or the limit load" in text


def test_without_the_fea_extra_the_curve_says_so_in_one_line(tmp_path, monkeypatch):
    import pmstiff.fea.corotational as cr

    def missing(*args, **kwargs):
        raise ImportError("No module named 'openseespy'")
    monkeypatch.setattr(cr, "deformation_path", missing)
    m = gallery.build("3-rps")
    path = ([0.0, 1.0], [np.zeros(6), m.deformation(m.home, W)], "the full 1× reached")
    sec = loads.curve_section("test curve", m, m.home, W, "W", 1, tmp_path, "curve", elements=1, path=path)
    skipped = [line for line in sec.lines if "fea" in line]
    assert len(skipped) == 1 and "`fea` extra is not installed" in skipped[0]
    assert any("pip install 'pmstiff[fea]'" in line for line in sec.summary)


def test_the_curve_finds_the_limit_load_and_says_it_in_newtons():
    """Issue 24, 5.11: the curve said "no equilibrium found beyond 6.5×" where the engine's limit is at
    about 6.97× (elements=4; the corotational FE 6.88×). Checked here with one spring per member
    against an independent load stepping (other increments, the default smallest one)."""
    m = gallery.build("3-rps")
    s, D, end = loads.engine_path(m, m.home, W, steps=10, elements=1)
    eq = m.equilibrium(m.home, 10 * W, steps=16, elements=1)               # steps of 0.625×, to 1e-6 of 10×
    assert eq.limit and end.startswith(f"a limit point at {s[-1]:.4g}×")
    assert s[-1] == pytest.approx(10 * eq.load_factor, abs=2e-3)           # both to about 1e-3 × W
    force = [float(v) for v in end.split("F = (")[1].split(")")[0].split(", ")]
    assert np.allclose(force, s[-1] * W[:3], rtol=1e-3)
    # the motion in words: its larger part (rotation × the machine's size against translation) and its axis
    v, r = eq.limit_mode[:3], eq.limit_mode[3:] * m.length_scale
    big, part = ("rotation about (", eq.limit_mode[3:]) if r @ r > v @ v else ("translation along (", v)
    assert f"the platform's motion there mostly {big}" in end
    axis = np.array([float(x.replace("−", "-")) for x in end.split(big)[1].split(")")[0].split(", ")])
    assert np.allclose(axis, part / np.linalg.norm(part), atol=0.02)
