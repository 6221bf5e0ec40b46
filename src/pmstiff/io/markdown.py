"""The report's building blocks, below everything that makes a part of a report (the paper's report, the
gallery checks, the design exploration): one section record and one Markdown table."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class ReportSection:
    """One part of a report: its title, Markdown lines, summary lines for the terminal, the files it names."""

    title: str
    lines: list[str] = field(default_factory=list)
    summary: list[str] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def table(head, rows) -> list[str]:
    """A Markdown table: the header ``head`` (cells) and ``rows`` (each a sequence of cells, shown with str)."""
    return (["| " + " | ".join(str(h) for h in head) + " |", "|" + "---|" * len(head)]
            + ["| " + " | ".join(str(c) for c in row) + " |" for row in rows])
