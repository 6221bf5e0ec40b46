"""The report's identification section (report/identification.py): its table is what `pmstiff.identify`
returns on the same synthetic records, and the estimates are near the true values it states."""

from __future__ import annotations

import re

from pmstiff.report.identification import NOISE, TRUE, identification_section


def test_the_section_recovers_the_true_stiffnesses_and_says_how_sure():
    sec = identification_section(poses=20)
    rows = [line for line in sec.lines if line.startswith("| actuator:")]
    assert len(rows) == 3
    for row, true in zip(rows, TRUE):
        cells = [c.strip() for c in row.strip("|").split("|")]
        estimate, sigma = float(cells[3]), float(cells[4].rstrip(" %")) / 100
        assert float(cells[2]) == true
        assert abs(estimate / true - 1) < 4 * sigma < 0.02          # within 4σ, and σ a percent or so
    assert any("Every parameter is determined" in line for line in sec.lines)
    (summary,) = sec.summary
    assert f"{1e6 * NOISE:g} µm noise" in summary and float(re.search(r"error ([\d.]+) %", summary).group(1)) < 2
