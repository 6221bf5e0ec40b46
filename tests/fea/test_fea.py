"""OpenSees frame models against the analytic model and closed-form beam results."""

import argparse
import sys

import numpy as np
import pytest

from pmstiff import ConvergenceError, InputError
from pmstiff.data import paper_tables
from pmstiff.machines.upr_pru.kinematics import random_reachable_poses
from pmstiff.machines.upr_pru.stiffness import deformation as analytic
from tests.support import require_module

pytestmark = pytest.mark.fe

HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"
CASES = paper_tables()["table2_cases"]
#: Mattiasson (1981), cantilever under a dead tip load, P·L²/EI = 1: u/L, v/L, tip angle.
MATTIASSON_1 = (0.05643, 0.30172, 0.46135)


def ops():
    return require_module("openseespy.opensees", HINT)


def pose(case):
    return case["z"] / 1e3, case["beta"], case["gamma"], np.array(case["wrench"], float)


def rel(D, ref):
    from pmstiff.fea import relative_errors
    return max(relative_errors(D, ref))


# -- linear model ------------------------------------------------------------------------

def test_linear_fe_matches_analytic_table2_and_random(design):
    ops()
    from pmstiff import fea
    for case in CASES:
        D = fea.deformation(design, *pose(case))
        assert rel(D, analytic(design, *pose(case))) < 2e-5, case["case"]   # bound 1e-4
    z, b, g = random_reachable_poses(design, 6, seed=7)
    w = np.random.default_rng(3).uniform(-100, 100, (6, 6))
    D = fea.deformation(design, z, b, g, w)                                 # batch of 6 solves
    ref = analytic(design, z, b, g, w)
    for k in range(6):
        assert rel(D[k], ref[k]) < 2e-5, (z[k], b[k], g[k])
    # scalar call = one entry of the batch
    np.testing.assert_allclose(fea.deformation(design, z[2], b[2], g[2], w[2]), D[2], rtol=1e-12,
                               atol=1e-18)


def test_linear_case1_is_pure_axial(design):
    ops()
    from pmstiff import fea
    D = fea.deformation(design, *pose(CASES[0]))
    # symmetric pose under an axial load: only δz, and the other components vanish
    assert D[2] == pytest.approx(analytic(design, *pose(CASES[0]))[2], rel=1e-5)
    assert np.all(np.abs(D[[0, 1]]) < 1e-6 * D[2]) and np.all(np.abs(D[3:]) < 1e-12)


def test_cantilever_timoshenko_closed_form(design):
    ops()
    from pmstiff.fea import cantilever_tip
    E, G, A, I, J = design.E, design.G, design.area, design.inertia, design.polar_inertia
    As, L = design.k_shear * A, 0.67
    P, T, N = 1000.0, 50.0, 2000.0
    for n in (1, 8):
        tip = cantilever_tip(E, G, A, I, J, As, L, (N, P, -P, T, 0, 0), elements=n)
        bend = P * L**3 / (3 * E * I) + P * L / (G * As)
        np.testing.assert_allclose(tip[:4], [N * L / (E * A), bend, -bend, T * L / (G * J)], rtol=1e-10)
        np.testing.assert_allclose(tip[4:], [P * L**2 / (2 * E * I), P * L**2 / (2 * E * I)], rtol=1e-10)


def test_penalty_and_mesh_convergence(design):
    ops()
    from pmstiff.fea import convergence_study
    st = convergence_study(design, *pose(CASES[2]), elements=(1, 2, 4, 8),
                           penalties=(1e2, 1e3, 1e4, 1e5, 1e6))
    err = np.array([max(p["err_translation"], p["err_rotation"]) for p in st["penalty"]])
    assert np.all(np.diff(err) < 0)                               # monotonic in the penalty
    # first order in 1/penalty: each decade of penalty buys a decade of accuracy
    np.testing.assert_allclose(err[:-1] / err[1:], 10.0, rtol=0.05)
    mesh = np.array([max(m["err_translation"], m["err_rotation"]) for m in st["mesh"]])
    assert np.all(mesh < 1e-5)                     # exact element: no mesh dependence
    assert np.ptp(mesh) < 0.1 * mesh.max()


