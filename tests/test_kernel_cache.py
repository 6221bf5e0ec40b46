"""numba's cache across modules (:mod:`pmstiff.kernel_cache`): a kernel calling into another module serves stale
code when only that module changes, unless the two are tied; tied, a change recompiles both, and no change
keeps the cache."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
CALLEE = "import numba\n\n@numba.njit(cache=True)\ndef f():\n    return {value}\n"
CALLER = "import numba\nfrom callee import f\n\n@numba.njit(cache=True)\ndef g():\n    return f() + 0.5\n"
RUN = """
import sys
sys.path[:0] = [{folder!r}, {src!r}]
if {tie}:
    from pmstiff.kernel_cache import tie
    tie("probe", [{folder!r} + "/callee.py", {folder!r} + "/caller.py"])
import caller
print(caller.g())
"""


def _g(folder: Path, tie: bool, where: str) -> float:
    env = {"PATH": "/usr/bin:/bin"} | ({"NUMBA_CACHE_DIR": str(folder / "cache")} if where == "cache" else {})
    r = subprocess.run([sys.executable, "-c", RUN.format(folder=str(folder), src=str(SRC), tie=tie)],
                       capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    return float(r.stdout)


@pytest.mark.parametrize("where", ["__pycache__", "cache"])           # beside the sources, NUMBA_CACHE_DIR
def test_tied_modules_recompile_when_either_changes(tmp_path, where):
    (tmp_path / "callee.py").write_text(CALLEE.format(value="1.0"))
    (tmp_path / "caller.py").write_text(CALLER)
    assert _g(tmp_path, False, where) == 1.5
    (tmp_path / "callee.py").write_text(CALLEE.format(value="20.0"))
    assert _g(tmp_path, False, where) == 1.5                 # numba alone: the caller's stale code
    assert _g(tmp_path, True, where) == 20.5                 # tied: both compiled again
    cached = {p: p.stat().st_mtime_ns for p in (tmp_path / where).rglob("*.nb[ic]")}
    assert cached and _g(tmp_path, True, where) == 20.5
    assert {p: p.stat().st_mtime_ns for p in (tmp_path / where).rglob("*.nb[ic]")} == cached   # kept


def test_a_cache_that_cannot_be_written_is_left_alone(tmp_path, monkeypatch):
    from pmstiff import kernel_cache

    (tmp_path / "callee.py").write_text(CALLEE.format(value="1.0"))
    monkeypatch.setattr(kernel_cache, "cache_dir", lambda f: (_ for _ in ()).throw(PermissionError(str(f))))
    kernel_cache.tie("read-only probe", [tmp_path / "callee.py"])          # no error
    assert "read-only probe" in kernel_cache._TIED
