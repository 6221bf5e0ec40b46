"""The engine's nonlinear equilibrium against the corotational FE model built from the same description
(OpenSees, docs/fea.md): the 2UPR–2PRU at the paper's case-4 pose and load, and the gallery 3-RPS."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

from pmstiff import Design, Manipulator, Mechanism, gallery
from pmstiff.data import paper_tables
from pmstiff.errors import PmStiffWarning
from tests.support import require_module

pytestmark = pytest.mark.fe          # every test here builds OpenSees models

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


def _sane_load(m, q, direction, target: float):
    """``direction`` scaled so that the linear platform deflection is ``target`` × the machine's length, or
    so that the most loaded member carries 30 % of its Euler load π²EI/L², whichever is smaller."""
    from pmstiff.core.loads.virtual_tree import member_springs
    L = m.length_scale
    D = m.deformation(q, direction)
    scale = target * L / max(np.linalg.norm(D[:3]), L * np.linalg.norm(D[3:]))
    sol = m.solve(q, direction)
    springs = {s.name: s for s in member_springs(m, q, 1)}
    data = m.model.createData()
    pin.framesForwardKinematics(m.model, data, q)
    for mem in m.members:
        s = springs[f"member {mem.name}"]
        axis_local, P_E = s.euler
        axis = data.oMf[m.frame_id(mem.to_frame)].rotation @ axis_local
        P = abs(float(np.reshape(sol.member_wrenches[mem.name], -1)[:3] @ axis))
        if P > 0:
            scale = min(scale, 0.3 * P_E / P)
    return scale * np.asarray(direction, float)


@pytest.mark.slow
@pytest.mark.parametrize("name", gallery.names())
def test_the_default_equilibrium_of_every_gallery_machine_is_within_1_percent_of_the_fe(name):
    """Converged by default (docs/loads.md 5): the platform's nonlinear displacement and K_T against the
    corotational FE (8 elements per member; its K_T by central differences of its load map, ±2 % of the
    largest load component), at a load that moves the platform by 0.5 % of the machine's
    size or loads a member to 30 % of its Euler load. There K_0 is 6–13 % from the FE's K_T on all but the
    6-UPS and the Delta (0.02–0.3 %: their K_T is checked through D only)."""
    from pmstiff.fea.opensees import relative_errors
    m = gallery.build(name)
    q = m.home
    w = _sane_load(m, q, [0.6, -0.3, 1.0, 0.1, 0.2, -0.05], 0.005)
    D = _fe_path(m, q, w, (1.0,))[-1]
    with warnings.catch_warnings():
        warnings.simplefilter("error", PmStiffWarning)
        eq = m.equilibrium(q, w)
    assert eq.error < 0.005
    err = max(relative_errors(eq.D, D, m.length_scale))
    assert err < 0.01
    # and no worse than the linear answer (which is 0.04 % off on the 6-UPS there, 2–6 % on the others)
    assert err <= max(max(relative_errors(m.deformation(q, w), D, m.length_scale)), 1e-3)
    if name in ("6-ups", "delta"):
        return                  # the load changes their K by 0.02–0.3 % only: a K_T check would test K_0
    h = 0.02 * np.abs(w).max() * np.r_[[1.0] * 3, [m.length_scale] * 3]
    C = np.column_stack([(_fe_path(m, q, w + h[i] * e, (1.0,))[-1] - _fe_path(m, q, w - h[i] * e, (1.0,))[-1])
                         / (2 * h[i]) for i, e in enumerate(np.eye(6))])
    K_fe = np.linalg.inv(C)
    d = np.sqrt(np.abs(np.diag(K_fe)))

    def off(K):
        return (np.abs(K - K_fe) / np.outer(d, d)).max()

    assert off(eq.K_T) < 0.01 and off(m.stiffness(q)) > 0.05            # the load changes K there


def test_a_user_3rps_under_a_pure_moment_converges_by_default_and_one_spring_is_flagged():
    """The 3-RPS of the loads issue (legs 0.65 m, Ø30×3 mm steel tubes) under W = 300·(0, 0, 0, 0.8, −0.55, 0.06):
    K_T and D by default within 1 % of the FE (K_T from central differences of the FE's load map), one spring
    per member more than 5 % off and flagged by its estimate."""
    urdf, text = gallery.files("3-rps")
    text = text.replace("rod: {shape: solid_circle, d: 0.05}", "rod: {shape: hollow_circle, d: 0.03, t: 0.003}")
    m = Mechanism.from_texts(urdf, text)
    q = m.home
    W = 300 * np.array([0.0, 0.0, 0.0, 0.8, -0.55, 0.06])
    steps = np.r_[[20.0] * 3, [6.0] * 3]
    fe = [_fe_path(m, q, W + sgn * h * e, (1.0,))[-1] for e, h in zip(np.eye(6), steps) for sgn in (1, -1)]
    C = np.column_stack([(fe[2 * i] - fe[2 * i + 1]) / (2 * steps[i]) for i in range(6)])
    K_fe = np.linalg.inv(C)
    D_fe = _fe_path(m, q, W, (1.0,))[-1]
    d = np.sqrt(np.diag(K_fe))

    def off(K):
        return float((np.abs(K - K_fe) / np.outer(d, d)).max())

    with warnings.catch_warnings():
        warnings.simplefilter("error", PmStiffWarning)
        eq = m.equilibrium(q, W)
    assert off(eq.K_T) < 0.01 and _rel(eq.D, D_fe) < 0.01
    with pytest.warns(PmStiffWarning, match="elements=1 springs per member"):
        one = m.equilibrium(q, W, elements=1)
    assert off(one.K_T) > 0.05 and one.error > 0.05
    assert off(m.stiffness(q)) > 0.05                      # the load changes K: the test is not of K_0
