"""Sweeps of gallery machines through the generic engine (designs as generator parameters)."""

from __future__ import annotations

import numpy as np
import pytest

import pmstiff
from pmstiff.errors import InputError
from pmstiff.explore import sweep
from pmstiff.explore.gallery_sweep import gallery_evaluator
from pmstiff.machines import gallery

W = np.array([0.0, 50.0, -1000.0, 10.0, 0.0, 0.0])


def test_3rps_sweep_equals_direct_engine_calls():
    designs = [gallery.params("3-rps", d=d) for d in (0.03, 0.05)]
    ds = sweep(designs, [0.6, 0.7], W, step_deg=10.0, limit_deg=10.0, evaluator=gallery_evaluator("3-rps"))
    assert ds.kappa.shape == (2, 2, 3, 3) and (ds.cause.values == 0).all()
    for i, d in enumerate((0.03, 0.05)):
        m = gallery.build("3-rps", d=d)
        for j, z in enumerate((0.6, 0.7)):
            for k, rx in enumerate((-10.0, 0.0, 10.0)):
                for l, ry in enumerate((-10.0, 0.0, 10.0)):
                    q = m.assemble(task={"z": z, "rx": np.radians(rx), "ry": np.radians(ry)})
                    assert float(ds.kappa[i, j, k, l]) == pytest.approx(float(m.stiffness_index(q, W)), rel=1e-9)
        K = m.stiffness(m.assemble(task={"z": 0.6, "rx": 0.0, "ry": 0.0}))
        C = np.linalg.inv(K)
        assert float(ds.compliance_t_max_z[i, 0]) >= np.linalg.eigvalsh(C[:3, :3])[-1] * (1 - 1e-12)
    # Thicker legs: stiffer everywhere, and κ scales between d² (axial) and d⁴ (bending).
    ratio = ds.kappa[1] / ds.kappa[0]
    assert float(ratio.min()) > (5 / 3) ** 2 * 0.999 and float(ratio.max()) < (5 / 3) ** 4 * 1.001
    assert ds.digest.values[0] != ds.digest.values[1] and float(ds.d[1]) == 0.05


def test_delta_sweeps_over_an_xy_grid_and_equals_direct_engine_calls():
    designs = [gallery.params("delta", d_rod=d) for d in (0.03, 0.05)]
    heights, offsets = [-1.0, -0.9], (-0.1, 0.0, 0.1)
    ev = gallery_evaluator("delta")
    ds = sweep(designs, heights, W, step_m=0.1, limit_m=0.1, evaluator=ev)
    assert ds.kappa.dims == ("design", "z", "x", "y") and ds.kappa.shape == (2, 2, 3, 3)
    assert ds.x.attrs["units"] == "m" and list(ds.x.values) == list(offsets) and ds.attrs["step_m"] == 0.1
    assert (ds.cause.values == 0).all()
    for i, d in enumerate((0.03, 0.05)):
        m = gallery.build("delta", d_rod=d)
        for j, z in enumerate(heights):
            for k, x in enumerate(offsets):
                for l, y in enumerate(offsets):
                    q = m.assemble(task={"x": x, "y": y, "z": z})
                    assert float(ds.kappa[i, j, k, l]) == pytest.approx(float(m.stiffness_index(q, W)), rel=1e-9)
    assert (ds.kappa[1] > ds.kappa[0]).all()                 # thicker rods: stiffer everywhere


def test_grids_a_machine_does_not_have_are_refused():
    with pytest.raises(InputError, match="two of rx, ry, rz, or of x and y"):
        gallery_evaluator("delta", angles=("rx", "ry"))
    with pytest.raises(InputError, match="two of rx, ry, rz, or of x and y"):
        gallery_evaluator("3-rps", angles=("x", "y"))
    with pytest.raises(InputError, match="step_m and limit_m"):
        sweep([gallery.params("delta")], [-1.0], W, evaluator=gallery_evaluator("delta"))
    with pytest.raises(InputError, match=r"limit_m = -0.1: expected a positive length"):
        sweep([gallery.params("delta")], [-1.0], W, step_m=0.1, limit_m=-0.1, evaluator=gallery_evaluator("delta"))
    with pytest.raises(InputError, match="positive heights"):
        sweep([gallery.params("3-rps")], [-0.6], W, step_deg=10, limit_deg=10, evaluator=gallery_evaluator("3-rps"))


@pytest.mark.parametrize("angles", ["rx", "rxry"])
def test_a_bare_string_of_angles_is_named_as_given_not_as_letters(angles):
    """``angles="rx"`` was iterated into ('r', 'x') and the message showed those letters."""
    with pytest.raises(InputError) as err:
        gallery_evaluator("3-rps", angles=angles)
    assert str(err.value) == (f"gallery machine '3-rps': angles = {angles!r}; expected a pair of task coordinate "
                              "names such as ('rx', 'ry'), not one string")
    with pytest.raises(InputError, match=r"got angles = \('rx',\)$"):    # one name in a list: still one
        gallery_evaluator("3-rps", angles=["rx"])
    with pytest.raises(InputError, match=r"angles = 5; expected a pair"):
        gallery_evaluator("3-rps", angles=5)


