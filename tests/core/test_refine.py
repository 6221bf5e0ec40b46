"""The springs per member of the nonlinear statics: refined until converged, or pinned with an estimate
(pmstiff.core.loads.refine, docs/loads.md 5). The estimates are checked against solutions the test makes itself
at the neighbouring discretisations; tests/fea/test_nonlinear.py holds the defaults to the corotational FE."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from pmstiff import gallery
from pmstiff.core.loads import refine
from pmstiff.core.loads.nonlinear import Equilibrium
from pmstiff.errors import InputError, PmStiffWarning

MOMENT = 300 * np.array([0.0, 0.0, 0.0, 0.8, -0.55, 0.06])       # N·m: a pure moment at o


@pytest.fixture(scope="module")
def rps():
    """The gallery 3-RPS with slender legs (Ø20×2 mm tubes), where one spring per member is far off."""
    from pmstiff.core.mechanism import Mechanism
    urdf, yaml_text = gallery.files("3-rps")
    yaml_text = yaml_text.replace("rod: {shape: solid_circle, d: 0.05}", "rod: {shape: hollow_circle, d: 0.02, t: 0.002}")
    assert "hollow_circle" in yaml_text
    return Mechanism.from_texts(urdf, yaml_text)


def _record(D, K, s=1.0, limit=False) -> Equilibrium:
    return Equilibrium(np.asarray(D, float), s, np.asarray(K, float), np.zeros(1), {}, limit, "")


def test_the_measure_weighs_each_direction_by_its_own_stiffness():
    K = np.diag([4.0, 1e6, 9.0, 1.0, 1.0, 1.0])
    a, b = _record(np.ones(6), K), _record(np.ones(6), K)
    assert refine.change(a, b) == 0.0
    K2 = K.copy()
    K2[0, 0] = 4.2                                   # 5 % of the softest translational entry
    assert refine.change(_record(np.ones(6), K2), b) == pytest.approx(0.05, rel=1e-12)
    K3 = K.copy()
    K3[0, 2] = K3[2, 0] = 0.3                        # coupling: 0.3 / √(4·9) = 5 %
    assert refine.change(_record(np.ones(6), K3), b) == pytest.approx(0.05, rel=1e-12)
    # displacements in the stiffness' scale: √K_ii·D_i; here 1 % of the largest (√1e6 · 1)
    D = np.ones(6)
    D2 = D.copy()
    D2[1] += 0.01
    assert refine.change(_record(D2, K), b) == pytest.approx(0.01, rel=1e-9)
    # a limit point that moves: the load factor's change
    assert refine.change(_record(D, K, 0.8, True), _record(D, K, 1.0)) == pytest.approx(0.2)


def test_a_pinned_single_spring_is_flagged_with_its_measured_distance_from_two(rps):
    q = rps.home
    one = rps.equilibrium(q, MOMENT, elements=1, estimate=False)
    two = rps.equilibrium(q, MOMENT, elements=2, estimate=False)
    with pytest.warns(PmStiffWarning, match=r"elements=1 springs per member .* estimated \d+\.\d+% from 2 springs"):
        eq = rps.equilibrium(q, MOMENT, elements=1)
    assert eq.elements == 1 and eq.error == pytest.approx(refine.change(one, two), rel=1e-12)
    assert eq.error > 0.05
    np.testing.assert_array_equal(eq.D, one.D)               # the estimate does not change the answer


def test_the_default_refines_until_the_estimate_meets_the_tolerance(rps):
    q = rps.home
    with warnings.catch_warnings():
        warnings.simplefilter("error", PmStiffWarning)
        eq = rps.equilibrium(q, MOMENT)
    n = eq.elements
    assert n in refine.SEQUENCE and n >= 4
    coarse = rps.equilibrium(q, MOMENT, elements=n // 2, estimate=False)
    fine = rps.equilibrium(q, MOMENT, elements=n, estimate=False)
    assert eq.error == pytest.approx(refine.change(coarse, fine) / 3, rel=1e-9) and eq.error < refine.TOLERANCE
    np.testing.assert_allclose(eq.D, fine.D, rtol=0, atol=1e-15)
    np.testing.assert_allclose(eq.K_T, fine.K_T, rtol=1e-12)
    # one coarser step was not enough, so the search did not stop early
    coarser = rps.equilibrium(q, MOMENT, elements=n // 4, estimate=False)
    assert refine.change(coarser, coarse) / 3 >= refine.TOLERANCE
    # the error falls as 1/n² (the estimate's premise): each doubling shrinks the change about fourfold
    ratio = refine.change(coarser, coarse) / refine.change(coarse, fine)
    assert 3.0 < ratio < 5.5


def test_machines_without_members_need_no_refinement():
    from tests.core.test_nonlinear import _spring_ups  # rigid legs on actuator springs
    m, _ = _spring_ups(2e6)
    eq = m.equilibrium(m.home, [0.0, 0.0, -2000.0, 0.0, 0.0, 0.0])
    assert eq.elements == 1 and eq.error == 0.0


@pytest.mark.parametrize("bad", [0, 65, 2.5, True, "8", -1])
def test_bad_springs_per_member_are_named(bad):
    m = gallery.build("3-rps")
    with pytest.raises(InputError, match=r"elements = .*expected None .* or a whole number of springs per member, "
                                         r"1 to 64"):
        m.equilibrium(m.home, MOMENT, elements=bad)


@pytest.mark.parametrize("bad", ["no", 0, None])
def test_estimate_must_be_true_or_false(rps, bad):
    """``estimate="no"`` is truthy: it ran the estimate it was meant to skip. Refused, naming the value."""
    w = np.array([0.0, 0.0, -2.0e3, 0.0, 0.0, 0.0])
    for call in (rps.equilibrium, rps.tangent_stiffness):
        with pytest.raises(InputError, match=rf"^estimate = {re.escape(repr(bad))}: expected True or False$"):
            call(rps.home, w, elements=2, estimate=bad)
    assert rps.equilibrium(rps.home, w, elements=2, estimate=np.False_).error is None   # numpy's bool is a bool


def test_the_legs_of_a_6ups_buckle_towards_euler_as_the_springs_double():
    """A vertical dead load on the gallery 6-UPS: its six pinned–pinned legs (U below, S above) buckle together,
    a bifurcation the stepping must call a limit point. With n springs per leg the limit load comes down on
    the Euler estimate (the load that takes the legs' linear axial force to π²EI/L²) as 1/n²."""
    import pinocchio as pin

    from pmstiff.core.loads.virtual_tree import member_springs
    m = gallery.build("6-ups")
    q = m.home
    sol = m.solve(q, [0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    springs = {s.name: s for s in member_springs(m, q, 1)}
    data = m.model.createData()
    pin.framesForwardKinematics(m.model, data, q)
    ratios = []
    for mem in m.members:
        axis, P_E = springs[f"member {mem.name}"].euler
        axis = data.oMf[m.frame_id(mem.to_frame)].rotation @ axis
        ratios.append(P_E / abs(float(np.reshape(sol.member_wrenches[mem.name], -1)[:3] @ axis)))
    F_euler = min(ratios)
    load = [0.0, 0.0, -1e9, 0.0, 0.0, 0.0]
    F = {}
    for n in (2, 4):
        eq = m.equilibrium(q, load, elements=n, estimate=False)
        assert eq.limit and "limit point" in eq.message
        F[n] = eq.load_factor * 1e9
    assert F_euler < F[4] < F[2]
    assert 3.5 < (F[2] - F_euler) / (F[4] - F_euler) < 5.0


def _series(fail=(), c: float = 0.3):
    """A fake solve(n): D = 1 + c/n² (every entry), K = I; ConvergenceError for n in ``fail``."""
    from pmstiff.errors import ConvergenceError
    calls = []

    def solve(n):
        calls.append(n)
        if n in fail:
            raise ConvergenceError(f"n = {n}")
        return _record(np.full(6, 1.0 + c / n**2), np.eye(6))
    return solve, calls


def test_the_search_stops_at_the_first_doubling_within_the_tolerance():
    solve, calls = _series(c=0.03)                 # changes 2.25 %, 0.56 %, 0.14 %: /3 under 0.5 % from 2 → 4
    eq = refine.refined(solve, None, "fake", True)
    assert calls == [1, 2, 4] and eq.elements == 4
    D2, D4 = 1 + 0.03 / 4, 1 + 0.03 / 16
    assert eq.error == pytest.approx(abs(D2 - D4) / D4 / 3, rel=1e-12)


def test_two_failures_in_a_row_raise_and_a_failed_finest_returns_the_best_with_a_warning():
    from pmstiff.errors import ConvergenceError
    solve, calls = _series(fail=(1, 2))
    with pytest.raises(ConvergenceError, match="n = 2"):
        refine.refined(solve, None, "fake", True)
    solve, calls = _series(fail=(16,), c=30.0)    # never converged by 8, then the finest fails
    with pytest.warns(PmStiffWarning, match="8 springs per member is the finest that converged"):
        eq = refine.refined(solve, None, "fake", True)
    assert calls == [1, 2, 4, 8, 16] and eq.elements == 8 and eq.error is None
    solve, calls = _series(fail=(4,), c=30.0)     # a failure between: 8 has nothing to compare with, 16 does
    with pytest.warns(PmStiffWarning, match="estimated error"):
        eq = refine.refined(solve, None, "fake", True)
    assert eq.elements == 16 and eq.error == pytest.approx(
        refine.change(_record(np.full(6, 1 + 30 / 64), np.eye(6)), _record(np.full(6, 1 + 30 / 256), np.eye(6))) / 3)


def test_springs_per_member_that_pinocchio_could_not_hold_are_refused_before_any_memory():
    """A user Delta's nine members with 16 springs each make a tree of ~890 coordinates: a Pinocchio 4.1 Data of
    it would take ~23 GB (it was killed by the OOM killer); refused, naming the most springs that fit."""
    m = gallery.build("delta")
    nv16 = m.model.nv + 6 * 16 * len(m.members)
    assert nv16 > refine.LIMIT_NV
    with pytest.raises(InputError, match=rf"elements = 16 springs per member make a tree of {nv16} coordinates.*"
                                         rf"expected at most {refine.LIMIT_NV} coordinates: elements <= (\d+)") as err:
        m.equilibrium(m.home, MOMENT, elements=16, estimate=False)
    most = int(re.search(r"elements <= (\d+)", str(err.value)).group(1))
    assert m.model.nv + 6 * most * len(m.members) <= refine.LIMIT_NV < m.model.nv + 6 * (most + 1) * len(m.members)
