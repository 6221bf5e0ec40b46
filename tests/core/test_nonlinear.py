"""Nonlinear equilibrium, tangent stiffness and limit loads (docs/loads.md) against independent models:
a rigid platform on six springs, two rigid links on rotational springs, central differences."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.optimize import minimize_scalar, root
from scipy.spatial.transform import Rotation

from pmstiff import Mechanism, gallery
from pmstiff.errors import ConvergenceError, InputError, PmStiffWarning, SingularPoseError
from tests.support import machines as _machines

W = np.array([3000.0, -2000.0, -10000.0, 200.0, 300.0, -100.0])


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.fixture(scope="module")
def machines():
    return {n: gallery.build(n) for n in gallery.names()}


@pytest.mark.parametrize("name", gallery.names())
def test_tangent_stiffness_is_the_derivative_of_the_equilibrium(machines, name):
    """K_T⁻¹ against central differences of the nonlinear load–displacement map, and K_T(0) = K_M
    (one discretisation throughout: the derivative holds for each)."""
    m = machines[name]
    q = m.home
    one = {"elements": 1, "estimate": False}
    K_T = m.tangent_stiffness(q, W, **one)
    C_fd = np.zeros((6, 6))
    for i in range(6):
        e = np.zeros(6)
        e[i] = 10.0 if i < 3 else 1.0
        C_fd[:, i] = (m.equilibrium(q, W + e, steps=1, **one).D - m.equilibrium(q, W - e, steps=1, **one).D) / (2 * e[i])
    assert _rel(np.linalg.inv(K_T), C_fd) < 1e-6
    K_M = m.stiffness(q, method="energy")
    # the default refines, and at a vanishing load every discretisation is the linear K_M
    assert _rel(m.tangent_stiffness(q, 1e-9 * W), K_M) < 1e-9
    # the load changes the stiffness: K_C is not round-off
    assert _rel(K_T, K_M) > 1e-5


def test_gravity_enters_the_tangent_and_the_displacement(machines):
    m = machines["3-rps"]
    q, g, w = m.home, np.array([0.0, 0.0, -9.81]), W / 100
    eq = m.equilibrium(q, w, gravity=g)
    eq0 = m.equilibrium(q, w)
    assert np.abs(eq.D - eq0.D).max() > 1e-3 * np.abs(eq0.D).max()
    C_fd = np.zeros((6, 6))
    for i in range(6):
        e = np.zeros(6)
        e[i] = 0.1 if i < 3 else 0.01
        C_fd[:, i] = (m.equilibrium(q, w + e, gravity=g, steps=1).D
                      - m.equilibrium(q, w - e, gravity=g, steps=1).D) / (2 * e[i])
    assert _rel(np.linalg.inv(eq.K_T), C_fd) < 1e-6


# -- a 6-UPS whose only compliances are its actuators: a rigid platform on six springs -----------

def _spring_ups(k: float, **kw):
    urdf, yaml, geo = _machines.ups6(elastic=False, **kw)
    yaml += "elastic:\n  actuators: {" + ", ".join(f"leg{i}_p: {k!r}" for i in range(6)) + "}\n"
    m = Mechanism.from_texts(urdf, yaml)
    return m, geo


def _platform_residual(x, geo, k, f, mom):
    """Force and moment balance of a rigid platform on six springs of rest length L0 (independent model)."""
    B, P, o = geo["B"], geo["P"], geo["o"]
    L0 = np.linalg.norm(P - B, axis=1)
    p, R = o + x[:3], Rotation.from_rotvec(x[3:]).as_matrix()
    S = p + (P - o) @ R.T
    d = S - B
    L = np.linalg.norm(d, axis=1)
    F = -(k * (L - L0))[:, None] * d / L[:, None]                # on the platform at S
    return np.concatenate([F.sum(0) + f, np.cross(S - p, F).sum(0) + mom])


def _platform_pose(geo, k, w, steps: int = 10):
    x = np.zeros(6)
    for t in np.linspace(0, 1, steps + 1)[1:]:
        x = root(_platform_residual, x, args=(geo, k, t * w[:3], t * w[3:]), method="lm",
                 options={"xtol": 1e-15, "ftol": 1e-15}).x
    assert np.abs(_platform_residual(x, geo, k, w[:3], w[3:])).max() < 1e-9 * np.abs(w).max()
    return x


def test_a_6ups_on_springs_matches_a_rigid_platform_on_six_springs():
    k = 2.0e6
    m, geo = _spring_ups(k)
    w = np.array([2.0e4, -1.5e4, -6.0e4, 3.0e3, -2.0e3, 4.0e3])
    eq = m.equilibrium(m.home, w, steps=4)
    x = _platform_pose(geo, k, w)
    assert eq.load_factor == 1.0 and not eq.limit
    assert np.abs(eq.D - x).max() < 1e-9 * np.abs(x).max()
    D_lin = m.deformation(m.home, w, method="energy")
    assert np.abs(D_lin - x).max() > 1e-3 * np.abs(x).max()      # the load is well past linear


def _independent_limit(geo, k, drops) -> float:
    """The vertical load at which the rigid-platform model first loses stability, by displacement control.

    For each drop δ of the platform centre the other five coordinates solve the balance with no
    horizontal force and no moment; P(δ) is the vertical force that holds it, and the stability of
    the load-controlled problem is the smallest eigenvalue of the potential's Hessian (6, 6).
    """
    def res5(y, dz, f):
        x = np.r_[y[:2], -dz, y[2:]]
        r = _platform_residual(x, geo, k, np.array([0.0, 0.0, -f]), np.zeros(3))
        return np.r_[r[:2], r[3:]]

    def hessian(x, f):
        H = np.zeros((6, 6))
        for i in range(6):
            e = np.zeros(6)
            e[i] = 1e-7
            H[:, i] = (_platform_residual(x - e, geo, k, np.array([0.0, 0.0, -f]), np.zeros(3))
                       - _platform_residual(x + e, geo, k, np.array([0.0, 0.0, -f]), np.zeros(3))) / 2e-7
        return (H + H.T) / 2

    y, out = np.zeros(5), []
    for dz in drops:
        y = root(res5, y, args=(dz, 0.0), method="lm", options={"xtol": 1e-15, "ftol": 1e-15}).x
        x = np.r_[y[:2], -dz, y[2:]]
        f = _platform_residual(x, geo, k, np.zeros(3), np.zeros(3))[2]           # the springs push up: the load held
        out.append((f, np.linalg.eigvalsh(hessian(x, f))[0]))
    f, eig = np.array(out).T
    i = int(np.flatnonzero(eig <= 0)[0])
    t = eig[i - 1] / (eig[i - 1] - eig[i])                                        # where the eigenvalue crosses 0
    return float(f[i - 1] + t * (f[i] - f[i - 1]))


def test_the_limit_load_of_a_shallow_6ups_dome_matches_the_spring_model():
    k, h = 1.0e6, 0.1
    m, geo = _spring_ups(k, rb=0.5, rp=0.45, h=h)
    P_cr = _independent_limit(geo, k, np.linspace(0, h, 301)[1:])
    load = np.array([0.0, 0.0, -2 * P_cr, 0.0, 0.0, 0.0])
    eq = m.equilibrium(m.home, load, steps=20)
    assert eq.limit and "limit point at load factor" in eq.message
    assert abs(2 * eq.load_factor - 1.0) < 5e-3
    with pytest.raises(SingularPoseError, match="limit point"):
        m.tangent_stiffness(m.home, load)


# -- two rigid links on rotational springs under an axial tip load: P_cr = (3 − √5)/2 · k/l -----

def _two_links(k: float, l: float, bearing: float = 1e8) -> Mechanism:
    stiff = ", ".join([repr(bearing)] * 6)
    j = _machines._joint
    urdf = ('<?xml version="1.0"?>\n<robot name="two_links">\n' + _machines._link("base")
            + j("r1", "revolute", "base", "link1", axis=(0, 1, 0)) + _machines._link("link1")
            + j("r2", "revolute", "link1", "link2", xyz=(0, 0, l), axis=(0, 1, 0)) + _machines._link("link2")
            + j("tip_joint", "fixed", "link2", "tip", xyz=(0, 0, l)) + _machines._link("tip") + "</robot>\n")
    yaml = ("name: two links\nclosed_loop: []\nname_mot: [r1, r2]\nplatform: tip\n"
            f"elastic:\n  actuators: {{r1: {k!r}, r2: {k!r}}}\n"
            f"  joints:\n    r1: {{stiffness: [{stiff}]}}\n    r2: {{stiffness: [{stiff}]}}\n")
    return Mechanism.from_texts(urdf, yaml)


def test_two_links_on_rotational_springs_buckle_at_the_closed_form_load():
    k, l = 500.0, 0.4
    m = _two_links(k, l)
    P_cr = (3 - np.sqrt(5)) / 2 * k / l
    eq = m.equilibrium(np.zeros(2), [0.0, 0.0, -1.5 * P_cr, 0.0, 0.0, 0.0], steps=10)
    assert eq.limit
    assert abs(eq.load_factor * 1.5 - 1.0) < 1e-4
    # below the critical load the straight chain stands; its lateral tip compliance under the axial
    # load is J·K(P)⁻¹·Jᵀ with K(P) = [[2k − Pl, −k], [−k, k − Pl]] on the links' absolute angles and
    # J = (l, l) (tip x per link angle)
    P = 0.5 * P_cr
    C = np.linalg.inv(m.tangent_stiffness(np.zeros(2), [0.0, 0.0, -P, 0.0, 0.0, 0.0]))
    J = np.array([l, l])
    C_x = J @ np.linalg.solve(np.array([[2 * k - P * l, -k], [-k, k - P * l]]), J)
    assert abs(C[0, 0] / C_x - 1) < 1e-4                       # the stiff bearings add 1.6e-5
    assert C[0, 0] > 1.5 * (J @ np.linalg.solve(np.array([[2 * k, -k], [-k, k]]), J))   # the load softens it


def test_bad_input_is_named():
    m = gallery.build("3-rps")
    with pytest.raises(InputError, match="gravity"):
        m.equilibrium(m.home, W, gravity=(0, -9.81))
    with pytest.raises(InputError, match="steps"):
        m.equilibrium(m.home, W, steps=0)
    with pytest.raises(InputError, match=r"steps = 1000000: expected .* from 1 to 1000"):
        m.equilibrium(m.home, W, steps=10**6)              # ran for some 25 minutes
    with pytest.raises(InputError, match="wrench"):
        m.equilibrium(m.home, [1.0, 2.0])
    q = m.home.copy()
    q[m.model.joints[1].idx_q] += 0.1
    with pytest.raises(InputError, match="assembled"):
        m.equilibrium(q, W)


def test_a_load_past_every_equilibrium_is_a_convergence_error_or_a_limit():
    m = gallery.build("3-rps")
    try:
        eq = m.equilibrium(m.home, 1e4 * W, steps=2)
    except ConvergenceError as exc:
        assert "load factor" in str(exc)
    else:
        assert eq.limit and eq.load_factor < 1.0


def test_the_example_of_docs_loads_runs_and_its_numbers_hold():
    import re
    from pathlib import Path
    text = (Path(__file__).resolve().parents[2] / "docs" / "loads.md").read_text()
    scope: dict = {}
    with warnings.catch_warnings():                     # the example follows its own advice: no warning
        warnings.simplefilter("error", PmStiffWarning)
        exec(re.findall(r"```python\n(.*?)```", text, re.S)[0], scope)
    m, q, w, eq = scope["m"], scope["q"], scope["w"], scope["eq"]
    assert eq.load_factor == 1.0 and not eq.limit
    # 20× the load is still close to linear on this machine, within the size of K_C
    D_lin = m.deformation(q, 20 * w)
    assert 0 < np.abs(eq.D - D_lin).max() < 0.05 * np.abs(D_lin).max()
    weight = m.deformation(q, np.zeros(6), gravity=(0, 0, -9.81))
    assert np.abs(weight).max() > 0                                      # superposition of load and weight
    assert np.abs(scope["D"] - m.deformation(q, w) - weight).max() < 1e-10 * np.abs(scope["D"]).max()


# -- a shallow two-bar (von Mises) truss: P(δ) = 2k(L₀ − L)(h − δ)/L, its snap-through load ---------

def _von_mises(a: float, h: float, k: float, k_bearing: float) -> Mechanism:
    """Two bars (compliant prismatic actuators k) pinned at (∓a, 0, 0), meeting at the apex (0, 0, h).

    The base pins get a stiff 6-axis bearing so that the truss is elastic out of its plane too.
    """
    L0, th = float(np.hypot(a, h)), float(np.arctan2(h, a))
    j, link = _machines._joint, _machines._link
    urdf = '<?xml version="1.0"?>\n<robot name="von_mises">\n' + link("base")
    for i, (x, ang) in enumerate(((-a, th), (a, np.pi - th))):
        R = Rotation.from_euler("y", -ang).as_matrix()           # x along the bar, in the x–z plane
        urdf += j(f"bar{i}_r", "revolute", "base", f"bar{i}_root", (x, 0, 0), R, (0, 1, 0)) + link(f"bar{i}_root")
        urdf += j(f"bar{i}_p", "prismatic", f"bar{i}_root", f"bar{i}_tip", axis=(1, 0, 0)) + link(f"bar{i}_tip")
    urdf += j("platform_joint", "fixed", "bar0_tip", "platform",
              R=Rotation.from_euler("y", th).as_matrix()) + link("platform") + "</robot>\n"
    stiff = ", ".join([repr(k_bearing)] * 6)
    yaml = ("name: von Mises truss\nclosed_loop: [[bar1_tip, platform]]\ntype: [3d]\nname_mot: [bar0_p, bar1_p]\n"
            f"platform: platform\nhome: {{bar0_p: {L0!r}, bar1_p: {L0!r}}}\n"
            f"elastic:\n  actuators: {{bar0_p: {k!r}, bar1_p: {k!r}}}\n"
            f"  joints:\n    bar0_r: {{stiffness: [{stiff}]}}\n    bar1_r: {{stiffness: [{stiff}]}}\n")
    return Mechanism.from_texts(urdf, yaml)


def test_a_von_mises_truss_follows_its_closed_form_to_snap_through():
    a, h, k, kb = 1.0, 0.1, 1.0e5, 1.0e9
    m = _von_mises(a, h, k, kb)
    k_bar = 1 / (1 / k + 1 / kb)                    # the bearing along the bar is in series with it
    L0 = np.hypot(a, h)

    def P(d):
        L = np.hypot(a, h - d)
        return 2 * k_bar * (L0 - L) * (h - d) / L

    d_snap = minimize_scalar(lambda d: -P(d), bounds=(0, h), method="bounded", options={"xatol": 1e-12}).x
    P_snap = P(d_snap)
    for share in (0.3, 0.8):
        eq = m.equilibrium(m.home, [0.0, 0.0, -share * P_snap, 0.0, 0.0, 0.0], steps=4)
        assert abs(P(-eq.D[2]) / (share * P_snap) - 1) < 1e-9 and np.abs(eq.D[[0, 1]]).max() < 1e-12
    eq = m.equilibrium(m.home, [0.0, 0.0, -1.5 * P_snap, 0.0, 0.0, 0.0], steps=15)
    assert eq.limit and abs(1.5 * eq.load_factor - 1) < 1e-4
    assert abs(-eq.D[2] / d_snap - 1) < 0.02                    # δ at the fold, where P is flat
