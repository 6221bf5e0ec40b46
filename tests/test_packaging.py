"""Packaging: licence, metadata, citation, and scripts/_env installing each set of extras once."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]


def _toml(path: Path) -> dict:
    if sys.version_info >= (3, 11):
        import tomllib
    else:                                                    # pragma: no cover
        import tomli as tomllib
    return tomllib.loads(path.read_text(encoding="utf-8"))


def test_licence_and_metadata_agree():
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License") and "pmstiff developers" in text
    project = _toml(ROOT / "pyproject.toml")["project"]
    assert project["license"] == "MIT" and project["license-files"] == ["LICENSE"]     # SPDX (PEP 639)
    assert not [c for c in project["classifiers"] if c.startswith("License ::")]       # superseded by it
    assert project["authors"] == project["maintainers"] == [{"name": "pmstiff developers"}]
    import pmstiff
    assert pmstiff.__version__ == project["version"]                    # one version, said twice


def test_citation_cites_pmstiff_and_the_paper():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    project = _toml(ROOT / "pyproject.toml")["project"]
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software" and cff["license"] == "MIT"
    assert str(cff["version"]) == project["version"] and "pmstiff" in cff["title"]
    (paper,) = cff["references"]
    assert paper["type"] == "article" and "2UPR–2PRU" in paper["title"]
    assert [a["family-names"] for a in paper["authors"]] == ["Chai", "Ye", "Li", "Xu"]


def test_env_installs_only_missing_extras(tmp_path):
    if shutil.which("bash") is None or shutil.which("sha256sum") is None:
        pytest.skip("needs bash and coreutils")
    (tmp_path / "scripts").mkdir()
    shutil.copy(ROOT / "scripts" / "_env", tmp_path / "scripts" / "_env")
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    fake = tmp_path / ".venv" / "bin" / "python"                 # records pip calls, installs nothing
    fake.parent.mkdir(parents=True)
    fake.write_text('#!/bin/sh\necho "$*" >> "$(dirname "$0")/../pip.log"\n')
    fake.chmod(0o755)

    def source(extras: str) -> str:
        run = subprocess.run(["bash", "-c", f"source scripts/_env '{extras}' && echo ok"], cwd=tmp_path,
                             capture_output=True, text=True, env=dict(os.environ), timeout=60)
        assert run.returncode == 0 and run.stdout == "ok\n", run.stderr
        return run.stderr

    assert "pmstiff[fea]" in source("fea")
    assert "pmstiff[fea,test]" in source("test,fea")
    for extras in ("fea", "", "test,fea", "test"):                 # all there: quiet, no pip
        assert source(extras) == ""
    with open(tmp_path / "pyproject.toml", "a") as f:
        f.write("\n# changed\n")
    assert "pmstiff[fea,test]" in source("")                        # a change keeps every extra
    log = (tmp_path / ".venv" / "pip.log").read_text().splitlines()
    assert [line.rsplit(" ", 1)[1] for line in log] == [".[fea]", ".[fea,test]", ".[fea,test]"]