def test_bad_options(design):
    ops()
    from pmstiff import fea
    with pytest.raises(InputError, match="elements"):
        fea.deformation(design, *pose(CASES[2]), elements=0)
    with pytest.raises(InputError, match="penalty"):
        fea.deformation(design, *pose(CASES[2]), penalty=-1.0)


def test_missing_openseespy_gives_install_hint(monkeypatch, capsys):
    from pmstiff import fea
    from pmstiff.cli.entry import main
    monkeypatch.setitem(sys.modules, "openseespy.opensees", None)
    monkeypatch.setitem(sys.modules, "openseespy", None)
    with pytest.raises(ImportError, match=r"pip install 'pmstiff\[fea\]'.*libblas3 liblapack3"):
        fea.opensees()
    # The command says so in one error line (an InputError since 0.2, printed by main).
    assert main(["validate", "--fea"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("pmstiff: error: the FE checks need openseespy")


# -- nonlinear model ---------------------------------------------------------------------

def elastica_beam(design):
    """Link section made inextensible and shear-rigid, to compare with the elastica."""
    return (design.E, design.G, 1e4 * design.area, design.inertia, design.polar_inertia, 1.0, 0.67)


def test_corotational_cantilever_end_moment_and_elastica(design):
    ops()
    from pmstiff.fea.corotational import cantilever
    props = elastica_beam(design)
    EI, L = design.E * design.inertia, 0.67
    # end moment φ·EI/L: an arc of angle φ, tip at L·(sin φ, 1 − cos φ)/φ; 2π closes the circle.
    # n corotational elements give the inscribed polygon of chords L/n exactly (no axial force).
    n = 32
    phis = np.array([0.25, 0.5, 1.0]) * 2 * np.pi
    tip = cantilever(*props, (0, 0, 0, 0, 0, 2 * np.pi * EI / L), factors=phis / (2 * np.pi),
                     elements=n)
    np.testing.assert_allclose(tip[:, 5], phis, rtol=1e-9)
    mid = (np.arange(n) + 0.5)[None, :] * phis[:, None] / n
    polygon = L / n * np.stack([np.cos(mid).sum(1), np.sin(mid).sum(1)], -1)
    np.testing.assert_allclose(tip[:, :2], polygon, atol=1e-9 * L)
    arc = L * np.stack([np.sin(phis) / phis, (1 - np.cos(phis)) / phis], -1)
    np.testing.assert_allclose(tip[:, :2], arc, atol=(2 * np.pi / n) ** 2 / 12 * L)
    assert np.hypot(tip[-1, 0], tip[-1, 1]) < 1e-8 * L
    # dead tip load P·L²/EI = 1 against Mattiasson's table
    tip = cantilever(*props, (0, EI / L**2, 0, 0, 0, 0), elements=32)[-1]
    np.testing.assert_allclose([1 - tip[0] / L, tip[1] / L, tip[5]], MATTIASSON_1, atol=2e-5)


def test_corotational_mesh_convergence_monotonic(design):
    ops()
    from pmstiff.fea.corotational import cantilever
    from pmstiff.report.checks import elastica
    props = elastica_beam(design)
    ref = np.array(elastica(10.0))
    np.testing.assert_allclose(ref[:2], (0.55500, 0.81061), atol=1e-5)      # Mattiasson, PL²/EI = 10
    EI, L = design.E * design.inertia, 0.67
    err = []
    for n in (4, 8, 16, 32):
        tip = cantilever(*props, (0, 10 * EI / L**2, 0, 0, 0, 0), elements=n)[-1]
        err.append(np.max(np.abs([1 - tip[0] / L - ref[0], tip[1] / L - ref[1], tip[5] - ref[2]])))
    err = np.array(err)
    assert np.all(np.diff(err) < 0)
    np.testing.assert_allclose(err[1:] / err[:-1], 0.25, rtol=0.1)             # second order
    assert err[-1] < 2e-4


def test_nonlinear_model_linear_limit_and_central_difference(design):
    ops()
    from pmstiff.fea.paper_nonlinear import deformation_path
    z, b, g, w = pose(CASES[3])
    ref = analytic(design, z, b, g, w)
    small = deformation_path(design, z, b, g, w, (1e-6,))["D"][0] / 1e-6
    assert rel(small, ref) < 1e-4                      # joints as soft/stiff beams: 1e-5
    lam = 0.02
    plus = deformation_path(design, z, b, g, w, (lam,))["D"][0]
    minus = deformation_path(design, z, b, g, w * -1, (lam,))["D"][0]
    one_sided = rel(plus / lam, ref)
    central = rel((plus - minus) / (2 * lam), ref)     # the quadratic term cancels
    assert 1e-3 < one_sided < 1e-2
    assert central < 0.05 * one_sided


def test_case4_load_sweep_and_thresholds(design):
    ops()
    from pmstiff.fea.paper_nonlinear import deformation, load_sweep, threshold
    z, b, g, w = pose(CASES[3])
    sw = load_sweep(design, z, b, g, w, factors=(0.01, 0.03, 0.1, 0.3, 1.0))
    assert sw["converged"] and sw["reached"] == pytest.approx(1.0)
    err = sw["err_max"]
    assert np.all(np.diff(err) > 0)
    np.testing.assert_allclose(err[1] / err[0], 3.0, rtol=0.1)          # linear in the load
    assert err[0] < 0.01 and err[-1] > 0.05
    t1, t5 = sw["thresholds"][0.01], sw["thresholds"][0.05]
    assert 0.03 < t1 < 0.1 < t5 < 1.0
    assert threshold(sw["factors"], err, 10.0) is None
    # the load-step size does not change the converged solution
    D = deformation(design, z, b, g, w, max_step=0.1)
    np.testing.assert_allclose(D, sw["nonlinear"][-1], rtol=1e-6, atol=1e-9)
    with pytest.raises(InputError, match="load factors"):
        load_sweep(design, z, b, g, w, factors=(0.5, 0.1))


def test_convergence_error_reports_factor(design):
    ops()
    from pmstiff.fea.paper_nonlinear import deformation
    z, b, g, w = pose(CASES[3])
    with pytest.raises(ConvergenceError, match="load factor"):
        deformation(design, z, b, g, 1e3 * w, max_step=0.05, min_step=1e-3)  # far beyond collapse


# -- validate module ---------------------------------------------------------------------

def test_validate_linear_table_and_cli(design, capsys):
    ops()
    from pmstiff.report import checks as validate
    rows = validate.linear_table(design, validate.table2_poses())
    assert [r["case"] for r in rows] == [1, 2, 3, 4]
    ansys = paper_tables()["table3_deformation"]["fea_ansys_beam188"]
    for r in rows:
        assert max(r["err_translation"], r["err_rotation"]) < 2e-5
        np.testing.assert_array_equal(r["paper_fea"], ansys[str(r["case"])])
        assert r["time_fea"] > 0 and r["time_analytic"] > 0
    parser = argparse.ArgumentParser()
    from pmstiff.cli import validate as cli_validate
    cli_validate.register(parser.add_subparsers())
    args = parser.parse_args(["validate", "--fea", "--poses", "2"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    d4 = 1e3 * rows[3]["fea"][0]
    assert f"| 4 | δx (mm) | {1e3 * rows[3]['analytic'][0]:.6g} | {d4:.6g} | -25.825 |" in out
    assert "| 2 random reachable poses |" in out


def test_validate_nonlinear_section(design):
    ops()
    from pmstiff.report import checks as validate
    st = validate.nonlinear_study(design, factors=(0.01, 0.1, 1.0), mesh=(8,))
    assert st["case4"]["converged"]
    assert all(c["error"] < 1e-3 for c in st["cantilever"])
    assert max(st["linear_limit"]) < 1e-4
    c4 = st["case4"]
    np.testing.assert_allclose(c4["linear"], analytic(design, *pose(CASES[3])), rtol=1e-12)
    assert c4["err_translation"] > 0.05                 # case 4 is far from linear
    secs = validate.sections(design, fea=False, nonlinear=True)
    assert [s.title for s in secs] == ["Large deformation: nonlinear FE against the linear model"]
    text = "\n".join(secs[0].lines)
    assert "passes 1 % at load factor" in text and "| 1 | 6e+04 |" in text and "Fx = " in text
