import os
import warnings

import numpy as np
import pytest
from scipy.optimize import brentq

from pmstiff import Design, InputError
from pmstiff.machines.upr_pru import workspace as ws
from pmstiff.machines.upr_pru.kinematics import assemble
from pmstiff.machines.upr_pru.stiffness import stiffness_index

W = np.full(6, 100.0)


def test_singular_beta_matches_a_root_search_and_pinocchio():
    d = Design()
    for z in (0.45, 0.6, 0.75):
        sb = ws.singular_beta(d, z)
        # Independent: zeros of the Eq. 4 radicand of limbs 3 and 4 found by bracketing.
        grid = np.linspace(-1.5, 1.5, 30001)
        ref = []
        for limb in (0, 1):
            m = assemble(d, z, grid, 0.0, on_unreachable="nan").margin[:, limb]
            for k in np.nonzero(np.sign(m[:-1]) != np.sign(m[1:]))[0]:
                ref.append(brentq(lambda b: d.l**2 - (z * np.tan(b) + (-1) ** (limb + 1) * d.l3 * np.cos(b)
                                                     - (-1) ** (limb + 1) * d.l4) ** 2, grid[k], grid[k + 1]))
        assert np.allclose(np.sort(ref), sb, atol=1e-10), z
    sb600 = ws.singular_beta(d, 0.6)
    inner = sb600[np.abs(sb600) < np.radians(45)]
    assert np.degrees(inner) == pytest.approx([-40, 40], abs=0.05)        # paper: β = ±40°
    sigma = ws.limb_rank_margin(d, 0.6, np.concatenate([inner, [0.0, 0.3]]))
    assert sigma[:2].min(-1).max() < 1e-12                                # one PRU limb loses rank
    assert sigma[2:].min() > 0.1                                          # both keep it elsewhere


def test_grid_masks_and_values():
    d = Design()
    g = ws.orientation_grid(d, 0.6, W, step_deg=5.0, limit_deg=40.0)
    assert g.beta_deg.tolist() == list(range(-40, 41, 5)) == g.gamma_deg.tolist()
    # At z = 600 mm the singular lines sit at ±39.99°: the ±40° columns are just out of reach.
    assert (~g.reachable[[0, -1]]).all() and g.reachable[1:-1].all()
    assert g.singular[[0, -1]].all() and not g.singular[1:-1].any()
    assert np.isnan(g.kappa[[0, -1]]).all() and np.isfinite(g.kappa[1:-1]).all()
    i, j = 3, 11
    assert g.kappa[i, j] == pytest.approx(float(stiffness_index(d, 0.6, g.beta[i], g.gamma[j], W)), rel=1e-12)
    assert np.isfinite(g.condition[1:-1]).all() and (g.condition[1:-1] > 1).all()


def test_pinocchio_grid_equals_analytic():
    m = Design()
    a = ws.orientation_grid(m, 0.65, W, step_deg=10.0)
    p = ws.orientation_grid(m, 0.65, W, step_deg=10.0, method="pinocchio")
    assert np.array_equal(np.isnan(a.kappa), np.isnan(p.kappa))
    ok = np.isfinite(a.kappa)
    assert np.abs(p.kappa[ok] / a.kappa[ok] - 1).max() < 1e-9


def test_region_stats_by_hand():
    k = np.array([[1.0, 2.0, np.nan], [4.0, 5.0, 6.0]])
    mask = np.array([[True, True, True], [False, True, False]])
    st = ws.region_stats(k, mask)
    assert st == {"count": 3, "excluded": 1, "min": 1.0, "max": 5.0, "mean": pytest.approx(8 / 3)}
    st = ws.region_stats(k, ~mask)
    assert (st["count"], st["excluded"], st["min"], st["max"], st["mean"]) == (2, 0, 4.0, 6.0, 5.0)


