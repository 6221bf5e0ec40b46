"""Deflection under the machine's own weight (docs/loads.md) against closed forms: a 6-UPS whose
platform carries a payload off o, then with heavy legs (half the transverse weight to each end, the
axial weight shortening the leg by q·L²/2EA); the actuator forces against the rigid statics."""

from __future__ import annotations

import numpy as np
import pytest

from pmstiff import Mechanism, gallery
from pmstiff.errors import InputError
from tests.support import machines as _machines

G = np.array([0.0, 0.0, -9.81])
M, COM = 40.0, np.array([0.05, -0.03, 0.08])          # payload (kg) and its COM in the platform frame (m)
RHO = 7850.0


def _ups(density: bool):
    urdf, yaml, geo = _machines.ups6()
    yaml += (f"payload: {{mass: {M}, com: {COM.tolist()}, inertia: [0.4, 0.5, 0.6, 0.0, 0.0, 0.0]}}\n")
    if density:
        yaml = yaml.replace("steel: {E: 210000000000.0, nu: 0.3}", f"steel: {{E: 210000000000.0, nu: 0.3, density: {RHO}}}")
        assert f"density: {RHO}" in yaml
    return Mechanism.from_texts(urdf, yaml), geo


def _lines(geo):
    """Unit line wrenches w_i (6, 6) of the legs through the S centres, at o, and the legs' lengths."""
    B, P, o = geo["B"], geo["P"], geo["o"]
    u = (P - B) / np.linalg.norm(P - B, axis=1)[:, None]
    return np.column_stack([np.r_[u[i], np.cross(P[i] - o, u[i])] for i in range(6)]), np.linalg.norm(P - B, axis=1), u


def test_a_payload_off_o_deflects_the_6ups_by_C_M_times_its_weight():
    m, geo = _ups(density=False)
    q = m.home
    D = m.deformation(q, np.zeros(6), gravity=G)
    c = geo["o"] + COM                                               # platform axes are base axes at home
    W = np.r_[M * G, np.cross(c - geo["o"], M * G)]
    ref = np.linalg.solve(m.stiffness(q), W)
    assert np.abs(D - ref).max() < 1e-10 * np.abs(ref).max()
    # and with a wrench at the same time: superposition
    w = np.array([100.0, -50.0, 200.0, 5.0, -3.0, 2.0])
    both = ref + m.deformation(q, w)
    assert np.abs(m.deformation(q, w, gravity=G) - both).max() < 1e-10 * np.abs(both).max()


def test_heavy_legs_pass_half_their_transverse_weight_to_each_end_and_shorten():
    m, geo = _ups(density=True)
    q = m.home
    Wl, L, u = _lines(geo)
    d = geo["d"]
    A = np.pi * d**2 / 4
    E = 210.0e9
    k = E * A / L
    q_line = RHO * A * G                                              # weight per length (N/m)
    T = 0.5 * L[:, None] * (q_line - (u @ q_line)[:, None] * u)       # half the transverse weight, at each S
    delta0 = (u @ q_line) * L**2 / (2 * E * A)                        # free elongation of a leg under its axial weight
    o, P = geo["o"], geo["P"]
    W = np.r_[M * G, np.cross(COM, M * G)]
    W = W + sum(np.r_[T[i], np.cross(P[i] - o, T[i])] for i in range(6)) + Wl @ (k * delta0)
    K = Wl @ np.diag(k) @ Wl.T
    assert np.abs(m.stiffness(q) - K).max() < 1e-9 * np.abs(K).max()
    ref = np.linalg.solve(K, W)
    D = m.deformation(q, np.zeros(6), gravity=G)
    assert np.abs(D - ref).max() < 1e-9 * np.abs(ref).max()
    # the legs' own weight matters here: without density the answer is off
    assert np.abs(_ups(density=False)[0].deformation(q, np.zeros(6), gravity=G) - ref).max() > 1e-3 * np.abs(ref).max()


def test_the_actuators_hold_the_weight_as_the_rigid_statics_says():
    m, geo = _ups(density=False)
    sol = m.solve(m.home, np.zeros(6), gravity=G)
    Wl, _, _ = _lines(geo)
    W = np.r_[M * G, np.cross(COM, M * G)]
    t = np.linalg.solve(Wl, W)                  # Σ t_i·w_i = the weight: t_i the load along leg i (tension > 0)
    assert (t < 0).all()                        # the weight compresses every leg
    assert np.allclose([sol.actuator_forces[f"leg{i}_p"] for i in range(6)], t, rtol=1e-10, atol=1e-9)


def test_small_weights_in_the_nonlinear_equilibrium_meet_the_linear_deflection():
    m, _ = _ups(density=True)
    q = m.home
    D_lin = m.deformation(q, np.zeros(6), gravity=G)
    gamma = 1e-4
    eq = m.equilibrium(q, np.zeros(6), gravity=gamma * G, steps=1)
    assert np.abs(eq.D / gamma - D_lin).max() < 1e-3 * np.abs(D_lin).max()


def test_gravity_is_refused_on_the_screw_view_and_when_malformed():
    m = gallery.build("3-rps")
    with pytest.raises(InputError, match="energy method"):
        m.deformation(m.home, np.zeros(6), method="limbs", gravity=G)
    with pytest.raises(InputError, match="gravity"):
        m.deformation(m.home, np.zeros(6), gravity=[0.0, float("nan"), -9.81])
    # a batch of poses gives a row per pose, each the single-pose answer
    q1 = m.assemble(task={"z": 0.6, "rx": 0.1, "ry": -0.05})
    D = m.deformation(np.stack([m.home, q1]), np.zeros(6), gravity=G)
    assert D.shape == (2, 6)
    assert np.array_equal(D[1], m.deformation(q1, np.zeros(6), gravity=G)) and not np.allclose(D[0], D[1])


