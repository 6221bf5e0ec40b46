import numpy as np
import pytest
from hypothesis import given, settings
from scipy.spatial.transform import Rotation

from pmstiff import Design, InputError, SingularPoseError, UnreachablePoseError
from pmstiff.data import MISPRINTS, paper_tables, table3
from pmstiff.machines.upr_pru.kinematics import assemble
from pmstiff.machines.upr_pru.stiffness import assemble_stiffness, deformation, evaluate, stiffness, stiffness_index
from pmstiff.report.paper import COLUMNS
from pmstiff.units import TO_PAPER
from tests.support import reachable_pose

CASES = paper_tables()["table2_cases"]


def ours(case, method="analytic"):
    return TO_PAPER * deformation(Design(), case["z"] / 1e3, case["beta"], case["gamma"],
                                  case["wrench"], method)


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"case{c['case']}")
def test_table3_theory_column(case):
    n = case["case"]
    got, ref = ours(case), np.array(table3("theory")[n])
    for j, col in enumerate(COLUMNS):
        printed = ref[j]
        if (n, col) == (4, "dphi_rad"):
            continue                                       # test_table3_case4_dphi_misprint
        if abs(printed) <= 1e-10:
            assert abs(got[j]) < 1e-12, (n, col)           # symmetric case 1: exactly zero
            continue
        tol = 5e-4 if n == 1 else 1.5e-2
        assert got[j] == pytest.approx(printed, rel=tol), (n, col)


def test_table3_case4_dphi_misprint():
    got = ours(CASES[3])[4]
    printed = table3("theory")[4][4]
    factor = MISPRINTS[("table3", 4, "dphi_rad")]
    assert factor == 0.1
    assert got / printed == pytest.approx(0.1, rel=1.5e-2)        # the exponent is off by one
    assert got == pytest.approx(printed * factor, rel=1.5e-2)
    # The linear model scales: case 4 equals case 3 with the loads scaled component-wise.
    c3 = CASES[2]
    scaled = sum(np.array(CASES[3]["wrench"][k]) / 100 * ours({**c3, "wrench": np.eye(6)[k] * 100})
                 for k in range(6))
    assert np.allclose(scaled, ours(CASES[3]), rtol=1e-10, atol=0)


@pytest.mark.parametrize("case", CASES[1:3], ids=lambda c: f"case{c['case']}")
def test_table3_fea_column(case):
    got, ref = ours(case), np.array(table3("fea_ansys_beam188")[case["case"]])
    assert np.allclose(got, ref, rtol=2e-2, atol=0)


@settings(max_examples=60, deadline=None)
@given(reachable_pose())
def test_k_symmetric_positive_definite_and_basis_invariant(pose):
    d = Design()
    res = evaluate(d, *pose)
    K = res.K_M
    assert np.abs(K - K.T).max() == 0
    assert np.linalg.eigvalsh(K).min() > 0
    rng = np.random.default_rng(abs(hash(pose)) % 2**32)
    # New wrench bases W·M: random rotations with columns scaled by 0.5–2 (well conditioned).
    M = Rotation.random(4, random_state=rng.integers(2**31)).as_matrix() * rng.uniform(0.5, 2, (4, 1, 3))
    W2 = res.W_L @ M
    C2 = np.swapaxes(M, -1, -2) @ res.C_L @ M
    assert np.abs(assemble_stiffness(W2, C2) - K).max() < 1e-10 * np.abs(K).max()


def test_deformation_equilibrium_and_energy():
    """D_M solves K_M·D = W; each limb's reaction f_L = K_L·W_Lᵀ·D balances the load."""
    d = Design()
    w = np.array([100, -50, 200, 30, -80, 10.0])
    res = evaluate(d, 0.55, 0.3, -0.2)
    D = deformation(d, 0.55, 0.3, -0.2, w)
    f = [np.linalg.solve(res.C_L[i], res.W_L[i].T @ D) for i in range(4)]
    assert np.allclose(sum(res.W_L[i] @ f[i] for i in range(4)), w, rtol=0, atol=1e-9)
    energy = sum(f[i] @ res.C_L[i] @ f[i] for i in range(4))     # Σ f_Lᵀ δ_L (paper Eq. 19)
    assert energy == pytest.approx(w @ D, rel=1e-10)
    assert stiffness_index(d, 0.55, 0.3, -0.2, w) == pytest.approx(1 / energy, rel=1e-10)


def test_kappa_scales_with_load_and_batches():
    d = Design()
    z = np.array([0.45, 0.55, 0.65])[:, None]
    b = np.radians([-30.0, 0.0, 20.0])
    w = np.array([100, 100, 100, 100, 100, 100.0])
    k = stiffness_index(d, z, b, 0.1, w)
    assert k.shape == (3, 3)
    for i in range(3):
        for j in range(3):
            assert k[i, j] == pytest.approx(float(stiffness_index(d, z[i, 0], b[j], 0.1, w)), rel=1e-13)
    assert np.allclose(stiffness_index(d, z, b, 0.1, 10 * w), k / 100, rtol=1e-12)
    assert (np.diff(k[:, 1]) < 0).all()                            # κ falls with height (paper Fig. 9)


def test_errors():
    d = Design()
    with pytest.raises(UnreachablePoseError, match="limb 3"):
        stiffness(d, 0.75, np.radians(40), 0.0)
    with pytest.raises(InputError, match="method"):
        stiffness(d, 0.6, 0, 0, method="fem")
    for bad in ([1, 2, 3], "abc", [1, 2, 3, 4, 5, np.nan], [[1, 2], [3, 4]]):
        with pytest.raises(InputError, match="wrench"):
            deformation(d, 0.6, 0, 0, bad)
    with pytest.raises(InputError, match="non-zero"):
        stiffness_index(d, 0.6, 0, 0, np.zeros(6))


def test_singular_pose():
    d = Design()
    from scipy.optimize import brentq
    b4 = brentq(lambda b: d.l**2 - (0.6 * np.tan(b) + d.l3 * np.cos(b) - d.l4)**2, -0.8, -0.6)
    assert np.degrees(b4) == pytest.approx(-40, abs=0.05)          # paper: β = ±40° at z = 600 mm
    with pytest.raises(SingularPoseError, match="parallel to x"):
        stiffness(d, 0.6, b4, 0.0)
    res = evaluate(d, 0.6, [b4, b4 + 1e-3, 0.0], 0.0, on_singular="nan")
    assert res.singular.tolist() == [True, False, False]
    assert np.isnan(res.K_M[0]).all() and np.isfinite(res.K_M[1:]).all()
    assert assemble(d, 0.6, b4, 0.0).margin.min() == 0
