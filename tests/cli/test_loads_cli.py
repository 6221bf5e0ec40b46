"""``deform --gravity`` and ``deform --nonlinear``: the CLI's mm and rad are 1e3 × the API's metres
(and its radians), for a gallery machine and the 2UPR–2PRU, and without the options nothing changes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pmstiff import Design, Manipulator
from pmstiff.cli.entry import main
from pmstiff.machines import gallery

W = [10.0, -20.0, -1000.0, 5.0, 0.0, 2.0]
RPS = ["deform", "--machine", "3-rps", "--task", "z=650,rx=5,ry=-3", "--wrench", ",".join(map(str, W))]


@pytest.fixture(scope="module")
def rps():
    m = gallery.build("3-rps")
    return m, m.assemble(task={"z": 0.65, "rx": np.radians(5), "ry": np.radians(-3)})


def _json(capsys, argv):
    assert main(argv + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _cli(D):
    return np.r_[1e3 * np.asarray(D[:3]), D[3:]]


def test_gravity_adds_the_weight_as_the_api_does(capsys, rps):
    m, q = rps
    for flag, g in (("--gravity", (0, 0, -9.81)), ("--gravity=3,0,-20", (3, 0, -20))):
        out = _json(capsys, RPS + [flag])
        D = m.deformation(q, W, gravity=g)
        got = out["deformation"]["translation_mm"] + out["deformation"]["rotation_rad"]
        assert np.allclose(got, _cli(D), rtol=1e-9, atol=0)
        assert out["gravity_m_s2"] == list(map(float, g))
        # the weight moves the platform: the option is not a no-op
        assert np.abs(D - m.deformation(q, W)).max() > 1e-3 * np.abs(D).max()
        assert out["kappa_per_J"] == pytest.approx(1 / float(np.dot(W, m.deformation(q, W))), rel=1e-9)


def test_without_the_options_nothing_changes(capsys, rps):
    m, q = rps
    out = _json(capsys, RPS)
    assert "gravity_m_s2" not in out and "nonlinear" not in out
    got = out["deformation"]["translation_mm"] + out["deformation"]["rotation_rad"]
    assert np.allclose(got, _cli(m.deformation(q, W)), rtol=1e-9, atol=0)
    assert main(RPS) == 0
    text = capsys.readouterr().out
    assert "gravity" not in text and "nonlinear" not in text


def test_nonlinear_beside_the_linear_solution(capsys, rps):
    m, q = rps
    w = 50 * np.array(W)
    argv = RPS[:-1] + [",".join(map(str, w)), "--gravity", "--nonlinear", "--elements", "2", "--steps", "3"]
    out = _json(capsys, argv)
    eq = m.equilibrium(q, w, gravity=(0, 0, -9.81), steps=3, elements=2, estimate=False)
    nl = out["nonlinear"]
    assert np.allclose(nl["translation_mm"] + nl["rotation_rad"], _cli(eq.D), rtol=1e-9, atol=0)
    lin = np.array(out["deformation"]["translation_mm"] + out["deformation"]["rotation_rad"])
    assert np.allclose(lin, _cli(m.deformation(q, w, gravity=(0, 0, -9.81))), rtol=1e-9, atol=0)
    scale = np.repeat([np.abs(lin[:3]).max(), np.abs(lin[3:]).max()], 3)
    assert np.allclose(nl["difference_percent"], 100 * (_cli(eq.D) - lin) / scale, rtol=1e-9, atol=1e-12)
    assert (nl["elements"], nl["steps"], nl["load_factor"], nl["limit"]) == (2, 3, 1.0, False)
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "load factor reached 1 (full load reached)" in text and "dtheta (rad)" in text


def test_the_2upr_2pru_goes_through_its_mechanism(capsys):
    w = [100.0] * 6
    out = _json(capsys, ["deform", "--z", "600", "--beta", "30", "--gamma", "30", "--wrench", "100,100,100,100,100,100",
                         "--gravity"])
    m = Manipulator(Design()).mechanism
    q = m.assemble(task={"z": 0.6, "ry": np.radians(30), "rx": np.radians(30)})
    D = m.deformation(q, w, gravity=(0, 0, -9.81))
    assert np.allclose(out["deformation"]["translation_mm"] + out["deformation"]["rotation_rad"], _cli(D),
                       rtol=1e-9, atol=0)


@pytest.mark.parametrize("extra, words", [
    (["--gravity=0,0"], "--gravity=0,0: expected three"),
    (["--gravity=a,b,c"], "expected three comma-separated finite numbers"),
    (["--gravity=0,0,nan"], "expected three comma-separated finite numbers"),
    (["--nonlinear", "--elements", "0"], "--elements 0: expected a whole number from 1"),
    (["--nonlinear", "--steps", "x"], "--steps x: expected a whole number from 1"),
    (["--elements", "4"], "--elements: options of --nonlinear"),
])
def test_bad_values_are_one_line_errors(capsys, extra, words):
    assert main(RPS + extra) == 2
    err = capsys.readouterr().err
    assert err.startswith("pmstiff: error: ") and words in err and err.count("\n") == 1


def test_a_limit_point_is_reported_against_the_linear_solution_at_that_load_factor(capsys):
    m = gallery.build("3-rps")
    w = 10 * np.array([2e4, -1e4, -5e4, 2e3, 1e3, 0.0])             # past the 3-RPS's limit load
    argv = ["deform", "--machine", "3-rps", "--task", "z=650,rx=0,ry=0", "--wrench", ",".join(map(str, w)),
            "--nonlinear", "--elements", "1", "--steps", "5"]
    nl = _json(capsys, argv)["nonlinear"]
    eq = m.equilibrium(m.home, w, steps=5, elements=1, estimate=False)
    assert eq.limit and 0 < eq.load_factor < 1
    assert nl["limit"] and nl["load_factor"] == pytest.approx(eq.load_factor, rel=1e-12)
    assert nl["message"] == eq.message and "limit point at load factor" in nl["message"]
    lin = eq.load_factor * _cli(m.deformation(m.home, w))
    scale = np.repeat([np.abs(lin[:3]).max(), np.abs(lin[3:]).max()], 3)
    assert np.allclose(nl["difference_percent"], 100 * (_cli(eq.D) - lin) / scale, rtol=1e-6, atol=1e-9)
    assert main(argv) == 0
    out = capsys.readouterr()
    assert f"linear × {eq.load_factor:.6g}" in out.out and "limit point at load factor" in out.out


def test_the_nonlinear_default_is_the_api_s_converged_default(capsys, rps):
    """`deform --nonlinear` without --elements refines as `Mechanism.equilibrium` does (docs/loads.md 5)."""
    m, q = rps
    w = np.array([2e4, -1e4, -5e4, 2e3, 1e3, 0.0])
    doc = _json(capsys, RPS[:-1] + [",".join(map(str, w)), "--nonlinear", "--steps", "5"])["nonlinear"]
    eq = m.equilibrium(q, w, steps=5)
    assert doc["elements"] == eq.elements >= 4 and doc["estimated_error"] == pytest.approx(eq.error, rel=1e-12)
    assert doc["estimated_error"] < 0.005
    np.testing.assert_allclose(doc["translation_mm"], 1e3 * eq.D[:3], rtol=1e-12)
