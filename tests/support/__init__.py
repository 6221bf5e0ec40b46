"""What the tests share: skips that ``PMSTIFF_REQUIRE_ALL=1`` (set by .ci/run) turns into failures, so
CI really runs every test, and Hypothesis strategies for reachable poses of the built-in designs.
The test machines' generators and the viewer tests' helpers are the modules beside this one."""

from __future__ import annotations

import importlib
import os
import shutil

import numpy as np
import pytest
from hypothesis import assume
from hypothesis import strategies as st

from pmstiff import Design
from pmstiff.machines.upr_pru.kinematics import assemble

REQUIRE_ALL = os.environ.get("PMSTIFF_REQUIRE_ALL") == "1"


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


#: The one install hint of the finite-element tests.
OPENSEES_HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"


def requires_opensees(test):
    """A test that builds OpenSees models: the ``fe`` marker, and openseespy required (skipped without it,
    failed under PMSTIFF_REQUIRE_ALL=1) before the test runs. Works on functions and classes."""
    import functools

    if isinstance(test, type):
        return pytest.mark.fe(test)

    @functools.wraps(test)
    def run(*args, **kwargs):
        require_module("openseespy.opensees", OPENSEES_HINT)
        return test(*args, **kwargs)

    return pytest.mark.fe(run)


def quiet(err: str) -> str:
    """A command's stderr without numba's once-per-environment compile notice (``pmstiff: compiling ...``,
    printed by the first batch that compiles in a fresh clone, whichever test that is)."""
    return "".join(line for line in err.splitlines(keepends=True) if not line.startswith("pmstiff: compiling "))


def require_binary(name: str, hint: str) -> str:
    path = shutil.which(name)
    if path is None:
        need(f"missing system program {name!r}; {hint}")
    return path


@st.composite
def reachable_pose(draw, design: Design = Design(), margin: float = 1e-4):
    """(z, β, γ) in the design's ranges, reachable, with every Eq. 4 radicand above
    ``margin``·l² (away from the PRU singularity)."""
    z = draw(st.floats(*design.z_range))
    b = draw(st.floats(-design.beta_limit, design.beta_limit))
    g = draw(st.floats(-design.gamma_limit, design.gamma_limit))
    asm = assemble(design, z, b, g, on_unreachable="nan")
    assume(bool(asm.reachable) and float(np.min(asm.margin)) > margin * design.l**2)
    return z, b, g
