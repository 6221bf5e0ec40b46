"""The example of docs/path.md runs, and its numbers are what the page says."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

PAGE = (Path(__file__).resolve().parents[1] / "docs" / "path.md").read_text(encoding="utf-8")


def test_the_path_page_example_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    for block in re.findall(r"^```python\n(.*?)^```", PAGE, flags=re.S | re.M):
        exec(compile(block, "docs/path.md", "exec"), scope)
    out = capsys.readouterr().out
    largest = float(re.search(r"largest tool error: ([\d.]+) µm", out).group(1))
    assert abs(largest - 234) < 1                                       # "about 234 µm"
    e, c = scope["e"], scope["c"]
    assert np.abs(c.residual).max() <= 1e-9
    assert 150e-6 < np.abs(c.uncorrectable[:, :2]).max() < 250e-6        # "about 0.2 mm left on x and y"
    assert np.abs(scope["e_csv"].translation - e.translation).max() < 1e-12
