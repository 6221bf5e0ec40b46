"""Session fixtures and the CI profile. The helpers tests import live in :mod:`tests.support`.

``PMSTIFF_REQUIRE_ALL=1`` (set by .ci/run) turns every skip into a failure, so CI really runs every
test: :func:`tests.support.need` fails instead of skipping, and the hook below fails any skip that
came another way (``pytest.importorskip``, a ``skipif``).
"""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

from pmstiff import Design
from tests.support import REQUIRE_ALL

# CI replays the same examples every run (a landing should not hang on a new random draw);
# developers' runs keep drawing new ones.
settings.register_profile("ci", derandomize=True, deadline=None)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if REQUIRE_ALL and report.skipped and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"PMSTIFF_REQUIRE_ALL=1 but the test was skipped: {report.longrepr}"


@pytest.fixture(scope="session")
def design() -> Design:
    return Design()


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    """A module-level ``pytest.importorskip`` skips at collection: under PMSTIFF_REQUIRE_ALL=1 that fails too."""
    outcome = yield
    report = outcome.get_result()
    if REQUIRE_ALL and report.skipped:
        report.outcome = "failed"