def test_selected_mask_borders_inclusive():
    g = ws.orientation_grid(Design(), 0.5, W, step_deg=20.0)
    sel = ws.selected_mask(g)
    # β ∈ {-40, -20, 0} × γ ∈ {-40, -20} ∪ {20, 40}: 3 × 4 = 12 cells of the 5 × 5 grid.
    assert sel.sum() == 12
    assert sel[g.beta_deg.tolist().index(0), g.gamma_deg.tolist().index(20)]
    assert not sel[g.beta_deg.tolist().index(20), g.gamma_deg.tolist().index(40)]
    assert not sel[g.beta_deg.tolist().index(0), g.gamma_deg.tolist().index(0)]


def test_table4_statistics_exclude_unreachable_without_warnings():
    d = Design()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rows = ws.table4(d, [0.45, 0.75], W, step_deg=10.0)
    g = ws.orientation_grid(d, 0.75, W, step_deg=10.0)
    sel = ws.selected_mask(g)
    r = rows[1]
    assert r["selected"]["count"] + r["selected"]["excluded"] == sel.sum()
    assert r["other"]["excluded"] == int((~g.reachable & ~sel).sum()) > 0
    vals = g.kappa[sel & np.isfinite(g.kappa)]
    assert r["selected"]["mean"] == pytest.approx(vals.mean()) and r["selected"]["max"] == vals.max()
    assert all(np.isfinite(list(x[n].values())).all() for x in rows for n in ("selected", "other"))
    assert rows[0]["selected"]["mean"] > rows[1]["selected"]["mean"]       # κ falls with height


@pytest.mark.parametrize("kwargs, match", [
    ({"step_deg": 0.0}, "step_deg"), ({"limit_deg": 95.0}, "limit_deg"),
    ({"wrench": np.zeros(6)}, "non-zero"), ({"wrench": [1, 2]}, "wrench"), ({"method": "x"}, "method"),
])
def test_grid_bad_input(kwargs, match):
    args = {"wrench": W, **kwargs}
    with pytest.raises(InputError, match=match):
        ws.orientation_grid(Design(), 0.6, **args)


@pytest.mark.parametrize("name, value", [
    ("z", np.array([0.5, 0.6])), ("z", "0.6"), ("z", None), ("step_deg", np.array([1.0, 2.0])),
    ("step_deg", "1"), ("step_deg", None), ("limit_deg", [40.0]), ("z", True),
])
def test_grid_scalars_must_be_numbers(name, value):
    args = {"z": 0.6, "step_deg": 10.0, "limit_deg": 40.0, name: value}
    with pytest.raises(InputError, match=name):
        ws.orientation_grid(Design(), args.pop("z"), W, **args)


@pytest.mark.parametrize("step", [0.001, 0.01, 0.03])
def test_absurd_steps_are_refused_before_allocating(step):
    import tracemalloc
    tracemalloc.start()
    try:
        with pytest.raises(InputError, match=r"poses per map.*at most 4e\+06"):
            ws.orientation_grid(Design(), 0.6, W, step_deg=step)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1e6
    n = 2 * int(np.floor(40 / step + 1e-9)) + 1
    assert ws.grid_size(step, 40.0) == n and n * n > ws.MAX_GRID_POSES


def test_grid_condition_is_the_balanced_one_and_huge_loads_are_refused():
    from pmstiff.core.stiffness.conditioning import balanced_condition
    from pmstiff.machines.upr_pru.stiffness import stiffness
    d = Design()
    g = ws.orientation_grid(d, 0.6, W, step_deg=20.0)
    B, G = np.meshgrid(g.beta, g.gamma, indexing="ij")
    K = stiffness(d, 0.6, B, G, on_invalid="nan")
    ok = np.isfinite(g.kappa)
    assert np.abs(g.condition[ok] / balanced_condition(K[ok]) - 1).max() < 1e-9
    with pytest.raises(InputError, match="magnitude in"):
        ws.orientation_grid(d, 0.6, [1e-300, 0, 0, 0, 0, 0], step_deg=20.0)
    tiny = ws.orientation_grid(d, 0.6, [1e-100, 0, 0, 0, 0, 0], step_deg=20.0)
    ref = ws.orientation_grid(d, 0.6, [1.0, 0, 0, 0, 0, 0], step_deg=20.0)
    assert np.allclose(tiny.kappa[ok] * 1e-200, ref.kappa[ok], rtol=1e-12, atol=0)


