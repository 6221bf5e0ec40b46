"""Shared test helpers.

``PMSTIFF_REQUIRE_ALL=1`` (set by .ci/run) turns a skip for a missing optional
system package or module into a failure, so CI really runs every test.
"""

from __future__ import annotations

import importlib
import os
import shutil

import pytest
from hypothesis import settings

from pmstiff import Design

REQUIRE_ALL = os.environ.get("PMSTIFF_REQUIRE_ALL") == "1"

# CI replays the same examples every run (a landing should not hang on a new random draw);
# developers' runs keep drawing new ones.
settings.register_profile("ci", derandomize=True, deadline=None)
if os.environ.get("CI"):
    settings.load_profile("ci")


def need(reason: str) -> None:
    """Skip with ``reason``, or fail when PMSTIFF_REQUIRE_ALL=1."""
    if REQUIRE_ALL:
        pytest.fail(f"PMSTIFF_REQUIRE_ALL=1 but {reason}")
    pytest.skip(reason)


def require_module(name: str, hint: str):
    try:
        return importlib.import_module(name)
    except Exception as exc:  # ImportError, or OSError from a missing shared library
        need(f"missing {name} ({exc.__class__.__name__}: {exc}); {hint}")


def require_binary(name: str, hint: str) -> str:
    path = shutil.which(name)
    if path is None:
        need(f"missing system program {name!r}; {hint}")
    return path


@pytest.fixture(scope="session")
def design() -> Design:
    return Design()
