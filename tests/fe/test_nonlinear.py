"""The engine's nonlinear equilibrium against the corotational FE model built from the same description
(OpenSees, docs/fea.md): the 2UPR–2PRU at the paper's case-4 pose and load, and the gallery 3-RPS."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pmstiff import Design, Manipulator, gallery
from pmstiff.data import paper_tables
from pmstiff.errors import PmStiffWarning
from tests.support import require_module

HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"


def _fe_path(m, q, w, factors, elements: int = 8):
    require_module("openseespy.opensees", HINT)
    from pmstiff.fea.corotational import deformation_path
    from pmstiff.fea.linear import spec_of
    path = deformation_path(spec_of(m), q, w, factors=factors, elements=elements)
    assert path["converged"]
    return path["D"]


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.fixture(scope="module")
def case4():
    case = paper_tables()["table2_cases"][3]
    m = Manipulator(Design()).mechanism
    q = m.assemble(task={"z": case["z"] / 1e3, "ry": case["beta"], "rx": case["gamma"]})
    return m, q, np.array(case["wrench"], float)


def test_the_2upr_2pru_follows_the_corotational_fe_to_the_full_case_4_load(case4):
    m, q, w = case4
    factors = (0.5, 1.0)
    for f, D in zip(factors, _fe_path(m, q, w, factors)):
        eq = m.equilibrium(q, f * w, steps=5, elements=8, estimate=False)
        assert _rel(eq.D, D) < 0.01
        # the load is far past linear there, and one spring per member misses the legs' P–δ
        assert _rel(f * m.deformation(q, w), D) > 0.02
    with pytest.warns(PmStiffWarning, match=r"with elements=1 springs per member the nonlinear answer is an "
                                            r"estimated \d+\.\d+% from 2 springs"):
        eq1 = m.equilibrium(q, w, steps=5, elements=1)
    # the estimate sees what one spring misses (a third of the displacement here)
    assert _rel(eq1.D, D) > 0.3 and eq1.error > 0.3


def test_the_gallery_3rps_follows_the_corotational_fe():
    m = gallery.build("3-rps")
    q = m.home
    w = np.array([2e4, -1e4, -5e4, 2e3, 1e3, 0.0])
    factors = (0.5, 1.0)
    for f, D in zip(factors, _fe_path(m, q, w, factors)):
        with warnings.catch_warnings():
            warnings.simplefilter("error", PmStiffWarning)
            eq = m.equilibrium(q, f * w, steps=5)
        assert eq.elements >= 4 and eq.error < 0.005
        assert _rel(eq.D, D) < 0.01
        assert _rel(f * m.deformation(q, w), D) > 0.03



@pytest.mark.slow
def test_near_its_limit_load_the_2upr_2pru_still_follows_the_fe_with_finer_members(case4):
    """At 2.25× case 4 (90 % of the load where both models stop, about 2.5×) the curve is steep;
    with 16 springs and 16 elements per member the two stay within 1 % (8 each: 1.8 %)."""
    m, q, w = case4
    D = _fe_path(m, q, w, (2.25,), elements=16)[-1]
    eq = m.equilibrium(q, 2.25 * w, steps=9, elements=16, estimate=False)
    assert eq.load_factor == 1.0 and not eq.limit
    assert _rel(eq.D, D) < 0.01
    assert _rel(2.25 * m.deformation(q, w), D) > 0.3                # far from linear there


def test_near_its_limit_load_the_3rps_follows_the_fe():
    """At 5.85× the reference load (90 % of where both stop, about 6.5×), 8 springs and 8 elements per member."""
    m = gallery.build("3-rps")
    q, w = m.home, np.array([2e4, -1e4, -5e4, 2e3, 1e3, 0.0])
    D = _fe_path(m, q, w, (5.85,))[-1]
    eq = m.equilibrium(q, 5.85 * w, steps=17, elements=8, estimate=False)
    assert eq.load_factor == 1.0 and _rel(eq.D, D) < 0.01
    assert _rel(5.85 * m.deformation(q, w), D) > 0.1