@pytest.mark.parametrize("suffix", [".csv", ".npz", ".nc", ".png", ".svg"])
def test_map_files_hold_the_grid(tmp_path, suffix):
    from pmstiff.io import mapfile
    g = ws.orientation_grid(Design(), 0.75, W, step_deg=10.0)
    path = mapfile.write_map(g, tmp_path / f"m{suffix}")
    assert [p.name for p in tmp_path.iterdir()] == [f"m{suffix}"]        # no temporary left
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask
    B, G = np.meshgrid(g.beta_deg, g.gamma_deg, indexing="ij")
    if suffix == ".csv":
        data = np.genfromtxt(path, delimiter=",", skip_header=2)
        assert np.array_equal(data[:, 0], B.ravel()) and np.array_equal(data[:, 1], G.ravel())
        assert np.allclose(data[:, 2], g.kappa.ravel(), rtol=1e-15, equal_nan=True)
        assert np.array_equal(data[:, 3], g.reachable.ravel()) and np.array_equal(data[:, 4], g.singular.ravel())
    elif suffix == ".npz":
        with np.load(path) as f:
            assert np.array_equal(f["kappa_per_J"], g.kappa, equal_nan=True)
            assert np.array_equal(f["reachable"], g.reachable) and float(f["z_mm"]) == 750.0
    elif suffix == ".nc":
        import xarray as xr
        with xr.open_dataset(path) as ds:
            assert np.array_equal(ds.kappa.values, g.kappa, equal_nan=True)
            assert np.array_equal(ds.reachable.values.astype(bool), g.reachable)
            assert ds.beta_deg.values.tolist() == g.beta_deg.tolist() and ds.attrs["z_mm"] == 750.0
            assert (~g.reachable).sum() > 0
    else:
        head = path.read_bytes()[:8]
        assert head.startswith(b"\x89PNG") if suffix == ".png" else b"<?xml" in head or b"<svg" in head


def test_map_file_suffix_checked():
    from pmstiff.io import mapfile
    for bad in ("a.xyz", "noext", ""):
        with pytest.raises(InputError, match="expected a file name ending"):
            mapfile.check_suffix(bad)


def test_map_cli_refuses_absurd_steps_and_writes_data(tmp_path, capsys):
    from pmstiff.cli.entry import main
    for step in ("0.001", "0.01"):
        assert main(["map", "--z", "600", "--wrench", "100,0,0,0,0,0", "--step", step,
                     "--out", str(tmp_path / "m.png"), "--quiet"]) == 2
    for w in ("1e-300,0,0,0,0,0", "1e308,0,0,0,0,0"):
        assert main(["map", "--z", "600", "--wrench", w, "--step", "20",
                     "--out", str(tmp_path / "m.png"), "--quiet"]) == 2
    assert main(["map", "--z", "600", "--wrench", "100,0,0,0,0,0", "--out", str(tmp_path / "m.xyz")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 5 and all(e.startswith("pmstiff: error: ") for e in err)
    assert "poses per map" in err[0] and "magnitude in" in err[2] and "magnitude in" in err[3]   # check_wrench
    assert not any(tmp_path.iterdir())
    assert main(["map", "--z", "600", "--wrench", "100,0,0,0,0,0", "--step", "20",
                 "--out", str(tmp_path / "m.csv"), "--quiet"]) == 0
    g = ws.orientation_grid(Design(), 0.6, [100, 0, 0, 0, 0, 0], step_deg=20.0)
    data = np.genfromtxt(tmp_path / "m.csv", delimiter=",", skip_header=2)
    assert np.allclose(data[:, 2], g.kappa.ravel(), rtol=1e-15, equal_nan=True)
