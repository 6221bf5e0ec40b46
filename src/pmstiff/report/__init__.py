"""``pmstiff report``: the paper's checks reproduced as Markdown with figures.

:mod:`~pmstiff.report.section` holds the one type every section builder returns;
:mod:`~pmstiff.report.paper` the paper's sections and :func:`build`, :mod:`~pmstiff.report.checks`
and :mod:`~pmstiff.report.gallery_checks` the finite-element checks, :mod:`~pmstiff.report.idealisation`
the idealisation error, :mod:`~pmstiff.report.views` the 3-D still.
"""

from __future__ import annotations

from .paper import build
from .section import Section

__all__ = ["build", "Section"]
