"""A report section and the deformation columns that every section of the report shares."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

COMPONENTS = ("δx (mm)", "δy (mm)", "δz (mm)", "δθ (rad)", "δφ (rad)", "δψ (rad)")


@dataclass
class Section:
    """One part of the report: Markdown lines, summary lines for the terminal, files."""

    title: str
    lines: list[str] = field(default_factory=list)
    summary: list[str] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def extra_missing(title: str, extra: str, exc: Exception) -> Section:
    """The one-line section of a part of the report whose optional dependencies are not installed."""
    line = f"Skipped: the `{extra}` extra is not installed ({exc})."
    return Section(title, [line], [f"{title.lower()}: skipped, needs pip install 'pmstiff[{extra}]'"])
