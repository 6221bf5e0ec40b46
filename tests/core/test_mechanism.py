"""The generic engine on machines it was not written for: closed forms, invariances, both methods."""

from __future__ import annotations

import numpy as np
import pytest

import pmstiff
from pmstiff.core.spatial.screws import twist_transport
from tests.support.machines import NU, E, rps3, ups6


def _rel(a, b) -> float:
    return float(np.abs(np.asarray(a) - b).max() / np.abs(b).max())


def _line(s, point, o):
    return np.concatenate([s, np.cross(point - o, s)])


def _ups_closed_form(g, k_series=None):
    """K = Σ k_i·w_i·w_iᵀ with 1/k_i = L/EA (+ 1/k_a): w the leg's line through its S centre."""
    A = np.pi * g["d"] ** 2 / 4
    K = np.zeros((6, 6))
    for i, (B, P) in enumerate(zip(g["B"], g["P"])):
        L = np.linalg.norm(P - B)
        w = _line((P - B) / L, P, g["o"])
        c = L / (E * A) + (k_series.get(i, np.inf) ** -1 if k_series else 0.0)
        K += np.outer(w, w) / c
    return K


def _rps_closed_form(g):
    """Each leg: axial line (L/EA) and the line through S parallel to the R axis (L³/3EI + L/kGA)."""
    d = g["d"]
    A, I, G = np.pi * d**2 / 4, np.pi * d**4 / 64, E / (2 * (1 + NU))
    k = 6 * (1 + NU) / (7 + 6 * NU)
    K = np.zeros((6, 6))
    for B, P, r in zip(g["B"], g["P"], g["r_axes"]):
        L = np.linalg.norm(P - B)
        w1, w2 = _line((P - B) / L, P, g["o"]), _line(r, P, g["o"])
        K += E * A / L * np.outer(w1, w1) + np.outer(w2, w2) / (L**3 / (3 * E * I) + L / (k * G * A))
    return K


@pytest.fixture(scope="module")
def ups():
    u, y, g = ups6()
    return pmstiff.Mechanism.from_texts(u, y, source="ups6.yaml"), g


@pytest.fixture(scope="module")
def rps():
    u, y, g = rps3()
    return pmstiff.Mechanism.from_texts(u, y, source="rps3.yaml"), g


def _poses(m, n, seed, spread=0.04):
    """Assembled poses around home: task coordinates perturbed."""
    rng = np.random.default_rng(seed)
    home = m.task_values(m.home)
    out = []
    for _ in range(n):
        target = {c: v + rng.uniform(-spread, spread) for c, v in home.items()}
        out.append(m.assemble(task=target))
    return np.array(out)


@pytest.mark.parametrize("method", ["energy", "limbs"])
def test_ups_equals_axial_line_sum(ups, method):
    m, g = ups
    # The premise of the closed form: U and S release bending, so each leg carries one wrench.
    assert all(lw.W.shape == (6, 1) for lw in m.limb_wrenches(m.home))
    assert _rel(m.stiffness(m.home, method=method), _ups_closed_form(g)) < 1e-11


def test_ups_away_from_home_equals_closed_form(ups):
    m, g = ups
    for q in _poses(m, 3, seed=1):
        B = np.array([m.placement(q, f"leg{i}_cyl").translation for i in range(6)])
        P = np.array([m.placement(q, f"leg{i}_rod").translation for i in range(6)])
        o = m.placement(q, "platform").translation
        K_ref = _ups_closed_form({"B": B, "P": P, "o": o, "d": g["d"]})
        assert _rel(m.stiffness(q, method="energy"), K_ref) < 1e-10
        assert _rel(m.stiffness(q, method="limbs"), K_ref) < 1e-10


@pytest.mark.parametrize("method", ["energy", "limbs"])
def test_rps_equals_two_wrench_closed_form(rps, method):
    m, g = rps
    assert [lw.W.shape[1] for lw in m.limb_wrenches(m.home)] == [2, 2, 2]
    assert _rel(m.stiffness(m.home, method=method), _rps_closed_form(g)) < 1e-11


def test_mobility_and_nq_nv(ups, rps):
    m, _ = ups
    assert (m.model.nq, m.model.nv) == (22, 21)            # one quaternion
    mob = m.mobility(m.home)
    assert (mob.free, mob.locked) == (6, 0)
    mob = rps[0].mobility(rps[0].home)
    assert (mob.free, mob.locked) == (3, 0)


def test_assemble_from_actuators_and_task_roundtrip(ups):
    m, _ = ups
    q = _poses(m, 1, seed=5)[0]
    q2 = m.assemble(actuators=m.actuator_values(q))
    assert m.closure_residual(q2) < 1e-12
    np.testing.assert_allclose(list(m.task_values(q2).values()), list(m.task_values(q).values()), atol=1e-10)