def test_tangent_stiffness_is_the_derivative_in_the_gravity_scale():
    """With the payload the only mass, scaling gravity scales a wrench at o: dD/dγ = K_T⁻¹·W_g."""
    m, _ = _ups(density=False)
    q = m.home
    w = np.array([2.0e3, -1.0e3, -4.0e3, 1.0e2, 2.0e2, -1.5e2])       # well below this machine's limit load
    eq = m.equilibrium(q, w, gravity=G, steps=2)
    assert eq.load_factor == 1.0 and not eq.limit
    # the weight's wrench at o in the deformed pose: the payload's COM moved with the platform
    R = m.placement(eq.q, "platform").rotation
    W_g = np.r_[M * G, np.cross(R @ COM, M * G)]
    h = 0.01
    dD = (m.equilibrium(q, w, gravity=(1 + h) * G, steps=2).D - m.equilibrium(q, w, gravity=(1 - h) * G, steps=2).D)
    assert np.abs(dD / (2 * h) - np.linalg.solve(eq.K_T, W_g)).max() < 1e-6 * np.abs(dD / (2 * h)).max()


def test_the_platform_hung_on_another_leg_gives_the_same_weight_and_nonlinear_answers():
    """Another root of the tree (the platform on leg 3, not leg 0): the same machine, the same numbers."""
    def machine(root):
        urdf, yaml, _ = _machines.ups6(root=root)
        yaml = yaml.replace("steel: {E: 210000000000.0, nu: 0.3}", f"steel: {{E: 210000000000.0, nu: 0.3, density: {RHO}}}")
        return Mechanism.from_texts(urdf, yaml + f"payload: {{mass: {M}, com: {COM.tolist()}}}\n")

    a, b = machine(0), machine(3)
    w = np.array([2.0e3, -1.0e3, -4.0e3, 1.0e2, 2.0e2, -1.5e2])
    Da = a.deformation(a.home, w, gravity=G)
    assert np.abs(b.deformation(b.home, w, gravity=G) - Da).max() < 1e-10 * np.abs(Da).max()
    ea = a.equilibrium(a.home, w, gravity=G, steps=2, elements=2, estimate=False)
    eb = b.equilibrium(b.home, w, gravity=G, steps=2, elements=2, estimate=False)
    assert np.abs(eb.D - ea.D).max() < 1e-9 * np.abs(ea.D).max()
    assert np.abs(eb.K_T - ea.K_T).max() < 1e-9 * np.abs(ea.K_T).max()


def test_gravity_on_a_machine_without_mass_warns_once_per_call():
    """No inertial, no density, no payload: the weight is zero, which the user would not have asked for."""
    import warnings

    from pmstiff.errors import PmStiffWarning
    urdf, yaml, _ = _machines.ups6()
    m = Mechanism.from_texts(urdf, yaml)
    w = np.array([0.0, 0.0, -1000.0, 0.0, 0.0, 0.0])
    calls = {"deformation": lambda: m.deformation(np.stack([m.home, m.home]), w, gravity=G),
             "solve": lambda: m.solve(m.home, w, gravity=G),
             "equilibrium": lambda: m.equilibrium(m.home, w, gravity=G, steps=1)}
    for name, call in calls.items():
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            call()
        texts = [str(c.message) for c in caught if issubclass(c.category, PmStiffWarning)]
        assert len(texts) == 1 and "no moving mass" in texts[0], name
        assert caught[0].filename == __file__, name                    # points at the caller
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmStiffWarning)
        assert np.allclose(m.deformation(m.home, w, gravity=G), m.deformation(m.home, w), rtol=1e-9, atol=1e-15)
    with warnings.catch_warnings():                                     # a payload is mass: no warning
        warnings.simplefilter("error", PmStiffWarning)
        _ups(density=False)[0].deformation(m.home, w, gravity=G)
        m.deformation(m.home, w)                                        # and no gravity, no warning


def test_solve_with_weight_is_one_batched_record_as_without():
    """A batch of poses under weight gives one Solution whose fields gain the leading N, each row the
    single pose's own (it was a list of records)."""
    m = gallery.build("3-rps")
    qs = np.stack([m.home, m.assemble(task={"z": 0.62, "rx": 0.05, "ry": -0.02})])
    w = np.array([[0.0, 0.0, -1000.0, 0.0, 0.0, 0.0], [100.0, 0.0, -500.0, 0.0, 20.0, 0.0]])
    sol = m.solve(qs, w, gravity=G)
    assert sol.D.shape == (2, 6) and sol.energy.shape == (2,)
    for i in range(2):
        one = m.solve(qs[i], w[i], gravity=G)
        np.testing.assert_allclose(sol.D[i], one.D, rtol=0, atol=1e-15)
        np.testing.assert_allclose(sol.dq[i], one.dq, rtol=0, atol=1e-15)
        assert sol.energy[i] == pytest.approx(one.energy, rel=1e-14)
        for a in m.actuators:
            assert sol.actuator_forces[a][i] == pytest.approx(one.actuator_forces[a], rel=1e-14)
        for name in one.member_wrenches:
            np.testing.assert_allclose(sol.member_wrenches[name][i], one.member_wrenches[name], rtol=0, atol=1e-9)
