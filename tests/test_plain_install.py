"""The base install runs the main job: a wheel built from a fresh clone, in a new venv with no extras.

Marked ``install`` (a minute or two: a venv, the base dependencies, and a whole `pmstiff report` with
its numba compiles): not in the default run; ``.ci/run`` runs it after the suite (``scripts/test -m install``). It builds the wheel once, installs it without any
extra (pip takes the base dependencies from its configured index or cache), checks that none of the
extras' modules can be imported there, and runs ``pmstiff report``: it must succeed, and each part
that needs an extra must say which one in one line of the report.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXTRAS_MODULES = ("pymoo", "dask", "distributed", "xarray", "netCDF4", "openseespy", "sectionproperties")

pytestmark = pytest.mark.install


def _run(cmd, cwd, timeout=1800, env=None):
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    assert r.returncode == 0, f"{cmd}: exit {r.returncode}\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r


def test_report_runs_on_the_base_install(tmp_path):
    if shutil.which("git") is None:
        pytest.skip("needs git")
    clone = tmp_path / "clone"
    _run(["git", "clone", "--quiet", "--depth", "1", f"file://{ROOT}", str(clone)], tmp_path)
    _run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", str(tmp_path / "dist"),
          str(clone)], tmp_path)
    (wheel,) = (tmp_path / "dist").glob("pmstiff-*.whl")
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], tmp_path)           # no --system-site-packages
    py = venv / "bin" / "python"
    _run([str(py), "-m", "pip", "install", "--quiet", str(wheel)], tmp_path)
    probe = ("import importlib.util, sys; "
             f"print([m for m in {EXTRAS_MODULES!r} if importlib.util.find_spec(m)])")
    found = _run([str(py), "-c", probe], tmp_path).stdout.strip()
    assert found == "[]", f"the base install has extras' modules: {found}"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PMSTIFF_REQUIRE_ALL")}
    r = _run([str(venv / "bin" / "pmstiff"), "report", "--out", str(tmp_path / "out")], tmp_path, env=env)
    assert "pmstiff: error" not in r.stderr, r.stderr
    text = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    skipped = [line for line in text.splitlines() if "skipped" in line.lower()]
    # One line names each missing extra: the exploration (pymoo) and the FE checks (openseespy).
    assert any("pmstiff[explore]" in line for line in skipped), skipped
    assert any("pmstiff[fea]" in line for line in skipped), skipped
    assert "## Table 3: platform deformation" in text and "## Table 4" in text        # the main job ran