def test_rooted_through_another_limb(ups, rps):
    m, _ = ups
    u, y, _ = ups6(root=3)
    m3 = pmstiff.Mechanism.from_texts(u, y)
    assert _rel(m3.stiffness(m3.home, method="energy"), m.stiffness(m.home, method="energy")) < 1e-11
    u, y, _ = rps3(root=2)
    r2 = pmstiff.Mechanism.from_texts(u, y)
    assert _rel(r2.stiffness(r2.home), rps[0].stiffness(rps[0].home)) < 1e-11


@pytest.mark.parametrize("maker", [ups6, rps3])
def test_platform_frame_moved_transforms_by_adjoint(maker):
    shift = np.array([0.05, -0.03, 0.12])
    u, y, _ = maker()
    m = pmstiff.Mechanism.from_texts(u, y)
    u2, y2, _ = maker(platform_shift=shift)
    m2 = pmstiff.Mechanism.from_texts(u2, y2)
    # A twist at o' = o + r is X(r)·t; the energy is the same, so K' = X(−r)ᵀ·K·X(−r).
    X = twist_transport(-shift)
    K, K2 = m.stiffness(m.home, method="energy"), m2.stiffness(m2.home, method="energy")
    assert _rel(K2, X.T @ K @ X) < 1e-10


def test_platform_frame_rotation_does_not_matter():
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    u, y, _ = ups6()
    u2, y2, _ = ups6(platform_R=R)
    K = pmstiff.Mechanism.from_texts(u, y).stiffness(pmstiff.Mechanism.from_texts(u, y).home)
    m2 = pmstiff.Mechanism.from_texts(u2, y2)
    assert _rel(m2.stiffness(m2.home), K) < 1e-11


def test_compliant_actuator_adds_its_series_term(ups):
    m, g = ups
    k_a = 3.0e7
    u, y, _ = ups6(extra_elastic=f"  actuators: {{leg2_p: {k_a!r}}}\n")
    ma = pmstiff.Mechanism.from_texts(u, y)
    K_ref = _ups_closed_form(g, {2: k_a})
    for method in ("energy", "limbs"):
        assert _rel(ma.stiffness(ma.home, method=method), K_ref) < 1e-10


def test_compliant_joint_adds_its_series_term(ups):
    m, g = ups
    # leg 4's U joint: at q = 0 its child frame has z along the leg; only the axial axis is compliant.
    k_j = 5.0e7
    extra = f"  joints: {{leg4_u2: {{stiffness: [.inf, .inf, {k_j!r}, .inf, .inf, .inf]}}}}\n"
    u, y, _ = ups6(extra_elastic=extra)
    mj = pmstiff.Mechanism.from_texts(u, y)
    K_ref = _ups_closed_form(g, {4: k_j})
    for method in ("energy", "limbs"):
        assert _rel(mj.stiffness(mj.home, method=method), K_ref) < 1e-10


def test_stiff_joint_recovers_rigid_result(rps):
    m, _ = rps
    big = 1e20 * 2.3e8                                       # 1e20 times the legs' axial EA/L
    extra = ("  joints: {leg1_r: {stiffness: [%r, %r, %r, %r, %r, .inf]}}\n" % ((big,) * 5))
    u, y, _ = rps3(extra_elastic=extra)
    mj = pmstiff.Mechanism.from_texts(u, y)
    assert _rel(mj.stiffness(mj.home, method="energy"), m.stiffness(m.home)) < 1e-8
    assert _rel(mj.stiffness(mj.home, method="limbs"), m.stiffness(m.home)) < 1e-8


def test_spherical_base_legs_have_idle_spins_and_same_stiffness(ups):
    m, g = ups
    u, y, _ = ups6(spherical_base=True)
    ms = pmstiff.Mechanism.from_texts(u, y)
    # An S–P–S leg spins about its own axis without energy: removed, not a singularity.
    assert ms.mobility(ms.home).locked == 0
    assert _rel(ms.stiffness(ms.home), _ups_closed_form(g)) < 1e-11


def test_batch_equals_scalar_and_deformation_and_index(rps):
    m, _ = rps
    qs = _poses(m, 4, seed=2)
    K = m.stiffness(qs)
    assert K.shape == (4, 6, 6)
    for k in range(4):
        np.testing.assert_allclose(K[k], m.stiffness(qs[k]), rtol=1e-13, atol=0)
    w = np.array([10.0, -20.0, 300.0, 1.0, 2.0, -3.0])
    D = m.deformation(qs, w)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", K, D), np.broadcast_to(w, (4, 6)), rtol=1e-9, atol=1e-9)
    kappa = m.stiffness_index(qs, w)
    np.testing.assert_allclose(kappa, 1.0 / np.einsum("i,ni->n", w, D), rtol=1e-12)


