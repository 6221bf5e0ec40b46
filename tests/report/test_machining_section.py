"""The report's machining section (report/machining.py): its tables are what `path_error`, `compensate` and
`place_path` return when called directly on the same path and wrenches, and the placement is no worse than
every allowed placement of its grid."""

from __future__ import annotations

import numpy as np
import pytest

from pmstiff.core.machining.milling import wrenches
from pmstiff.machines.upr_pru import kinematics
from pmstiff.machines.upr_pru.design import Design
from pmstiff.report import machining

POINTS = 10


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    out = tmp_path_factory.mktemp("machining")
    return machining.machining_section(out, points=POINTS, grid=3, refine=1), out


def _rows(sec, first: str):
    i = next(k for k, line in enumerate(sec.lines) if line.startswith(f"| {first}"))
    rows = []
    for line in sec.lines[i + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def test_the_tables_are_path_error_compensate_and_place_path_called_directly(section):
    sec, out = section
    m = machining.machine()
    t = np.linspace(*machining.TIMES, POINTS)
    tool, z, beta, gamma = kinematics.helix_poses(Design.prototype(), t)
    task = {"z": z, "ry": beta, "rx": gamma}
    e0 = m.path_error(task, np.zeros(6))
    assert np.abs(e0.position - tool).max() < 1e-12           # the YAML's tool is the paper's tool tip o'
    w = wrenches(e0.position, machining.CUT)
    e = m.path_error(task, w, gravity=machining.GRAVITY)
    c = m.compensate(task, w, gravity=machining.GRAVITY)
    rows = _rows(sec, "coordinate")
    scale = [1e3] * 3 + [np.degrees(1.0)] * 3
    for k, row in enumerate(rows[:6]):
        assert row[1] == ("controlled" if k in (2, 3, 4) else "not controlled")
        for col, v in ((2, c.before), (3, c.after)):
            assert float(row[col]) == pytest.approx(scale[k] * np.abs(v[:, k]).max(), rel=1e-3)
    assert float(rows[6][2]) == pytest.approx(1e3 * np.linalg.norm(e.translation, axis=1).max(), rel=1e-3)
    # before compensation the tool coordinates' translation error is path_error's translation
    assert np.allclose(c.before[:, :3], e.translation, rtol=0, atol=1e-12)
    assert np.abs(c.residual).max() <= c.tol                      # z, β, γ cancelled ...
    assert np.abs(c.uncorrectable[:, :2]).max() > 1e-5            # ... x, y not: over 10 µm left, reported
    grid = _rows(sec, "z offset")
    best = m.place_path(task, w, over={"z": machining.PLACE_Z}, gravity=machining.GRAVITY, grid=3, refine=1)
    allowed = []
    for (zo, err), g, ge in zip(grid, best.grid["z"], best.grid_error):
        assert float(zo) == pytest.approx(1e3 * g, abs=1e-9)
        if err == "out of reach":
            assert np.isnan(ge)
        else:
            assert float(err) == pytest.approx(1e3 * ge, rel=1e-3)
            allowed.append(ge)
    assert best.error <= min(allowed)
    at = m.path_error({**task, "z": z + best.offset["z"]}, w, gravity=machining.GRAVITY)
    assert best.error == pytest.approx(np.linalg.norm(at.translation, axis=1).max(), rel=1e-12)
    text = " ".join(sec.lines)
    assert f"z offset {1e3 * best.offset['z']:+.4g} mm, worst tool error {1e3 * best.error:.4g} mm" in text
    (png,) = sec.files
    assert png.parent == out and png.stat().st_size > 10_000
    assert f"({png.name})" in text
