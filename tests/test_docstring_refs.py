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


ROOT = SRC.parents[1]
DOCS = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]
PATH = re.compile(r"\b((?:tests|src|scripts|docs)/[\w./-]*\w)")
NAME = re.compile(r"`(pmstiff(?:\.[A-Za-z_]\w*)+)(?![\w/])")          # not a JSON schema id (pmstiff.deform/1)


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_the_docs_cite_paths_and_names_that_exist(doc):
    """The docs (docs/*.md, README.md) cite test files, sources and pmstiff names: each must exist, so a
    moved test or a renamed function fails here instead of leaving the reader a dead reference."""
    text = doc.read_text(encoding="utf-8")
    paths = sorted({p.rstrip(".") for p in PATH.findall(text)})
    missing = [p for p in paths if not (ROOT / p).exists() and not any(ROOT.glob(p))]
    assert not missing, f"{doc.name} cites {missing}, which do not exist"
    names = sorted({n.rstrip(".") for n in NAME.findall(text)})
    stale = [n for n in names if not _exists(n)]
    assert not stale, f"{doc.name} names {stale}, which do not exist"