def test_solve_energy_balance_and_member_wrenches(rps):
    m, _ = rps
    q = m.home
    w = np.array([50.0, -30.0, 400.0, 2.0, -1.0, 0.5])
    sol = m.solve(q, w)
    np.testing.assert_allclose(sol.D, m.deformation(q, w), rtol=1e-10, atol=0)
    # Strain energy stored in the members equals the work of the load, ½·Wᵀ·D.
    stored = sum(0.5 * sol.member_twists[k] @ sol.member_wrenches[k] for k in sol.member_twists)
    assert stored == pytest.approx(sol.energy, rel=1e-9)
    # Each leg is a serial chain: its member carries exactly what the limb transmits; the three
    # members' wrenches moved to o balance the load.
    o = m.placement(q, "platform").translation
    total = np.zeros(6)
    for member in m.members:
        wr = sol.member_wrenches[member.name]
        tip = m.placement(q, member.to_frame).translation
        total += np.concatenate([wr[:3], wr[3:] + np.cross(tip - o, wr[:3])])
    np.testing.assert_allclose(total, w, rtol=1e-8, atol=1e-8 * np.abs(w).max())


def test_locked_mobility_is_singular(rps):
    m, _ = rps
    u, y, _ = rps3()
    y = y.replace("name_mot: ['leg0_p', 'leg1_p', 'leg2_p']", "name_mot: ['leg0_p', 'leg1_p']")
    m2 = pmstiff.Mechanism.from_texts(u, y)
    assert m2.mobility(m2.home).locked == 1
    for method in ("energy", "auto"):
        with pytest.raises(pmstiff.SingularPoseError, match="singular|mobility"):
            m2.stiffness(m2.home, method=method)
    K = m2.stiffness(np.stack([m2.home, m2.home]), on_invalid="nan")
    assert np.isnan(K).all()


def test_no_elastic_data_kinematics_work_stiffness_says_which_keys():
    u, y, _ = ups6(elastic=False)
    m = pmstiff.Mechanism.from_texts(u, y, source="bare.yaml")
    assert m.mobility(m.home).free == 6
    assert "elastic.members" in m.describe_missing_elastic()
    with pytest.raises(pmstiff.InputError, match=r"bare\.yaml.*elastic\.members"):
        m.stiffness(m.home)


def test_screw_view_equals_energy_method(ups, rps):
    for m in (ups[0], rps[0]):
        q = m.home
        K = sum(lw.W @ np.linalg.inv(lw.C) @ lw.W.T for lw in m.limb_wrenches(q))
        assert _rel(K, m.stiffness(q, method="energy")) < 1e-11


def test_rectangular_legs_follow_section_y():
    # Legs of b x h rectangles with the section's y axis along the R axis (the lower link's y): the
    # force through S parallel to the R axis bends them about the section z axis (Iz = h·b³/12).
    b, h = 0.04, 0.015
    u, y, g = rps3()
    y = y.replace("{rod: {shape: solid_circle, d: 0.03}}", f"{{rod: {{shape: solid_rectangle, b: {b}, h: {h}}}}}")
    y = y.replace("section: rod,", "section: rod, section_y: [0.0, 1.0, 0.0],")
    m = pmstiff.Mechanism.from_texts(u, y)
    A, Iz, G = b * h, h * b**3 / 12, E / (2 * (1 + NU))
    k = 10 * (1 + NU) / (12 + 11 * NU)
    K = np.zeros((6, 6))
    for B, P, r in zip(g["B"], g["P"], g["r_axes"]):
        L = np.linalg.norm(P - B)
        w1, w2 = _line((P - B) / L, P, g["o"]), _line(r, P, g["o"])
        K += E * A / L * np.outer(w1, w1) + np.outer(w2, w2) / (L**3 / (3 * E * Iz) + L / (k * G * A))
    for method in ("energy", "limbs"):
        assert _rel(m.stiffness(m.home, method=method), K) < 1e-11


def test_solve_reports_compliant_actuator_and_joint_loads(ups):
    m, g = ups
    extra = ("  actuators: {leg2_p: 3.0e7}\n"
             "  joints: {leg4_u2: {stiffness: [.inf, .inf, 5.0e7, .inf, .inf, .inf]}}\n")
    u, y, _ = ups6(extra_elastic=extra)
    mc = pmstiff.Mechanism.from_texts(u, y)
    q = mc.home
    w = np.array([30.0, -80.0, 900.0, 5.0, 12.0, -7.0])
    sol = mc.solve(q, w)
    # Legs carry axial forces only: the actuator and the U joint carry their leg's member force.
    for i, where in ((2, sol.actuator_forces["leg2_p"]), (4, sol.joint_wrenches["leg4_u2"])):
        s = (g["P"][i] - g["B"][i]) / np.linalg.norm(g["P"][i] - g["B"][i])
        axial = sol.member_wrenches[f"leg{i}"][:3] @ s
        got = where if np.ndim(where) == 0 else where[:3] @ s
        assert abs(got) == pytest.approx(abs(axial), rel=1e-8)
    # The deflections and the actuator's stroke change store the work of the load.
    stored = sum(0.5 * sol.member_twists[k] @ sol.member_wrenches[k] for k in sol.member_twists)
    stored += 0.5 * sol.actuator_forces["leg2_p"] ** 2 / 3.0e7
    stored += 0.5 * sol.joint_twists["leg4_u2"] @ sol.joint_wrenches["leg4_u2"]
    assert stored == pytest.approx(sol.energy, rel=1e-9)
