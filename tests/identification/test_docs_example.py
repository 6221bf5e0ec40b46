"""docs/identify.md's Python examples run, and print the table the page shows (numbers within 1e-3)."""

import contextlib
import io
import re
from pathlib import Path

import numpy as np

PAGE = (Path(__file__).resolve().parents[2] / "docs" / "identify.md").read_text(encoding="utf-8")
NUMBER = r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"


def test_the_example_runs_and_prints_the_page_s_table(tmp_path, monkeypatch):
    code = re.findall(r"^```python\n(.*?)^```", PAGE, flags=re.S | re.M)
    shown = re.findall(r"^prints\n\n```text\n(.*?)^```", PAGE, flags=re.S | re.M)[0]
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    space: dict = {}
    with contextlib.redirect_stdout(out):
        exec(compile(code[0], "identify.md example 1", "exec"), space)
    printed = out.getvalue()
    assert [ln.split()[0] for ln in printed.splitlines()[:4]] == [ln.split()[0] for ln in shown.splitlines()[:4]]
    assert np.allclose([float(x) for x in re.findall(NUMBER, printed)],
                       [float(x) for x in re.findall(NUMBER, shown)], rtol=1e-3)
    res = space["result"]
    assert np.all(np.abs(res.estimate - [1.2e7, 0.9e7, 1.05e7]) < 3 * res.std_error)
    assert (tmp_path / "fitted.yaml").exists() and (tmp_path / "fitted.urdf").exists()
    with contextlib.redirect_stdout(out):
        exec(compile(code[1], "identify.md example 2", "exec"), space)
    plan = space["plan"]
    assert len(plan.index) == 8 and np.all(plan.relative < 0.05)
