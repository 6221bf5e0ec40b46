"""Design sweeps and the NSGA-II synthesis against direct computations."""

import numpy as np
import pytest

pytest.importorskip("xarray")

import importlib

from pmstiff import Design, DesignError, InputError
from pmstiff.cli.entry import main
from pmstiff.explore.sweep import UPR_PRU, Evaluator, plan, sweep
from pmstiff.machines.upr_pru import batch

opt = importlib.import_module("pmstiff.explore.optimize")
W = np.array([100.0, 50.0, 100.0, 20.0, 100.0, 10.0])
DESIGNS = [Design(), Design(l1=0.2, l2=0.35, l=0.62, d=0.04, name="narrow")]
Z = np.array([0.45, 0.6, 0.75])


def test_sweep_equals_direct_kernel_calls_and_reductions():
    ds = sweep(DESIGNS, Z, W, step_deg=10.0)
    ang = np.radians(np.arange(-40, 41, 10.0))
    assert ds.kappa.dims == ("design", "z", "beta", "gamma") and ds.kappa.shape == (2, 3, 9, 9)
    assert ds.beta.values.tolist() == list(range(-40, 41, 10)) and ds.z.values.tolist() == Z.tolist()
    for i, d in enumerate(DESIGNS):
        r = batch.kappa_grid(d, Z, ang, ang, W, compliance=True)
        assert np.array_equal(ds.kappa.values[i], r.kappa, equal_nan=True)
        assert np.array_equal(ds.cause.values[i], r.cause)
        ok = r.cause == 0
        assert 0 < ok.sum() < ok.size
        assert float(ds.kappa_mean[i]) == pytest.approx(r.kappa[ok].mean(), rel=1e-13)
        assert float(ds.kappa_min[i]) == r.kappa[ok].min() and float(ds.kappa_max[i]) == r.kappa[ok].max()
        assert float(ds.compliance_t_max[i]) == np.nanmax(r.compliance_t)
        assert float(ds.compliance_r_max[i]) == np.nanmax(r.compliance_r)
        assert float(ds.reachable_fraction[i]) == pytest.approx((r.cause != 1).mean(), abs=1e-15)
        assert float(ds.valid_fraction[i]) == pytest.approx(ok.mean(), abs=1e-15)
        assert str(ds.digest.values[i]) == d.digest() and float(ds.l.values[i]) == d.l
        assert str(ds.name.values[i]) == d.name
    # The worst translational compliance is an eigenvalue of C_M's block at some valid pose.
    K, _ = batch.stiffness(DESIGNS[0], *np.meshgrid(Z, ang, ang, indexing="ij"))
    C = np.linalg.inv(K[np.isfinite(K).all((-1, -2))])
    assert float(ds.compliance_t_max[0]) == pytest.approx(np.linalg.eigvalsh(C[:, :3, :3])[:, -1].max(), rel=1e-9)


def test_chunking_does_not_change_a_bit_and_netcdf_round_trips(tmp_path):
    import xarray as xr
    a = sweep(DESIGNS, Z, W, step_deg=10.0)
    b = sweep(DESIGNS, Z, W, step_deg=10.0, task_poses=50)        # one height per task
    assert len(plan(2, 3, 81, 50)) == 6 and len(plan(2, 3, 81)) == 2
    xr.testing.assert_identical(a, b)
    a.to_netcdf(tmp_path / "s.nc")
    with xr.open_dataset(tmp_path / "s.nc") as c:
        assert np.array_equal(c.kappa.values, a.kappa.values, equal_nan=True)
        assert np.array_equal(c.cause.values, a.cause.values)
        assert c.digest.values.tolist() == a.digest.values.tolist()
        assert c.attrs["wrench_N_Nm"].tolist() == W.tolist()


