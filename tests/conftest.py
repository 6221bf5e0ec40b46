"""Session fixtures and the CI profile. The helpers tests import live in :mod:`tests.support`.

``PMSTIFF_REQUIRE_ALL=1`` (set by .ci/run) turns every skip into a failure, so CI really runs every
test: :func:`tests.support.need` fails instead of skipping, and the hook below fails any skip that
came another way (``pytest.importorskip``, a ``skipif``).
"""

from __future__ import annotations

import os
import sys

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


@pytest.fixture(autouse=True)
def _opensees_only_under_the_fe_marker(request, monkeypatch):
    """A test that builds an OpenSees model carries the ``fe`` marker (:func:`tests.support.requires_opensees`),
    so that ``-m "not fe"`` runs no OpenSees: any other test that builds one (or imports openseespy for the
    first time) fails, naming the marker."""
    if request.node.get_closest_marker("fe") is not None:
        yield
        return
    had = "openseespy.opensees" in sys.modules
    built = []
    if had:
        ops = sys.modules["openseespy.opensees"]
        original = ops.model

        def model(*args, **kwargs):
            built.append(args)
            return original(*args, **kwargs)

        monkeypatch.setattr(ops, "model", model)
    yield
    if built or (not had and "openseespy.opensees" in sys.modules):
        pytest.fail("this test uses OpenSees without the `fe` marker: decorate it with "
                    "tests.support.requires_opensees (or mark it `fe`)", pytrace=False)
