"""Compliance models of the paper's future work: ball-screw drives, joints on bearings, polygonal
sections. Each formula against an independent computation: a 1-D spring network, the energy of
point springs under finite rigid motions, a condensed two-body spring system, exact polygon
integrals, the closed forms of circle, tube and rectangle, and the engine's own rectangle member.
Whole machines are in test_compliance_machines.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pmstiff.core.elasticity.actuators import (
    approximate_root_diameter,
    axial_from_rotary,
    ball_screw_stiffness,
    nut_stiffness_at_preload,
    rotary_stiffness,
)
from pmstiff.core.elasticity.bearings import (
    BearingPair,
    linear_guide_stiffness,
    revolute_joint_stiffness,
    universal_joint_stiffness,
)
from pmstiff.errors import InputError
from tests.support import require_module


# -- ball-screw drive against a 1-D spring network ---------------------------------------------
def _network_stiffness(n_nodes: int, springs, load_node: int) -> float:
    """Stiffness seen at ``load_node`` of 1-D springs (i, j, k); node -1 is the ground."""
    K = np.zeros((n_nodes, n_nodes))
    for i, j, k in springs:
        for a, b in ((i, j), (j, i)):
            if a >= 0:
                K[a, a] += k
                if b >= 0:
                    K[a, b] -= k
    f = np.zeros(n_nodes)
    f[load_node] = 1.0
    return 1.0 / np.linalg.solve(K, f)[load_node]


def _shaft_springs(EA, L, first, n):
    """A bar of length L as n elements between nodes first … first + n."""
    return [(first + e, first + e + 1, EA / (L / n)) for e in range(n)]


def test_ball_screw_fixed_free_is_the_spring_chain():
    d, db, L = 0.032, 0.00635, 0.45
    k_nut, k_b, k_h = 7.0e8, 7.5e8, 2.0e9
    got = ball_screw_stiffness(diameter=d, ball_diameter=db, length=L, nut=k_nut, bearing=k_b,
                               housing=k_h)
    EA = 206e9 * math.pi * (d - db) ** 2 / 4
    # nodes: 0 … 8 shaft (0 at the bearing), 9 the nut's outer side, 10 the carriage
    springs = [(-1, 0, k_b)] + _shaft_springs(EA, L, 0, 8) + [(8, 9, k_nut), (9, 10, k_h)]
    assert got.axial == pytest.approx(_network_stiffness(11, springs, 10), rel=1e-12)
    assert got.shaft == pytest.approx(EA / L, rel=1e-14)
    assert got.root_diameter == pytest.approx(d - db)


@pytest.mark.parametrize("x", [0.1, 0.3, 0.45])
def test_ball_screw_fixed_fixed_is_two_paths_in_parallel(x):
    d, L, k_nut, k_b1, k_b2 = 0.025, 0.6, 5.0e8, 4.0e8, 6.0e8
    got = ball_screw_stiffness(diameter=d, root_diameter=0.0215, length=L, nut=k_nut, bearing=k_b1,
                               bearing_far=k_b2, mounting="fixed-fixed", position=x)
    EA = 206e9 * math.pi * 0.0215**2 / 4
    n1, n2 = 6, 9                                    # elements either side of the nut node n1
    springs = ([(-1, 0, k_b1)] + _shaft_springs(EA, x, 0, n1) + _shaft_springs(EA, L - x, n1, n2)
               + [(n1 + n2, -1, k_b2), (n1, n1 + n2 + 1, k_nut)])
    assert got.axial == pytest.approx(_network_stiffness(n1 + n2 + 2, springs, n1 + n2 + 1), rel=1e-12)
    assert got.shaft == pytest.approx(EA * L / (x * (L - x)), rel=1e-14)


def test_ball_screw_fixed_fixed_least_stiff_at_mid_span_4EA_over_L():
    L = 0.8
    x = np.linspace(0.05, 0.75, 141)
    got = ball_screw_stiffness(diameter=0.04, ball_diameter=0.00635, length=L, nut=math.inf,
                               bearing=math.inf, mounting="fixed-fixed", position=x)
    EA = 206e9 * math.pi * (0.04 - 0.00635) ** 2 / 4
    assert got.axial.shape == (141,)
    assert x[np.argmin(got.axial)] == pytest.approx(L / 2)
    assert got.axial.min() == pytest.approx(4 * EA / L, rel=1e-12)
    mid = ball_screw_stiffness(diameter=0.04, ball_diameter=0.00635, length=L, nut=math.inf,
                               bearing=math.inf, mounting="fixed-fixed")
    assert float(mid.axial) == pytest.approx(4 * EA / L, rel=1e-14)


def test_ball_screw_batch_over_nut_positions_matches_scalar_calls():
    L = np.array([0.2, 0.35, 0.5])
    batch = ball_screw_stiffness(diameter=0.032, ball_diameter=0.00635, length=L, nut=7e8, bearing=7.5e8)
    for k, Lk in enumerate(L):
        one = ball_screw_stiffness(diameter=0.032, ball_diameter=0.00635, length=Lk, nut=7e8, bearing=7.5e8)
        assert batch.axial[k] == pytest.approx(float(one.axial), rel=1e-15)
    assert np.all(np.diff(batch.axial) < 0)          # a longer free length is softer


def test_rotary_conversion_by_work_of_a_screw_turn():
    # A turn θ moves the nut lead·θ/2π: equal stored energy ½k·x² = ½k_θ·θ².
    k, lead, theta = 1.6e8, 0.010, 1e-3
    x = lead * theta / (2 * math.pi)
    assert float(rotary_stiffness(k, lead)) == pytest.approx(k * x**2 / theta**2, rel=1e-14)
    assert float(axial_from_rotary(rotary_stiffness(k, lead), lead)) == pytest.approx(k, rel=1e-14)
    # The motor side in series, computed in the rotary domain: compliances add at the screw.
    base = ball_screw_stiffness(diameter=0.032, ball_diameter=0.00635, length=0.4, nut=7e8,
                                bearing=7.5e8, lead=lead)
    k_motor = 2.0e3                                               # N·m/rad
    with_motor = ball_screw_stiffness(diameter=0.032, ball_diameter=0.00635, length=0.4, nut=7e8,
                                      bearing=7.5e8, lead=lead, motor_rotary=k_motor)
    expected = 1 / (1 / float(base.rotary) + 1 / k_motor)
    assert float(with_motor.rotary) == pytest.approx(expected, rel=1e-12)


def test_nut_preload_scaling_is_hertzian():
    # Ball contact δ = c·F^(2/3): stiffness dF/dδ at two preloads by finite differences.
    c = 1e-7
    delta = lambda F: c * F ** (2 / 3)
    stiff = lambda F: 2e-3 * F / (delta(F * 1.001) - delta(F * 0.999))
    Ca, k_table = 50e3, 8e8
    got = nut_stiffness_at_preload(k_table, preload=0.05 * Ca, dynamic_load_rating=Ca)
    assert got / k_table == pytest.approx(stiff(0.05 * Ca) / stiff(0.10 * Ca), rel=1e-6)


@pytest.mark.parametrize("kwargs, words", [
    (dict(mounting="fixed-both"), "mounting"),
    (dict(mounting="fixed-fixed", position=0.7), "position"),
    (dict(ball_diameter=None), "root_diameter"),
    (dict(nut=-1.0), "nut"),
    (dict(length=[0.3, float("nan")]), "length"),
    (dict(motor_rotary=1e3), "lead"),
    (dict(position=0.2), "fixed-fixed"),
])
def test_ball_screw_bad_input_names_the_value(kwargs, words):
    args = dict(diameter=0.032, ball_diameter=0.00635, length=0.6, nut=7e8, bearing=7.5e8)
    args.update(kwargs)
    with pytest.raises(InputError, match=words):
        ball_screw_stiffness(**args)


def test_root_diameter_needs_a_smaller_ball():
    assert approximate_root_diameter(0.032, 0.00635) == pytest.approx(0.02565)
    with pytest.raises(InputError, match="ball_diameter"):
        approximate_root_diameter(0.01, 0.02)


# -- joints on bearings against point springs moved by finite rigid motions ---------------------
def _energy_hessian(points, springs, h=1e-6):
    """Hessian of Σ ½ uᵀ·k·u, u the displacement of each point under a finite rigid motion
    (translation v, rotation exp([ω]×)), by central differences: an independent route."""
    points = np.asarray(points, float)

    def energy(x):
        R = Rotation.from_rotvec(x[3:]).as_matrix()
        u = x[:3] + points @ R.T - points
        return 0.5 * sum(ui @ k @ ui for ui, k in zip(u, springs))

    H = np.zeros((6, 6))
    for i in range(6):
        for j in range(6):
            e = np.zeros((4, 6))
            for r, (si, sj) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
                e[r, i] += si * h
                e[r, j] += sj * h
            f = [energy(x) for x in e]
            H[i, j] = (f[0] - f[1] - f[2] + f[3]) / (4 * h * h)
    return H


def _bearing_springs(pair: BearingPair, n):
    n = np.asarray(n, float) / np.linalg.norm(n)
    pts = [c * n for c in pair.positions]
    ka = [pair.k_axial, pair.k_axial] if pair.arrangement == "preloaded" else [pair.k_axial, 0.0]
    ks = [pair.k_radial * (np.eye(3) - np.outer(n, n)) + a * np.outer(n, n) for a in ka]
    return pts, ks


@pytest.mark.parametrize("axis, offset, arrangement", [((0, 0, 1), 0.0, "preloaded"),
                                                       ((1, 2, -0.5), 0.012, "single")])
def test_revolute_joint_is_its_two_bearings(axis, offset, arrangement):
    pair = BearingPair(k_radial=2.0e8, k_axial=6.0e7, spacing=0.04, arrangement=arrangement,
                       offset=offset)
    got = revolute_joint_stiffness(pair, axis)
    pts, ks = _bearing_springs(pair, axis)
    ref = _energy_hessian(pts, ks)
    assert np.allclose(got.K, ref, rtol=1e-5, atol=1e-6 * np.abs(ref).max())
    assert np.allclose(got.K @ got.free, 0.0, atol=1e-9 * np.abs(ref).max())


def test_revolute_joint_closed_form_values():
    pair = BearingPair(k_radial=2.0e8, k_axial=6.0e7, spacing=0.05)
    K = revolute_joint_stiffness(pair, (0, 0, 1)).K
    assert np.allclose(np.diag(K), [4.0e8, 4.0e8, 1.2e8, 2.0e8 * 0.05**2 / 2, 2.0e8 * 0.05**2 / 2, 0.0])
    assert np.count_nonzero(K - np.diag(np.diag(K))) == 0
    assert revolute_joint_stiffness(pair, (0, 0, 1)).yaml_value() == \
        [4.0e8, 4.0e8, 1.2e8, 2.0e8 * 0.05**2 / 2, 2.0e8 * 0.05**2 / 2, math.inf]


def _condensed_u_joint(first, a1, second, a2):
    """Parent → (first's springs) → cross → (second's springs) → child: the child's 6×6,
    the cross's six motions condensed out of the two-body spring system."""
    pts1, k1 = _bearing_springs(first, a1)
    pts2, k2 = _bearing_springs(second, a2)
    A = lambda p: np.hstack([np.eye(3), -np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])])
    K = np.zeros((12, 12))                      # (cross, child) twists at the U centre
    for p, k in zip(pts1, k1):                  # cross against the fixed parent
        K[:6, :6] += A(p).T @ k @ A(p)
    for p, k in zip(pts2, k2):                  # relative motion child − cross
        B = np.hstack([-A(p), A(p)])
        K += B.T @ k @ B
    Kxx, Kxc, Kcc = K[:6, :6], K[:6, 6:], K[6:, 6:]
    return Kcc - Kxc.T @ np.linalg.solve(Kxx, Kxc)


