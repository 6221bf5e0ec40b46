"""``pmstiff report``: the paper's checks reproduced as Markdown with figures.

:mod:`~pmstiff.io.markdown` holds the one type every section builder returns
(:class:`~pmstiff.io.markdown.ReportSection`) and the Markdown table; :mod:`~pmstiff.report.section` the
deformation columns they share;
:mod:`~pmstiff.report.paper` the paper's sections and :func:`build`, :mod:`~pmstiff.report.checks`
and :mod:`~pmstiff.report.gallery_checks` the finite-element checks, :mod:`~pmstiff.report.idealisation`
the idealisation error, :mod:`~pmstiff.report.views` the 3-D still.
"""

from __future__ import annotations

from .paper import build
from .section import ReportSection

__all__ = ["build", "ReportSection"]
