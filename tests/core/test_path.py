"""The error along a path (docs/path.md): ``path_error`` against the pointwise engine (deformation, solve,
equilibrium) with the carrying written by hand, batch splits, CSV input and bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pmstiff import Mechanism, gallery
from pmstiff.errors import InputError, PmStiffWarning, UnreachablePoseError

OFFSET = np.array([0.05, -0.02, -0.15])
W = np.array([300.0, -200.0, -1000.0, 5.0, 6.0, 7.0])


@pytest.fixture(scope="module")
def rps():
    g = gallery.build("3-rps")
    return Mechanism.from_texts(g.description.urdf_text, g.description.yaml_text + f"tool: {{offset: {OFFSET.tolist()}}}\n")


def helix(n: int = 25) -> dict:
    t = np.linspace(0.0, 1.0, n)
    return {"z": 0.62 + 0.06 * t, "rx": 0.1 * np.sin(2 * np.pi * t), "ry": 0.1 * np.cos(2 * np.pi * t)}


def wrenches(n: int) -> np.ndarray:
    return W * (1 + np.arange(n)[:, None] / n)


def lever(m, q) -> np.ndarray:
    return m.placement(q, "platform").rotation @ OFFSET


def test_linear_path_error_is_the_pointwise_deformation_at_the_tool(rps):
    path, w = helix(), wrenches(25)
    e = rps.path_error(path, w)
    assert e.valid.all() and e.at == "tool" and not e.nonlinear
    for i in range(25):
        tv = rps.task_values(e.q[i])
        assert max(abs(tv[c] - path[c][i]) for c in path) < 1e-10        # the nominal pose is the path's
        r = lever(rps, e.q[i])
        w_o = np.r_[w[i, :3], w[i, 3:] + np.cross(r, w[i, :3])]
        D_o = rps.deformation(e.q[i], w_o)
        D_t = np.r_[D_o[:3] + np.cross(D_o[3:], r), D_o[3:]]
        assert np.abs(e.D[i] - D_t).max() <= 1e-12 * np.abs(D_t).max()
        assert np.allclose(e.position[i], rps.placement(e.q[i], "platform").translation + r, rtol=0, atol=1e-15)
        assert abs(e.kappa[i] - rps.stiffness_index(e.q[i], w_o)) <= 1e-12 * e.kappa[i]
        # rigid statics against the engine's loaded solution, which holds every actuator
        f = rps.solve(e.q[i], w_o, gravity=(0.0, 0.0, 0.0)).actuator_forces
        assert np.abs(e.actuator_forces[i] - [f[a] for a in rps.actuators]).max() <= 1e-9 * np.abs(e.actuator_forces[i]).max()
    # at o: the deformation at o under the wrench at o
    e_o = rps.path_error(path, w, at="o")
    assert np.abs(e_o.D - rps.deformation(e.q, w)).max() <= 1e-12 * np.abs(e_o.D).max()


def test_path_error_is_invariant_to_the_batch_split(rps):
    path, w = helix(), wrenches(25)
    whole = rps.path_error(path, w)
    parts = [rps.path_error({c: v[a:b] for c, v in path.items()}, w[a:b]) for a, b in ((0, 7), (7, 8), (8, 25))]
    for name in ("translation", "rotation", "actuator_forces", "kappa"):
        got = np.concatenate([getattr(p, name) for p in parts])
        ref = getattr(whole, name)
        assert np.abs(got - ref).max() <= 1e-12 * np.abs(ref).max(), name


def test_nonlinear_points():
    """A 6-UPS on actuator springs (no members: one equilibrium, no refinement) with a tool offset: the wrench acts
    at the tool point of the deformed platform (a rigid platform on six springs solved independently:
    tests/core/test_tool_loads.py), each point started from the previous one's solution."""
    from tests.core.test_nonlinear import _spring_ups
    from tests.core.test_tool_loads import _rigid_platform
    base, geo = _spring_ups(2.0e6)
    m = Mechanism.from_texts(base.description.urdf_text, base.description.yaml_text
                             + f"tool: {{offset: {OFFSET.tolist()}}}\n")
    path = {"x": [0.0, 0.01], "y": [0.0, -0.01], "z": [0.8, 0.82], "rx": [0.0, 0.05], "ry": [0.0, 0.02],
            "rz": [0.0, -0.03]}
    w = np.array([2.0e4, -1.5e4, -6.0e4, 3.0e3, -2.0e3, 4.0e3])
    e = m.path_error(path, w, nonlinear=True)
    for i in range(2):
        eq = m.equilibrium(e.q[i], w, at="tool")                       # from the unloaded pose, in load steps
        assert np.abs(e.D[i] - eq.D).max() <= 1e-10 * np.abs(eq.D).max()
        assert abs(e.kappa[i] - 1 / (w @ np.linalg.solve(eq.K_T, w))) <= 1e-9 * e.kappa[i]
    assert np.abs(e.D[1] - _rigid_platform(m, geo, e.q[1], w, True, OFFSET)).max() <= 1e-9 * np.abs(e.D[1]).max()
    # the nonlinear answer differs from the linear one at this load (it is not the linear one relabelled)
    lin = m.path_error(path, w)
    assert np.abs(e.D - lin.D).max() > 1e-3 * np.abs(lin.D).max()


