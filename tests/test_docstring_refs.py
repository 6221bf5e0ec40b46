"""Every Sphinx-style reference in a docstring or comment of src/pmstiff (``:mod:`pmstiff.x```,
``:func:``, ``:class:``, ``:meth:``, ``:attr:``, ``:data:``) names something that exists, so a
renamed function or a moved module fails here; and no docstring cites the developers' SPEC.md."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "pmstiff"
ROLE = re.compile(r":(mod|func|class|meth|attr|data|exc):`~?(pmstiff(?:\.\w+)+)`")


def _exists(name: str) -> bool:
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return False
        return True
    return False


@pytest.mark.parametrize("path", sorted(SRC.rglob("*.py")), ids=lambda p: str(p.relative_to(SRC)))
def test_references_resolve(path):
    text = path.read_text(encoding="utf-8")
    stale = sorted({m.group(2) for m in ROLE.finditer(text) if not _exists(m.group(2))})
    assert not stale, f"{path.relative_to(SRC)} refers to {stale}, which do not exist"
    assert "SPEC.md" not in text, f"{path.relative_to(SRC)} cites SPEC.md, which is not part of the package"
