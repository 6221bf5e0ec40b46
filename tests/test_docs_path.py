"""The example of docs/path.md runs, and its numbers are what the page says."""

from __future__ import annotations

import csv
import re
import shlex
from pathlib import Path

import numpy as np

from pmstiff.cli.entry import main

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
    # section 1's results at the tool: the tangent at zero load is the linear stiffness there
    m, eq = scope["m"], scope["eq"]
    assert eq.at == "tool" and scope["modes"].at == "tool"
    K_lin = m.stiffness(m.home, at="tool")
    assert np.abs(scope["K_tool"] - K_lin).max() < 1e-9 * np.abs(K_lin).max()
    best = scope["best"]
    assert best.error <= np.nanmin(best.grid_error) and set(best.offset) == {"rx", "ry"}
    # the page's command line, on the CSV its example wrote
    lines = [ln for b in re.findall(r"^```sh\n(.*?)^```", PAGE, flags=re.S | re.M) for ln in b.splitlines()
             if ln.startswith("pmstiff ")]
    assert len(lines) == 2 and lines[1].startswith("pmstiff view ")
    assert main(shlex.split(lines[0])[1:]) == 0
    with open("result.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    ex = np.array([float(r["ex_mm"]) for r in rows])
    assert np.allclose(ex, e.translation[:, 0] * 1e3, rtol=1e-10, atol=0)
    assert np.allclose([float(r["after_x_mm"]) for r in rows], c.uncorrectable[:, 0] * 1e3, rtol=1e-9, atol=0)
    # the view along the path (docs/path.md 7b): the page, its tool error range the one of path_error
    assert main(shlex.split(lines[1])[1:]) == 0
    err = np.linalg.norm(e.translation, axis=1)
    assert (f"tool error {1e3 * err.min():.4g}–{1e3 * err.max():.4g} mm"
            in Path("path.html").read_text(encoding="utf-8"))
