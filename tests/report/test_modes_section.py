"""The report's natural-frequency section: its table against Mechanism.modes, its masses against the
plate's and bars' closed forms, the map against direct modes at grid poses, the FE line."""

from __future__ import annotations

import re

import numpy as np
import pytest

from pmstiff.data import paper_tables
from pmstiff.machines import gallery
from pmstiff.machines.upr_pru.design import Design
from pmstiff.report.modes import first_member_mode, frequency_grid, modes_section
from tests.support import requires_opensees


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    out = tmp_path_factory.mktemp("modes")
    return out, modes_section(out)


@pytest.fixture(scope="module")
def mech():
    return gallery.build("2upr-2pru")


def test_table_is_the_engine_at_table2_poses(section, mech):
    _, sec = section
    text = "\n".join(sec.lines)
    for c in paper_tables()["table2_cases"]:
        q = mech.assemble(task=dict(z=c["z"] / 1e3, ry=c["beta"], rx=c["gamma"]))
        f = mech.modes(q, 6).frequencies
        row = next(line for line in sec.lines if line.startswith("| ") and re.match(rf"\| [\d, ]*\b{c['case']}\b", line))
        assert " | ".join(f"{v:.4g}" for v in f) in row, row
    # The masses stated: the plate ρ·(2 l3)(2 l1)(d/2), a bar ρ·π d²/4·L (the PRU links: L = l).
    d, rho = Design(), 7850.0
    plate = rho * (2 * d.l3) * (2 * d.l1) * (0.5 * d.d)
    bar = rho * np.pi * d.d ** 2 / 4 * d.l
    assert f"of {plate:.4g} kg" in text and f"pru3 {bar:.3g} kg" in text
    assert "ρ = 7850 kg/m³" in text and f"{2e3 * d.l3:g} × {2e3 * d.l1:g} × {0.5e3 * d.d:g} mm" in text


def test_map_is_the_lowest_mode_at_its_poses(section, mech):
    out, sec = section
    assert sec.files == [out / "modes_z600.png"] and sec.files[0].read_bytes()[:4] == b"\x89PNG"
    grid, freq = frequency_grid()
    assert freq.shape == (9, 9) and np.allclose(grid.beta_deg, np.arange(-40, 41, 10))
    assert np.array_equal(np.isfinite(freq), grid.reachable & np.isfinite(grid.kappa))
    for i, j in ((4, 4), (2, 6), (6, 1)):
        q = mech.assemble(task=dict(z=0.6, ry=grid.beta[i], rx=grid.gamma[j]))
        assert freq[i, j] == pytest.approx(mech.modes(q, 1).frequencies[0], rel=1e-9)
    assert f"from {np.nanmin(freq):.4g} to {np.nanmax(freq):.4g} Hz" in "\n".join(sec.lines)


@requires_opensees
def test_fe_line_and_first_member_mode(section):
    _, sec = section
    line = next(line for line in sec.lines if line.startswith("FE check at case 3"))
    assert "not light" in line and "first member mode is at" in line
    gaps = [float(g) for g in re.findall(r"([+-]\d+\.\d) %", line)]
    assert len(gaps) == 3 and max(abs(g) for g in gaps) < 15
    # The member mode is the FE frequency the engine's modes leave over.
    assert first_member_mode(np.array([40.0, 61.0, 88.0, 980.0]), np.array([39.0, 60.0, 81.0, 147.0, 225.0])) == 147.0
    assert first_member_mode(np.array([10.0, 20.0]), np.array([10.1, 19.9])) is None