def test_gravity_points(rps):
    path = {c: v[:2] for c, v in helix().items()}
    g = np.array([0.0, 0.0, -9.81])
    eg = rps.path_error(path, W, gravity=g)
    for i in range(2):
        r = lever(rps, eg.q[i])
        w_o = np.r_[W[:3], W[3:] + np.cross(r, W[:3])]
        D_g = rps.deformation(eg.q[i], w_o, gravity=g)
        assert np.abs(eg.D[i] - np.r_[D_g[:3] + np.cross(D_g[3:], r), D_g[3:]]).max() <= 1e-12 * np.abs(D_g).max()
        f = rps.solve(eg.q[i], w_o, gravity=g).actuator_forces
        assert np.allclose(eg.actuator_forces[i], [f[a] for a in rps.actuators], rtol=1e-12, atol=0)
    assert np.abs(eg.D - rps.path_error(path, W).D).max() > 1e-3 * np.abs(eg.D).max()   # the weight counts


def _csv(tmp_path, header, rows) -> str:
    f = tmp_path / "path.csv"
    f.write_text(",".join(header) + "\n" + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows),
                 encoding="utf-8")
    return str(f)


def test_a_csv_path_in_mm_and_degrees(rps, tmp_path):
    path = {c: v[:5] for c, v in helix().items()}
    w = wrenches(5)
    rows = np.column_stack([path["ry"] * 180 / np.pi, path["z"] * 1e3, path["rx"] * 180 / np.pi, w])
    f = _csv(tmp_path, ["ry", "z", "rx", "fx", "fy", "fz", "mx", "my", "mz"], rows)
    a, b = rps.path_error(f), rps.path_error(path, w)
    assert np.abs(a.D - b.D).max() <= 1e-12 * np.abs(b.D).max()
    with pytest.raises(InputError, match="wrench columns .* and wrenches were given"):
        rps.path_error(f, W)
    plain = _csv(tmp_path, ["z", "rx", "ry"], rows[:, [1, 2, 0]])
    assert np.abs(rps.path_error(plain, w).D - b.D).max() <= 1e-12 * np.abs(b.D).max()


@pytest.mark.parametrize("header,match", [
    (["z", "rx", "ry", "x"], r"unknown \['x'\], missing \[\].*\['x'\] are not task coordinates"),
    (["z", "rx"], r"unknown \[\], missing \['ry'\]"),
    (["z", "rx", "ry", "speed"], r"unknown \['speed'\]"),
    (["z", "rx", "ry", "fx", "fy"], r"wrench columns \['fx', 'fy'\] without \['fz', 'mx', 'my', 'mz'\]"),
])
def test_csv_columns_that_are_unknown_or_missing(rps, tmp_path, header, match):
    f = _csv(tmp_path, header, [[650.0] + [0.0] * (len(header) - 1)])
    with pytest.raises(InputError, match=match):
        rps.path_error(f, W)


@pytest.mark.filterwarnings("ignore:.*past its URDF limits")
def test_units_slips_warn(rps, tmp_path):
    f = _csv(tmp_path, ["z", "rx", "ry"], [[0.65, 0.0, 0.0]])          # metres in a column for mm
    with pytest.warns(PmStiffWarning, match="a path CSV is in mm"):
        rps.path_error(f, W, on_invalid="nan")
    with pytest.warns(PmStiffWarning, match="a dict path is in metres"):
        rps.path_error({"z": [650.0], "rx": [0.0], "ry": [0.0]}, W, on_invalid="nan")
    with pytest.warns(PmStiffWarning, match="a dict path is in radians") as caught:
        rps.path_error({"z": [0.65], "rx": [0.0], "ry": [10.0]}, W, on_invalid="nan")
    assert caught[0].filename == __file__                      # the warning points at the caller's line
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rps.path_error(helix(3), W)                                   # a path in the right units is quiet