def _reference_evaluate(design, z, beta, gamma, wrench):
    """The numpy path (stiffness.evaluate, per pose) as a sweep evaluator: an independent route."""
    from pmstiff.core.stiffness.conditioning import is_singular
    from pmstiff.machines.upr_pru.stiffness import evaluate
    Zg, Bg, Gg = np.meshgrid(z, beta, gamma, indexing="ij")
    s = evaluate(design, Zg, Bg, Gg, on_unreachable="nan", on_singular="nan")
    K = s.K_M
    ok = np.isfinite(K).all((-1, -2)) & ~is_singular(np.where(np.isfinite(K), K, 0))
    C = np.linalg.inv(np.where(ok[..., None, None], K, np.eye(6)))
    kappa = np.where(ok, 1 / np.einsum("i,...ij,j->...", wrench, C, wrench), np.nan)
    cause = np.where(~s.reachable, 1, np.where(ok, 0, 2)).astype(np.int8)
    ct = np.where(ok, np.linalg.eigvalsh(C[..., :3, :3])[..., -1], np.nan)
    cr = np.where(ok, np.linalg.eigvalsh(C[..., 3:, 3:])[..., -1], np.nan)
    return kappa, cause, np.nanmax(ct, axis=(1, 2)), np.nanmax(cr, axis=(1, 2))


def test_a_plugged_in_evaluator_gives_the_same_sweep():
    ref = Evaluator("2UPR-2PRU (numpy reference)", _reference_evaluate, UPR_PRU.fields, UPR_PRU.digest)
    a = sweep(DESIGNS, Z, W, step_deg=10.0)
    b = sweep(DESIGNS, Z, W, step_deg=10.0, evaluator=ref)
    assert b.attrs["machine"] == "2UPR-2PRU (numpy reference)"
    assert np.array_equal(a.cause.values, b.cause.values)
    ok = a.cause.values == 0
    assert np.abs(a.kappa.values[ok] / b.kappa.values[ok] - 1).max() < 1e-10
    for key in ("kappa_mean", "kappa_min", "compliance_t_max", "compliance_r_max", "reachable_fraction"):
        assert np.allclose(a[key].values, b[key].values, rtol=1e-9, atol=0), key


@pytest.mark.parametrize("kwargs, match", [
    ({"designs": []}, "at least one design"), ({"designs": ["x"]}, "Design"),
    ({"heights": [0.5, -1]}, "positive heights"), ({"heights": "a"}, "heights"),
    ({"wrench": np.zeros(6)}, "non-zero"), ({"scheduler": "udp://x"}, "scheduler"),
    ({"step_deg": 0.0}, "step_deg"), ({"heights": np.linspace(0.4, 0.8, 5000), "step_deg": 0.5}, "at most"),
    ({"progress": "no"}, r"^progress = 'no': expected True or False$"),
])
def test_sweep_bad_input(kwargs, match):
    args = {"designs": DESIGNS, "heights": Z, "wrench": W, "step_deg": 10.0, **kwargs}
    with pytest.raises(InputError, match=match):
        sweep(**args)