def test_frequency_must_be_true_or_false():
    with pytest.raises(InputError, match=r"^frequency = 'no': expected True or False$"):
        gallery_evaluator("3-rps", frequency="no")
    assert gallery_evaluator("3-rps", frequency=np.False_).machine == "gallery:3-rps (rx, ry as beta, gamma)"


def test_cli_sweep_of_a_gallery_machine_is_the_python_sweep(tmp_path, capsys):
    import xarray as xr

    from pmstiff.cli.entry import main
    designs = tmp_path / "rps.toml"
    designs.write_text("[[design]]\nd = 0.03\n\n[[design]]\nd = 0.05\n")
    out = tmp_path / "rps.nc"
    assert main(["sweep", "--machine", "3-rps", "--designs", str(designs), "--out", str(out), "--z", "600,700",
                 "--step", "10", "--limit", "10", "--wrench", ",".join(map(str, W)), "--quiet"]) == 0
    got = xr.open_dataset(out)
    ref = sweep([gallery.params("3-rps", d=d) for d in (0.03, 0.05)], [0.6, 0.7], W, step_deg=10.0,
                limit_deg=10.0, evaluator=gallery_evaluator("3-rps"))
    np.testing.assert_array_equal(got.kappa.values, ref.kappa.values)
    assert list(got.digest.values) == list(ref.digest.values)
    assert "wrote" in capsys.readouterr().out


def test_cli_sweep_of_the_delta_takes_mm_and_heights_below_the_base(tmp_path, capsys):
    import xarray as xr

    from pmstiff.cli.entry import main
    designs = tmp_path / "delta.toml"
    designs.write_text("[[design]]\nd_rod = 0.04\n")
    out = tmp_path / "delta.nc"
    assert main(["sweep", "--machine", "delta", "--designs", str(designs), "--out", str(out), "--z=-1000,-950",
                 "--step", "50", "--limit", "100", "--wrench", ",".join(map(str, W)), "--quiet"]) == 0
    got = xr.open_dataset(out)
    ref = sweep([gallery.params("delta", d_rod=0.04)], [-1.0, -0.95], W, step_m=0.05, limit_m=0.1,
                evaluator=gallery_evaluator("delta"))
    np.testing.assert_array_equal(got.kappa.values, ref.kappa.values)
    assert got.kappa.shape == (1, 2, 5, 5) and "2 heights × 5 x × 5 y" in capsys.readouterr().out


def test_lowest_frequency_as_a_sweep_variable():
    masses = "payload: {mass: 20.0, com: [0.0, 0.0, 0.03], inertia: [0.2, 0.2, 0.3, 0, 0, 0]}\n"
    design = gallery.params("3-rps", d=0.04)
    ev = gallery_evaluator("3-rps", frequency=True, masses=masses)
    ds = sweep([design], [0.6, 0.7], W, step_deg=10.0, limit_deg=10.0, evaluator=ev)
    assert ds.frequency.shape == (1, 2, 3, 3) and ds.frequency.attrs["units"] == "Hz"
    u, y = gallery.files("3-rps", d=0.04)
    m = pmstiff.Mechanism.from_texts(u, y + masses)
    for j, z in enumerate((0.6, 0.7)):
        for k, rx in enumerate((-10.0, 0.0, 10.0)):
            q = m.assemble(task={"z": z, "rx": np.radians(rx), "ry": np.radians(10.0)})
            assert float(ds.frequency[0, j, k, 2]) == pytest.approx(m.modes(q, 1).frequencies[0], rel=1e-9)
    assert float(ds.frequency_min[0]) == float(ds.frequency.min())
    # A heavier payload: the sweep follows it, pose by pose (the plate and the legs weigh too, so the
    # frequencies fall by less than the payload's square root).
    heavy = masses.replace("20.0", "80.0").replace("0.2, 0.2, 0.3", "0.8, 0.8, 1.2")
    ds4 = sweep([design], [0.6], W, step_deg=10.0, limit_deg=10.0,
                evaluator=gallery_evaluator("3-rps", frequency=True, masses=heavy))
    m4 = pmstiff.Mechanism.from_texts(u, y + heavy)
    q = m4.assemble(task={"z": 0.6, "rx": 0.0, "ry": np.radians(10.0)})
    assert float(ds4.frequency[0, 0, 1, 2]) == pytest.approx(m4.modes(q, 1).frequencies[0], rel=1e-9)
    assert (ds4.frequency[0, 0] < ds.frequency[0, 0]).all() and (ds4.frequency[0, 0] > 0.5 * ds.frequency[0, 0]).all()
    assert "frequency" not in sweep([design], [0.6], W, step_deg=10.0, limit_deg=10.0,
                                    evaluator=gallery_evaluator("3-rps")).data_vars