def test_bad_wrenches_and_points():
    m = gallery.build("2upr-2pru")
    path = {"z": np.array([0.6, 0.6, 0.62]), "ry": np.array([0.0, 1.5, 0.05]), "rx": np.zeros(3)}
    with pytest.raises(UnreachablePoseError, match=r"path point 1 of 3 \(z = 600 mm, ry = 85.9437°, rx = 0°\) is "
                                                   "out of reach"):
        m.path_error(path, W)
    e = m.path_error(path, W, on_invalid="nan")
    assert e.valid.tolist() == [True, False, True]
    assert np.isnan(e.translation[1]).all() and np.isnan(e.kappa[1]) and np.isnan(e.actuator_forces[1]).all()
    assert np.isfinite(e.translation[[0, 2]]).all()
    ok = {c: v[[0, 2]] for c, v in path.items()}
    assert np.abs(m.path_error(ok, W).D - e.D[[0, 2]]).max() <= 1e-12 * np.abs(e.D[[0, 2]]).max()
    with pytest.raises(InputError, match=r"2 wrenches \(shape \(2, 6\)\) for 3 configurations"):
        m.path_error(path, np.stack([W, W]), on_invalid="nan")
    with pytest.raises(InputError, match="wrenches = None for a path of 2 points"):
        m.path_error(ok)
    with pytest.raises(InputError, match=r"path: keys \['z', 'ry'\]: unknown \[\], missing \['rx'\]"):
        m.path_error({"z": [0.6], "ry": [0.0]}, W)
    with pytest.raises(InputError, match="path point 0: z = 600 mm, ry = nan°"):
        m.path_error({"z": [0.6], "ry": [np.nan], "rx": [0.0]}, W)
    with pytest.raises(InputError, match="expected arrays of numbers"):
        m.path_error({"z": [True], "ry": [0.0], "rx": [0.0]}, W)
    with pytest.raises(InputError, match="on_invalid = 'skip'"):
        m.path_error(ok, W, on_invalid="skip")


def test_the_path_assembly_is_the_batched_assembly():
    """path_error assembles with a wider wave reach (core.path.PATH_REACH): the same configurations."""
    m = gallery.build("2upr-2pru")
    t = np.linspace(0.0, 1.0, 200)
    path = {"z": 0.6 + 0.02 * t, "ry": 0.1 * np.sin(4 * np.pi * t), "rx": 0.1 * np.cos(4 * np.pi * t)}
    e = m.path_error(path, W)
    assert np.abs(e.q - m.assemble(task=path)).max() < 1e-12


@pytest.mark.parametrize("cell,column", [("nan", 0), ("inf", 1), ("-inf", 4)])
def test_a_csv_cell_that_is_not_finite_names_its_row(rps, tmp_path, cell, column):
    header = ["z", "rx", "ry", "fx", "fy", "fz", "mx", "my", "mz"]
    row = ["650", "0", "0", *map(str, W)]
    bad = [cell if k == column else v for k, v in enumerate(row)]
    f = tmp_path / "path.csv"
    f.write_text("\n".join(",".join(r) for r in [header, row, row, bad, row]) + "\n", encoding="utf-8")
    for on_invalid in ("raise", "nan"):                      # a hole in the table, not an unreachable pose
        with pytest.raises(InputError, match=rf"row 3 \(path point 2\), column {header[column]}: got '{cell}'; "
                                             "expected a finite number"):
            rps.path_error(f, on_invalid=on_invalid)


def test_a_csv_saved_by_a_spreadsheet_with_a_byte_order_mark_reads_as_without(rps, tmp_path):
    """Excel's "CSV UTF-8" starts with a byte-order mark: the first column read as '\\ufeffz' (unknown)."""
    header = ["z", "rx", "ry", "fx", "fy", "fz", "mx", "my", "mz"]
    rows = [header] + [[str(650 + k), "0", "0", *map(str, W)] for k in range(3)]
    text = "\n".join(",".join(r) for r in rows) + "\n"
    plain, bom = tmp_path / "plain.csv", tmp_path / "bom.csv"
    plain.write_text(text, encoding="utf-8")
    bom.write_text("\ufeff" + text, encoding="utf-8")
    np.testing.assert_array_equal(rps.path_error(bom).translation, rps.path_error(plain).translation)
