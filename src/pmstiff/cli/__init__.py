"""The ``pmstiff`` command line: :mod:`~pmstiff.cli.entry` (parser, the paper machine's commands,
``main``), one module per command group (:mod:`~pmstiff.cli.machine` for ``--machine``,
:mod:`~pmstiff.cli.view`, :mod:`~pmstiff.cli.validate`, :mod:`~pmstiff.cli.explore`), and
:mod:`~pmstiff.cli.args` (argument types in paper units)."""

from __future__ import annotations

from .entry import build_parser, main

__all__ = ["main", "build_parser"]
