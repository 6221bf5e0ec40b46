"""The three layers: core names no machine and imports nothing above it; machines import no application."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "pmstiff"
APPS = {p.stem for p in SRC.glob("*.py")} - {"__init__", "__main__", "errors", "units"} | {"explore"}


def imported(path: Path) -> set[str]:
    """Absolute names of the pmstiff modules ``path`` imports (relative imports resolved)."""
    package = ["pmstiff", *path.relative_to(SRC).parent.parts]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            out |= {mod} | {f"{mod}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
    return {m for m in out if m.startswith("pmstiff")}


def layer(name: str) -> str | None:
    parts = name.split(".")
    if len(parts) < 2:
        return None
    if parts[1] == "core":
        return "core"
    if parts[1] == "machines":
        return "machines"
    return "apps" if parts[1] in APPS else None


@pytest.mark.parametrize("path", sorted(SRC.rglob("*.py")), ids=lambda p: str(p.relative_to(SRC)))
def test_imports_point_down(path):
    here = layer(".".join(["pmstiff", *path.relative_to(SRC).with_suffix("").parts]))
    above = {"core": {"machines", "apps"}, "machines": {"apps"}}.get(here, set())
    wrong = sorted(m for m in imported(path) if layer(m) in above)
    assert not wrong, f"{path.relative_to(SRC)} ({here}) imports {wrong} from a layer above it"


def test_core_names_no_machine():
    words = ("upr_pru", "2upr", "gough", "stewart", "tricept", "exechon", "delta", "3-rps", "3-prs")
    for path in (SRC / "core").glob("*.py"):
        text = path.read_text(encoding="utf-8").lower()
        assert not [w for w in words if w in text], path.name
