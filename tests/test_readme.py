"""Every code block of README.md runs: the Python examples, and the `pmstiff ...` command lines."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from pmstiff.cli import main

README = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
#: Commands of the README that the tests do not run, and why (asserted below: none is left out
#: silently). ``report`` takes minutes (it is tested in test_report.py).
EXCLUDED = {"report": "minutes of work; covered by tests/test_report.py"}
#: Optional parts of a README line that a test keeps, so that the command ends by itself.
KEEP_OPTIONAL = {"view": ("--html",)}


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


def argv_of(line: str) -> list[str]:
    words = shlex.split(line)[1:]
    command = words[0]
    text = " ".join(words)
    # "[--opt VALUE]" is optional: drop it unless the test keeps that option.
    for part in re.findall(r"\[([^\]]*)\]", text):
        keep = part.split()[0] in KEEP_OPTIONAL.get(command, ())
        text = text.replace(f"[{part}]", part if keep else "")
    return text.split()


def test_python_blocks_run():
    code = blocks("python")
    assert len(code) >= 1
    for block in code:
        namespace: dict = {"__name__": "__readme__"}
        exec(compile(block, "README.md", "exec"), namespace)
        kappa = namespace["kappa"]
        assert kappa.shape == (81, 81)
        # NaN exactly where a limb cannot reach (β = ±40° at z = 600 mm: 162 poses, as map says).
        assert np.isnan(kappa).sum() == 162 and (kappa[np.isfinite(kappa)] > 0).all()
        assert np.allclose(namespace["K"], namespace["K"].T, rtol=0, atol=1e-6 * abs(namespace["K"]).max())


def test_every_command_line_is_run_or_excluded_by_name():
    commands = [argv_of(line)[0] for line in pmstiff_lines()]
    assert set(commands) >= {"report", "deform", "map", "urdf", "validate", "view"}
    assert sorted(set(commands) & set(EXCLUDED)) == ["report"]


@pytest.mark.parametrize("line", [l for l in pmstiff_lines() if argv_of(l)[0] not in EXCLUDED],
                         ids=lambda l: argv_of(l)[0])
def test_command_lines_run(line, tmp_path, monkeypatch, capsys):
    argv = argv_of(line)
    if argv[0] in ("validate", "view"):
        from tests.conftest import require_module
        require_module("openseespy.opensees" if argv[0] == "validate" else "meshcat",
                       "pip install 'pmstiff[fea]'")
    if argv[0] == "validate":
        argv += ["--poses", "2"]                 # the README's default is 20; the same code path
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert err == "" and out.strip()
    assert not re.search(r"\b(nan|inf|Infinity|NaN)\b", out)
    if argv[0] in ("map", "urdf", "view"):
        assert any(p.stat().st_size > 100 for p in tmp_path.rglob("*") if p.is_file())