def test_universal_joint_is_its_cross_in_series():
    first = BearingPair(k_radial=1.5e8, k_axial=3.0e7, spacing=0.06, arrangement="single")
    second = BearingPair(k_radial=1.0e8, k_axial=2.0e7, spacing=0.05, arrangement="single", offset=0.002)
    a1, a2 = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])
    got = universal_joint_stiffness(first, second, a1, a2)
    ref = _condensed_u_joint(first, a1, second, a2)
    assert np.allclose(got.K, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
    assert np.allclose(got.K @ got.free, 0.0, atol=1e-6)
    assert np.linalg.eigvalsh(got.matrix()).min() > 0
    # Centred pairs: the couple about n = a1 × a2 is the two tilting stiffnesses k_r·s²/2 in
    # series; the force along a1 is the first pair's axial in series with the second's radial.
    centred = BearingPair(k_radial=1.0e8, k_axial=2.0e7, spacing=0.05, arrangement="single")
    K = universal_joint_stiffness(first, centred, a1, a2).K
    t1, t2 = first.k_radial * first.spacing**2 / 2, centred.k_radial * centred.spacing**2 / 2
    assert K[5, 5] == pytest.approx(1 / (1 / t1 + 1 / t2), rel=1e-9)
    assert K[1, 1] == pytest.approx(1 / (1 / first.k_axial + 1 / (2 * centred.k_radial)), rel=1e-9)


def test_universal_joint_at_a_turned_cross_matches_the_network():
    first = BearingPair(k_radial=1.5e8, k_axial=3.0e7, spacing=0.06)
    second = BearingPair(k_radial=1.5e8, k_axial=3.0e7, spacing=0.06)
    th = 0.4
    a2 = np.array([1.0, 0.0, 0.0])
    a1 = np.array([0.0, math.cos(th), -math.sin(th)])           # the first axis seen from the child
    got = universal_joint_stiffness(first, second, a1, a2)
    ref = _condensed_u_joint(first, a1, second, a2)
    assert np.allclose(got.K, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
    value = got.yaml_value()
    assert np.shape(value) == (6, 6)                             # not frame axes: the matrix form
    with pytest.raises(InputError, match="orthogonal"):
        universal_joint_stiffness(first, second, (1, 0, 0), (1, 1, 0))


def test_linear_guide_is_its_carriages():
    carriages = [[0.0, -0.08, -0.1], [0.0, 0.08, -0.1], [0.0, -0.08, 0.1], [0.0, 0.08, 0.1]]
    k_n, k_l = 5.0e8, 3.5e8
    got = linear_guide_stiffness(carriages, axis=(0, 0, 1), normal=(1, 0, 0), k_normal=k_n, k_lateral=k_l)
    spring = np.diag([k_n, k_l, 0.0])
    ref = _energy_hessian(carriages, [spring] * 4)
    assert np.allclose(got.K, ref, rtol=1e-5, atol=1e-6 * np.abs(ref).max())
    assert got.yaml_value()[2] == math.inf and got.yaml_value()[0] == pytest.approx(4 * k_n)
    with pytest.raises(InputError, match="one line"):
        linear_guide_stiffness([[0, 0, 0], [0, 0, 0.2]], k_normal=k_n)


def test_bearing_pair_rejects_bad_values():
    with pytest.raises(InputError, match="spacing"):
        BearingPair(k_radial=1e8, k_axial=1e8, spacing=0.0)
    with pytest.raises(InputError, match="arrangement"):
        BearingPair(k_radial=1e8, k_axial=1e8, spacing=0.05, arrangement="DB")


# -- polygonal sections against closed forms ------------------------------------------------------
def _circle(r, n):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([r * np.cos(a), r * np.sin(a)])


def _polygon_integrals(p):
    """Exact area and centroidal ∫z², ∫y² of a polygon (Green's theorem)."""
    y, z = p[:, 0], p[:, 1]
    y1, z1 = np.roll(y, -1), np.roll(z, -1)
    cr = y * z1 - y1 * z
    A = cr.sum() / 2
    cy, cz = ((y + y1) * cr).sum() / (6 * A), ((z + z1) * cr).sum() / (6 * A)
    Izz_o = ((z * z + z * z1 + z1 * z1) * cr).sum() / 12          # ∫z² about the origin
    Iyy_o = ((y * y + y * y1 + y1 * y1) * cr).sum() / 12
    return A, Izz_o - A * cz**2, Iyy_o - A * cy**2


@pytest.mark.slow
def test_polygon_circle_against_closed_forms():
    require_module("sectionproperties", "pip install 'pmstiff[sections]'")
    from pmstiff.core.elasticity.polygon_section import polygon_section
    d = 0.05
    pts = _circle(d / 2, 96) + [0.3, -0.1]                        # anywhere: the centroid is the axis
    got = polygon_section(pts, nu=0.0)
    A, Iy, Iz = _polygon_integrals(pts)
    assert (got.A, got.Iy, got.Iz) == pytest.approx((A, Iy, Iz), rel=1e-9)
    assert got.J == pytest.approx(math.pi * d**4 / 32, rel=2.5e-3)  # the 96-gon's I is 1.4e-3 short
    assert got.J == pytest.approx(got.Iy + got.Iz, rel=1e-3)
    assert got.ky == pytest.approx(6 / 7, rel=1e-4) and got.kz == pytest.approx(6 / 7, rel=1e-4)
    assert got.centroid == pytest.approx((0.3, -0.1), abs=1e-9)


def test_polygon_tube_against_closed_forms():
    require_module("sectionproperties", "pip install 'pmstiff[sections]'")
    from pmstiff.core.elasticity.polygon_section import explicit_from_polygon
    d, di = 0.05, 0.03
    outer, inner = _circle(d / 2, 96), _circle(di / 2, 96)
    got = explicit_from_polygon({"shape": "polygon", "points": outer.tolist(), "holes": [inner.tolist()]},
                                nu=0.0)
    Ao, Iyo, _ = _polygon_integrals(outer)
    Ai, Iyi, _ = _polygon_integrals(inner)
    assert got["A"] == pytest.approx(Ao - Ai, rel=1e-9)
    assert got["Iy"] == pytest.approx(Iyo - Iyi, rel=1e-9)
    assert got["J"] == pytest.approx(math.pi * (d**4 - di**4) / 32, rel=3e-3)
    m2 = (di / d) ** 2                                             # Cowper's tube at ν = 0
    assert got["ky"] == pytest.approx(6 * (1 + m2) ** 2 / (7 * (1 + m2) ** 2 + 20 * m2), rel=1e-4)


def test_polygon_rectangle_against_the_series():
    require_module("sectionproperties", "pip install 'pmstiff[sections]'")
    from pmstiff.core.elasticity.polygon_section import polygon_section
    b, h = 0.04, 0.02                                              # b along y, h along z
    got = polygon_section([[0, 0], [b, 0], [b, h], [0, h]], nu=0.0)
    n = np.arange(1, 200, 2)
    J = b * h**3 / 3 * (1 - 192 / math.pi**5 * (h / b) * np.sum(np.tanh(n * math.pi * b / (2 * h)) / n**5))
    assert got.A == pytest.approx(b * h, rel=1e-12)
    assert got.Iy == pytest.approx(b * h**3 / 12, rel=1e-9)
    assert got.Iz == pytest.approx(h * b**3 / 12, rel=1e-9)
    assert got.J == pytest.approx(J, rel=2e-3)
    assert (got.ky, got.kz) == pytest.approx((5 / 6, 5 / 6), rel=1e-4)


def test_polygon_not_principal_names_the_angle_and_the_turn_works():
    require_module("sectionproperties", "pip install 'pmstiff[sections]'")
    from pmstiff.core.elasticity.polygon_section import explicit_from_polygon, polygon_section
    angle = np.array([[0, 0], [0.05, 0], [0.05, 0.005], [0.005, 0.005], [0.005, 0.03], [0, 0.03]])
    got = polygon_section(angle, mesh_size=2e-6)
    with pytest.raises(InputError, match="deg"):
        got.explicit()
    a = got.principal_angle
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    turned = polygon_section(angle @ R.T, mesh_size=2e-6)
    assert abs(turned.Iyz) < 1e-9 * (turned.Iy + turned.Iz)
    assert turned.Iy + turned.Iz == pytest.approx(got.Iy + got.Iz, rel=1e-9)   # polar moment kept
    with pytest.raises(InputError, match="unknown key"):
        explicit_from_polygon({"shape": "polygon", "points": angle.tolist(), "hole": []})
    with pytest.raises(InputError, match="not valid"):
        polygon_section([[0, 0], [1, 1], [1, 0], [0, 1]])          # a bow tie


def test_polygon_member_is_the_rectangle_member():
    # The engine's Timoshenko member with a polygon section against its own solid_rectangle,
    # at ν = 0 where the warping shear coefficient is Cowper's 5/6; b along the section y.
    require_module("sectionproperties", "pip install 'pmstiff[sections]'")
    from pmstiff.core.elasticity.elastic import Material, make_section, member_compliance, section_frame
    from pmstiff.core.elasticity.polygon_section import section_from_polygon
    b, h = 0.04, 0.025
    rect = make_section({"shape": "solid_rectangle", "b": b, "h": h}, "rect")
    poly = section_from_polygon({"shape": "polygon", "points": [[-b / 2, -h / 2], [b / 2, -h / 2],
                                                                [b / 2, h / 2], [-b / 2, h / 2]]}, "poly")
    mat = Material.from_moduli("steel", 210e9, nu=0.0)
    a, tip, point = np.array([[0.0, 0.0, 0.0]]), np.array([[0.1, 0.2, 0.5]]), np.array([[0.3, -0.1, 0.6]])
    R = section_frame(a, tip, np.array([[1.0, 0.0, 0.0]]))
    C_rect = member_compliance(a, tip, point, R, [(None, rect)], mat)
    C_poly = member_compliance(a, tip, point, R, [(None, poly)], mat)
    assert np.allclose(C_poly, C_rect, rtol=2e-3, atol=2e-3 * np.abs(C_rect).max())
    assert poly.shear_coefficients(0.0) == pytest.approx((5 / 6, 5 / 6), rel=1e-4)
    # At ν = 0.3 the warping solution differs from Cowper's, and along z (the short side) more.
    ky, kz = poly.shear_coefficients(0.3)
    assert kz < ky < 10 * 1.3 / (12 + 11 * 0.3)