def test_sweep_cli_with_toml_and_csv(tmp_path, capsys):
    import xarray as xr
    toml = tmp_path / "d.toml"
    toml.write_text('[[design]]\nname = "Table 1 (paper)"\n\n[[design]]\nname = "narrow"\nl1 = 0.2\nl2 = 0.35\n'
                    "l = 0.62\nd = 0.04\n", encoding="utf-8")
    csv = tmp_path / "d.csv"
    csv.write_text("name,l1,l2,l,d,z_min\nTable 1 (paper),,,,,\nnarrow,0.2,0.35,0.62,0.04,0.45\n", encoding="utf-8")
    for src in (toml, csv):
        out = tmp_path / f"{src.stem}{src.suffix[1:]}.nc"
        assert main(["sweep", "--designs", str(src), "--out", str(out), "--z", "450:750:150",
                     "--wrench", "100,50,100,20,100,10", "--step", "10", "--quiet"]) == 0
        with xr.open_dataset(out) as ds:
            direct = sweep(DESIGNS, Z, W, step_deg=10.0)
            assert np.array_equal(ds.kappa.values, direct.kappa.values, equal_nan=True)
            assert ds.digest.values.tolist() == [d.digest() for d in DESIGNS]
    text = capsys.readouterr().out
    assert "design 1 'narrow'" in text and "wrote" in text
    bad = tmp_path / "bad.toml"
    bad.write_text("[[design]]\nl9 = 1\n", encoding="utf-8")
    assert main(["sweep", "--designs", str(bad), "--out", str(tmp_path / "x.nc")]) == 2
    assert main(["sweep", "--designs", str(toml), "--out", str(tmp_path / "x.txt")]) == 2
    assert main(["sweep", "--designs", str(toml), "--z", "-5", "--out", str(tmp_path / "x.nc")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(e.startswith("pmstiff: error: ") for e in err)
    assert "l9" in err[0] and ".nc" in err[1] and "--z" in err[2]
    assert not (tmp_path / "x.nc").exists()


def test_load_designs_errors(tmp_path):
    from pmstiff.io.designs import load_designs
    (tmp_path / "a.csv").write_text("l1\nfoo\n", encoding="utf-8")
    with pytest.raises(DesignError, match="expected a number"):
        load_designs(tmp_path / "a.csv")
    with pytest.raises(DesignError, match="does not exist"):
        load_designs(tmp_path)
    (tmp_path / "b.toml").write_text("l1 = 0.3\n", encoding="utf-8")
    with pytest.raises(DesignError, match=r"\[\[design\]\]"):
        load_designs(tmp_path / "b.toml")


def test_objectives_of_table1_by_direct_computation():
    from pmstiff.data import paper_tables
    heights = (0.45, 0.6, 0.75)
    loads = opt.paper_loads()
    t = paper_tables()
    raw = [t["figure8_loads"][k] for k in "abcdefg"] + [c["wrench"] for c in t["table2_cases"]]
    # Every paper load appears once, as its direction scaled to |W| = 100.
    assert len(loads) == 8 and np.allclose(np.linalg.norm(loads, axis=1), 100)
    for w in raw:
        u = np.asarray(w, float) / np.linalg.norm(w)
        assert sum(np.allclose(u, v / 100, atol=1e-12) for v in loads) == 1
    F = opt.objectives([Design()], heights, 20.0)[0]
    ang = np.radians(np.arange(-40, 41, 20.0))
    worst = min(np.nanmin(batch.kappa_grid(Design(), heights, ang, ang, w).kappa) for w in loads)
    st = batch.kappa_grid(Design(), heights, ang, ang, loads[0]).cause
    d = Design()
    mass = 7850 * np.pi * d.d**2 / 4 * (2 * np.sqrt((d.l2 - d.l1)**2 + 0.75**2) + 2 * d.l)
    assert F[0] == pytest.approx(worst, rel=1e-13) and F[1] == pytest.approx((st != 1).mean(), abs=1e-15)
    assert F[2] == pytest.approx(mass, rel=1e-13)


def test_optimize_is_reproducible_and_writes_the_pareto_plot(tmp_path, capsys):
    kw = dict(generations=2, population=5, seed=3, step_deg=40.0, heights=(0.45, 0.75))
    a, b = opt.optimize(**kw), opt.optimize(**kw)
    assert np.array_equal(a.X, b.X) and np.array_equal(a.F, b.F) and a.evaluations == b.evaluations == 10
    assert np.array_equal(a.table1, opt.objectives([Design()], (0.45, 0.75), 40.0)[0])
    lo, hi = np.array(a.bounds.lower), np.array(a.bounds.upper)
    assert ((a.X >= lo) & (a.X <= hi)).all()
    # The Pareto set is non-dominated.
    assert not any(opt._dominates(a.F[i], a.F[j]) for i in range(len(a.F)) for j in range(len(a.F)))
    assert np.allclose(a.F, opt.objectives(a.pareto, (0.45, 0.75), 40.0), rtol=1e-12)
    from pmstiff.report.exploration import exploration_section  # the report's section of it
    sec = exploration_section(tmp_path / "r", generations=1, population=4, step_deg=40.0)
    assert sec.title == "Design exploration" and (tmp_path / "r" / "pareto.png").read_bytes()[:4] == b"\x89PNG"
    assert any("pareto.png" in line for line in sec.lines) and sec.summary[0].startswith("design exploration: ")
    assert [p.name for p in sec.files] == ["pareto.png", "pareto.csv"]
    assert main(["optimize", "--out", str(tmp_path / "o"), "--generations", "1", "--population", "4",
                 "--step", "40", "--z", "450,750", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "4 design evaluations in" in out and (tmp_path / "o" / "pareto.csv").is_file()
    with pytest.raises(InputError, match="population"):
        opt.optimize(population=2)


@pytest.mark.parametrize("kwargs, words", [({"progress": "no"}, "progress = 'no'"),
                                           ({"frequency": "yes"}, "frequency = 'yes'"),
                                           ({"frequency": 0}, "frequency = 0")])
def test_optimize_refuses_a_yes_no_option_that_is_not_a_bool(kwargs, words):
    """A string is truthy: ``frequency="no"`` ran the four-objective search. Refused before any work."""
    with pytest.raises(InputError, match=rf"^{words}: expected True or False$"):
        opt.optimize(generations=1, population=4, **kwargs)


@pytest.mark.slow
def test_a_1e8_pose_sweep_runs_in_under_2_gb():
    """Issue 12: memory stays bounded. A fresh process sweeps 1.03e8 poses (161 heights × 801 × 801
    at 0.1°) and reports its peak resident size; one height is checked against a direct kernel call."""
    import subprocess
    import sys
    from pathlib import Path
    # The peak resident size of this process alone: Linux copies the parent's resident size into a forked
    # child's high-water mark (and keeps it across exec), so it is reset first (clear_refs 5) and read as VmHWM.
    code = (
        "open('/proc/self/clear_refs', 'w').write('5')\n"
        "import numpy as np\n"
        "from pmstiff import Design\n"
        "from pmstiff.explore import sweep\n"
        "from pmstiff.machines.upr_pru import batch\n"
        "z = np.linspace(0.45, 0.75, 161)\n"
        "ds = sweep([Design()], z, np.full(6, 100.0), step_deg=0.1, limit_deg=40.0)\n"
        "peak = next(int(l.split()[1]) * 1024 for l in open('/proc/self/status') if l.startswith('VmHWM'))\n"
        "ang = np.radians(ds.beta.values)\n"
        "ref = batch.kappa_grid(Design(), z[80:81], ang, ang, np.full(6, 100.0)).kappa[0]\n"
        "same = np.array_equal(ds.kappa.values[0, 80], ref, equal_nan=True)\n"
        "print(ds.kappa.size, peak, same, float(ds.valid_fraction[0]))\n")
    src = Path(__file__).resolve().parents[2] / "src"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                         env={**__import__("os").environ, "PYTHONPATH": str(src)})
    assert out.returncode == 0, out.stderr[-2000:]
    n, peak, same, valid = out.stdout.split()
    assert int(n) == 161 * 801 * 801 > 1e8 and same == "True" and 0.5 < float(valid) < 1.0
    assert int(peak) < 2e9, f"peak resident size {int(peak) / 1e9:.2f} GB"


def test_optimize_with_the_lowest_frequency_as_a_fourth_objective(tmp_path, capsys):
    """A tiny run with --frequency: four objectives, the fourth the lowest natural frequency over the
    valid grid poses, checked for one Pareto design against Mechanism.modes pose by pose."""
    from pmstiff.machines import gallery
    from pmstiff.machines.upr_pru import workspace
    res = opt.optimize(generations=1, population=4, seed=3, step_deg=40.0, heights=(0.6,), frequency=True)
    assert res.F.shape[1] == 4 and res.table1.shape == (4,) and (res.F[:, 3] > 0).all()
    assert not any(opt._dominates(res.F[i], res.F[j]) for i in range(len(res.F)) for j in range(len(res.F)))
    d = res.pareto[0]
    values = {k: getattr(d, k) for k in opt.VARIABLES}
    m = gallery.build("2upr-2pru", **values)
    grid = workspace.orientation_grid(d, 0.6, np.full(6, 100.0), 40.0, 40.0)
    low = []
    for i, b in enumerate(grid.beta):
        for j, g in enumerate(grid.gamma):
            if grid.reachable[i, j] and np.isfinite(grid.kappa[i, j]):
                low.append(m.modes(m.assemble(task=dict(z=0.6, ry=b, rx=g)), 1).frequencies[0])
    assert len(low) >= 1 and res.F[0, 3] == pytest.approx(min(low), rel=1e-9)
    assert "highest-frequency Pareto design" in res.summary()[-1]
    assert main(["optimize", "--out", str(tmp_path / "o"), "--generations", "1", "--population", "4",
                 "--step", "40", "--z", "600", "--frequency", "--quiet"]) == 0
    header = (tmp_path / "o" / "pareto.csv").read_text().splitlines()[0]
    assert header.endswith("limb_mass_kg,lowest_frequency_Hz") and "lowest frequency" in capsys.readouterr().out
