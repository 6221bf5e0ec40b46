"""Every code block of README.md runs: the Python examples, and the `pmstiff ...` command lines."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from pmstiff.cli.entry import main
from tests.support import OPENSEES_HINT, quiet, require_module

README = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
#: README command lines the tests do not run (matched by prefix), and why. Asserted below, so
#: none is left out silently.
EXCLUDED = {
    "pmstiff report": "minutes of work; tests/test_report.py builds reports",
    "pmstiff sweep --designs designs.toml --out results.nc --scheduler tcp://":
        "needs the Dask scheduler and worker the README starts on the lines before; "
        "tests/test_explore.py runs a sweep on a tcp:// scheduler",
}
#: Optional parts of a README line that a test keeps, so that the command ends by itself.
KEEP_OPTIONAL = {"view": ("--html",)}
#: Commands whose long runs draw a progress bar on stderr (tqdm); the others print nothing there.
PROGRESS = {"sweep", "optimize"}
#: Input files the README's commands name; the format is the one the README describes.
FILES = {"designs.toml": '[[design]]\nname = "table 1"\n\n[[design]]\nl = 0.62\nd = 0.04\nname = "light"\n',
         "rps.toml": "[[design]]\nd = 0.03\n\n[[design]]\nd = 0.05\n",
         "delta.toml": "[[design]]\nd_rod = 0.04\n",
         "path.csv": "z,rx,ry\n620,0,4.6\n630,2.5,3.9\n640,4.6,0\n"}


def blocks(language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", README, flags=re.S | re.M)


def pmstiff_lines() -> list[str]:
    lines = []
    for block in blocks("sh"):
        for line in block.splitlines():
            line = line.split("#")[0].strip()
            if line.startswith("pmstiff "):
                lines.append(line)
    return lines


def excluded(line: str) -> bool:
    return any(line.startswith(prefix) for prefix in EXCLUDED)


def argv_of(line: str) -> list[str]:
    words = shlex.split(line)[1:]
    command = words[0]
    text = " ".join(words)
    # "[--opt VALUE]" is optional: drop it unless the test keeps that option.
    for part in re.findall(r"\[([^\]]*)\]", text):
        keep = part.split()[0] in KEEP_OPTIONAL.get(command, ())
        text = text.replace(f"[{part}]", part if keep else "")
    return text.split()


def _fe_if(needs: bool, value):
    """A parameter that builds OpenSees models carries the ``fe`` marker (``-m "not fe"`` runs none)."""
    return pytest.param(value, marks=pytest.mark.fe) if needs else value


@pytest.mark.parametrize("index", [_fe_if("fea." in b, i) for i, b in enumerate(blocks("python"))])
def test_python_blocks_run(index, tmp_path, monkeypatch, capsys):
    if "fea." in blocks("python")[index]:
        require_module("openseespy.opensees", OPENSEES_HINT)
    monkeypatch.chdir(tmp_path)                       # a block may write files
    namespace: dict = {"__name__": "__readme__"}
    exec(compile(blocks("python")[index], f"README.md python block {index}", "exec"), namespace)
    assert capsys.readouterr().out.strip()            # every example prints its result
    if "K_screw" in namespace:                        # the generic engine's two views of K_M agree
        K, K_screw = namespace["K"], namespace["K_screw"]
        assert np.abs(K - K_screw).max() < 1e-9 * np.abs(K).max()
        D, w = namespace["D"], namespace["wrench"]
        assert np.allclose(K @ D, w, rtol=0, atol=1e-9 * np.abs(w).max())
        assert namespace["kappa_rps"] == pytest.approx(1 / float(w @ D), rel=1e-12)
    if "kappa" in namespace:
        kappa = namespace["kappa"]
        assert kappa.shape == (81, 81)
        # NaN exactly where a limb cannot reach (β = ±40° at z = 600 mm: 162 poses, as map says).
        assert np.isnan(kappa).sum() == 162 and (kappa[np.isfinite(kappa)] > 0).all()
        K = namespace["K"]
        assert np.allclose(K, K.T, rtol=0, atol=1e-6 * abs(K).max())


def test_every_command_line_is_run_or_excluded_by_name():
    lines = pmstiff_lines()
    commands = {argv_of(line)[0] for line in lines}
    assert commands >= {"report", "deform", "map", "urdf", "validate", "view"}
    assert sorted(prefix for prefix in EXCLUDED if any(l.startswith(prefix) for l in lines)) == \
        sorted(EXCLUDED)                              # every exclusion still matches a line
    assert [l for l in lines if excluded(l)] == [
        "pmstiff report [--out DIR] [--design FILE.toml]",
        "pmstiff sweep --designs designs.toml --out results.nc --scheduler tcp://127.0.0.1:8786"]


@pytest.mark.parametrize("line", [_fe_if(argv_of(l)[0] == "validate", l) for l in pmstiff_lines() if not excluded(l)],
                         ids=lambda l: " ".join(argv_of(l)[:3]))
def test_command_lines_run(line, tmp_path, monkeypatch, capsys):
    argv = argv_of(line)
    if argv[0] in ("validate", "view"):
        from tests.support import require_module
        require_module("openseespy.opensees" if argv[0] == "validate" else "meshcat",
                       "pip install 'pmstiff[fea]'")
    if argv[0] == "validate":
        argv += ["--poses", "2"]                 # the README's default is 20; the same code path
    monkeypatch.chdir(tmp_path)
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    before = {p.name for p in tmp_path.rglob("*")}
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert out.strip() and "Traceback" not in err and "pmstiff: error" not in err
    if argv[0] not in PROGRESS:                  # nothing on stderr but numba's once-per-environment notice
        assert quiet(err) == "", err
    assert not re.search(r"\b(nan|inf|Infinity|NaN)\b", out)
    if argv[0] in ("map", "urdf", "view", "sweep", "optimize"):
        new = [p for p in tmp_path.rglob("*") if p.is_file() and p.name not in before]
        assert new and all(p.stat().st_size > 100 for p in new)


def test_the_landing_page_example_runs_and_its_numbers_are_the_api_s(capsys):
    """docs/index.md's first example (the site's landing page) runs, and prints what the API gives."""
    page = (Path(__file__).resolve().parents[1] / "docs" / "index.md").read_text(encoding="utf-8")
    (code,) = re.findall(r"^```python\n(.*?)^```", page, flags=re.S | re.M)
    namespace: dict = {"__name__": "__index__"}
    exec(compile(code, "docs/index.md python block", "exec"), namespace)
    m, q, w = namespace["m"], namespace["q"], namespace["w"]
    out = capsys.readouterr().out
    assert f"dz = {1e3 * m.deformation(q, w)[2]:.4f} mm" in out
    assert np.allclose(namespace["K"] @ namespace["D"], w, rtol=1e-9, atol=1e-6)
