"""The generic OpenSees frame model (pmstiff.fea.linear) on closed forms and against the models
of the description (the 2UPR–2PRU's paper closed forms; the generic engine on the gallery)."""

import numpy as np
import pytest

from pmstiff.errors import DesignError
from tests.support import require_module

pytestmark = pytest.mark.fe

HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"
E, G = 210.0e9, 80.0e9


def ops():
    return require_module("openseespy.opensees", HINT)


def urdf(body: str) -> str:
    return f'<robot name="t"><link name="base"/>{body}</robot>'


def link(name, xyz=None, parent="base"):
    """A link hung from ``parent`` by a fixed joint at ``xyz`` (a frame of the parent's body)."""
    if xyz is None:
        return f'<link name="{name}"/>'
    return (f'<link name="{name}"/><joint name="{name}_j" type="fixed"><parent link="{parent}"/>'
            f'<child link="{name}"/><origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}"/></joint>')


def joint(name, kind, parent, child, xyz=(0, 0, 0), axis=(0, 0, 1), rpy=(0, 0, 0)):
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}" rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/>'
            f'<axis xyz="{axis[0]} {axis[1]} {axis[2]}"/>'
            f'<limit lower="-3" upper="3" effort="0" velocity="0"/></joint>')


def model(text):
    import pinocchio as pin
    return pin.buildModelFromXML(text)


def rect_segment(length=None, b=0.03, h=0.05, E=E, G=G, k=5 / 6):
    from pmstiff.fea.spec import Segment
    A = b * h
    return Segment(length, E, G, A, b * h**3 / 12, h * b**3 / 12, 0.3 * b**3 * h, k * A, k * A)


def beam_compliance(L, seg):
    """Tip compliance (6, 6) of a uniform cantilever along local x, local axes (x, y, z)."""
    return stepped_compliance(L, [(L, seg)])


def solve(spec, q, w, **kw):
    import pinocchio as pin

    from pmstiff.fea.linear import deformation_spec
    return deformation_spec(spec, pin.neutral(spec.model) if q is None else q, w, **kw)


def cantilever_spec(segments, section_y=None, actuator=None, bearing=None, kind="prismatic"):
    """Base → locked actuator (joint 'act' at the origin) → body with frame 'tip' at (L, 0, 0)
    rotated about z by 30°; the member runs from the base frame 'root' to 'tip'."""
    from pmstiff.fea.spec import FrameSpec, MemberSpec
    L = 0.8
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    text = urdf(link("root", (0, 0, 0)) + joint("act", kind, "base", "arm", axis=(0, 0, 1),
                                                rpy=(0.3, 0.2, 0.1)) + link("arm")
                + '<link name="tip"/><joint name="tip_j" type="fixed"><parent link="arm"/>'
                '<child link="tip"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>')
    m = model(text)
    import pinocchio as pin
    # place 'tip' at (L c, L s, 0) in base axes whatever the actuator frame
    d = m.createData()
    pin.framesForwardKinematics(m, d, np.zeros(m.nq))
    oMa = d.oMi[m.getJointId("act")]
    fid = m.getFrameId("tip")
    m.frames[fid].placement = oMa.inverse() * pin.SE3(np.eye(3), np.array([L * c, L * s, 0.0]))
    spec = FrameSpec(m, "tip", (), ("act",), (MemberSpec("arm", "root", "tip", tuple(segments),
                                                         section_y=section_y),),
                     actuator_stiffness=actuator or {}, joint_stiffness=bearing or {})
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    return spec, L, R, oMa


def local_compliance_to_world(Cl, R):
    T = np.zeros((6, 6))
    T[:3, :3] = T[3:, 3:] = R
    return T @ Cl @ T.T


def test_cantilever_rectangle_section_axes():
    ops()
    seg = rect_segment()
    for section_y, _y_world in ((None, None), ((0.0, 0.0, 1.0), "z")):
        spec, L, R, _ = cantilever_spec([seg], section_y=section_y)
        # default: the 'root' frame's x axis (base x) projected normal to the member
        if section_y is None:
            Rs = R                              # section y = in-plane normal, z = base z
        else:
            Rs = R @ np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0.0]])   # section y = base z
        C = local_compliance_to_world(beam_compliance(L, seg), Rs)
        for k in range(6):
            w = np.eye(6)[k] * (1e3 if k < 3 else 1e2)
            D = solve(spec, None, w)
            np.testing.assert_allclose(D, C @ w, rtol=1e-9, atol=1e-9 * np.abs(C @ w).max())


def stepped_compliance(L, parts):
    """Closed form: tip compliance (local axes, diagonal entries and the y/θz, z/θy couplings)
    of a cantilever of uniform parts [(length, seg), ...] from the root."""
    C = np.zeros((6, 6))
    s0 = 0.0
    for length, seg in parts:
        a, b = L - s0 - length, L - s0          # distances of the part's ends from the tip
        C[0, 0] += length / (E * seg.A)
        C[3, 3] += length / (G * seg.J)
        C[1, 1] += (b**3 - a**3) / (3 * E * seg.Iz) + length / (G * seg.Ay)
        C[2, 2] += (b**3 - a**3) / (3 * E * seg.Iy) + length / (G * seg.Az)
        C[5, 5] += length / (E * seg.Iz)
        C[4, 4] += length / (E * seg.Iy)
        C[1, 5] += (b**2 - a**2) / (2 * E * seg.Iz)
        C[2, 4] -= (b**2 - a**2) / (2 * E * seg.Iy)
        s0 += length
    return np.triu(C) + np.triu(C, 1).T


def test_stepped_cantilever_closed_form():
    ops()
    parts = [(0.3, rect_segment(0.3, b=0.05, h=0.06)), (0.2, rect_segment(0.2, b=0.04, h=0.05)),
             (None, rect_segment(None, b=0.02, h=0.03))]
    spec, L, R, _ = cantilever_spec([p[1] for p in parts])
    C = stepped_compliance(L, [(0.3, parts[0][1]), (0.2, parts[1][1]), (0.3, parts[2][1])])
    T = np.zeros((6, 6))
    T[:3, :3] = T[3:, 3:] = R
    Cw = T @ C @ T.T
    for k in range(6):
        w = np.eye(6)[k] * 10.0
        np.testing.assert_allclose(solve(spec, None, w, elements=3), Cw @ w, rtol=1e-9,
                                   atol=1e-9 * np.abs(Cw @ w).max())


def test_compliant_actuator_and_bearing_springs():
    ops()
    seg = rect_segment()
    # revolute actuator about its local z (base axis tilted by rpy) with a spring k_a
    k_a = 2.0e4
    spec, L, R, oMa = cantilever_spec([seg], actuator={"act": k_a}, kind="revolute")
    a = oMa.rotation[:, 2]
    C_beam = local_compliance_to_world(beam_compliance(L, seg), R)
    r = np.array([L * np.cos(np.pi / 6), L * np.sin(np.pi / 6), 0.0])   # tip − joint origin
    X = np.eye(6)                           # twist at the joint origin → at the tip
    X[:3, 3:] = -np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    X[3:, 3:] = np.eye(3)
    s = X @ np.concatenate([np.zeros(3), a])
    C = C_beam + np.outer(s, s) / k_a
    for k in range(6):
        w = np.eye(6)[k] * 100.0
        np.testing.assert_allclose(solve(spec, None, w), C @ w, rtol=2e-5,
                                   atol=2e-5 * np.abs(C @ w).max())
    # bearing stiffness on the locked prismatic actuator: 6 axis values in the joint frame
    kb = np.array([1e8, 2e8, 3e8, 1e5, 2e5, np.inf])
    spec, L, R, oMa = cantilever_spec([seg], bearing={"act": np.diag(kb)})
    T = np.zeros((6, 6))
    T[:3, :3] = T[3:, 3:] = oMa.rotation
    Cb = T @ np.diag(np.where(np.isfinite(kb), 1 / kb, 0.0)) @ T.T
    C = C_beam + X @ Cb @ X.T
    for k in range(6):
        w = np.eye(6)[k] * 100.0
        np.testing.assert_allclose(solve(spec, None, w), C @ w, rtol=2e-5,
                                   atol=2e-5 * np.abs(C @ w).max())
    # the same bearing as a full 6×6 turned into other axes (decoupled blocks): same result
    U = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))[0]
    Kt = U @ np.diag(kb[:3]) @ U.T
    Kr = U @ np.diag([1e5, 2e5, 3e5]) @ U.T
    K = np.zeros((6, 6))
    K[:3, :3], K[3:, 3:] = Kt, Kr
    spec, *_ = cantilever_spec([seg], bearing={"act": K})
    Cb = T @ np.linalg.inv(K) @ T.T
    C = C_beam + X @ Cb @ X.T
    w = np.array([10.0, -20.0, 30.0, 4.0, -5.0, 6.0])
    np.testing.assert_allclose(solve(spec, None, w), C @ w, rtol=2e-5,
                               atol=2e-5 * np.abs(C @ w).max())
    # bearings off the joint origin: K = Xᵀ·K_c·X, K_c decoupled at c (joint frame)
    c = np.array([0.02, -0.01, 0.05])
    Xc = np.eye(6)
    Xc[:3, 3:] = -np.array([[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]])
    Ko = Xc.T @ K @ Xc
    spec, *_ = cantilever_spec([seg], bearing={"act": Ko})
    C = C_beam + X @ (T @ np.linalg.inv(Ko) @ T.T) @ X.T
    np.testing.assert_allclose(solve(spec, None, w), C @ w, rtol=2e-5,
                               atol=2e-5 * np.abs(C @ w).max())
    from pmstiff.fea.corotational import deformation_path
    D = deformation_path(spec, np.zeros(1), 1e-6 * w, (1.0,))["D"][0] / 1e-6
    np.testing.assert_allclose(D, C @ w, rtol=1e-3, atol=1e-3 * np.abs(C @ w).max())
    K[0, 4] = K[4, 0] = 1e3                                # a pitch: no centre decouples it
    spec, *_ = cantilever_spec([seg], bearing={"act": K})
    with pytest.raises(DesignError, match="couples translations and rotations"):
        solve(spec, None, w)


def tripod_spec(h=0.6, r=0.4, d=0.02, rebuilt=False):
    """Three U–P–S legs from base points at radius r to one apex at height h: leg 1 carries the
    apex body through a spherical joint made of three revolutes; legs 2, 3 close on it in 3d.
    ``rebuilt``: each U one joint rebuilt as UJOINT_XY and the S one joint rebuilt as SPHERICAL
    (docs/format.md 2.2), instead of chains of revolutes."""
    from pmstiff.fea.spec import FrameSpec, MemberSpec, Segment
    body, members, closures = "", [], []
    A = np.pi * d**2 / 4
    I = np.pi * d**4 / 64
    seg = Segment(None, E, G, A, I, I, 2 * I, 0.9 * A, 0.9 * A)
    apex = np.array([0.0, 0.0, h])
    lines = []
    for i in range(3):
        th = 2 * np.pi * i / 3
        b = np.array([r * np.cos(th), r * np.sin(th), 0.0])
        u = (apex - b) / np.linalg.norm(apex - b)
        L = np.linalg.norm(apex - b)
        lines.append((u, L))
        # leg frame: z along the leg
        z = u
        x = np.cross([0, 0, 1.0], z)
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        Rl = np.stack([x, y, z], 1)
        from scipy.spatial.transform import Rotation
        rpy = Rotation.from_matrix(Rl).as_euler("xyz")
        n = f"l{i}"
        if rebuilt:
            body += joint(f"{n}_u", "revolute", "base", f"{n}_low", xyz=b, rpy=rpy)
        else:
            body += (joint(f"{n}_u1", "revolute", "base", f"{n}_y", xyz=b, axis=(1, 0, 0), rpy=rpy)
                     + link(f"{n}_y")
                     + joint(f"{n}_u2", "revolute", f"{n}_y", f"{n}_low", axis=(0, 1, 0)))
        body += (link(f"{n}_low") + link(f"{n}_foot", (0, 0, 0), f"{n}_low")
                 + joint(f"{n}_p", "prismatic", f"{n}_low", f"{n}_up", axis=(0, 0, 1))
                 + link(f"{n}_up") + link(f"{n}_tip", (0, 0, L), f"{n}_up"))
        members.append(MemberSpec(n, f"{n}_foot", f"{n}_tip", (seg,)))
        if i:
            closures.append((f"{n}_tip", "apex", "3d"))
    top = (0, 0, np.linalg.norm(apex - [r, 0, 0]))
    if rebuilt:
        from pmstiff.core.kinematics.model import build_model
        body += joint("s", "revolute", "l0_up", "apex", xyz=top) + link("apex")
        kinds = (("s", "SPHERICAL"),) + tuple((f"l{i}_u", "UJOINT_XY") for i in range(3))
        m = build_model(urdf(body), kinds, "tripod")
    else:
        body += (joint("s1", "revolute", "l0_up", "s_a", xyz=top, axis=(1, 0, 0)) + link("s_a")
                 + joint("s2", "revolute", "s_a", "s_b", axis=(0, 1, 0)) + link("s_b")
                 + joint("s3", "revolute", "s_b", "apex", axis=(0, 0, 1)) + link("apex"))
        m = model(urdf(body))
    spec = FrameSpec(m, "apex", tuple(closures), ("l0_p", "l1_p", "l2_p"), tuple(members))
    K = sum(E * A / L * np.outer(u, u) for u, L in lines)
    return spec, K


def test_tripod_truss_closed_form():
    """Three bars between spherical joints: K = Σ E·A/L·u·uᵀ at the apex (a 3-D truss)."""
    ops()
    for rebuilt in (False, True):
        spec, K = tripod_spec(rebuilt=rebuilt)
        assert spec.model.nq == (13 if rebuilt else 12)      # a quaternion, 3 universal joints
        for f in (np.array([100.0, 0, 0]), np.array([0, 50.0, -80.0])):
            D = solve(spec, None, np.concatenate([f, np.zeros(3)]))
            ref = np.linalg.solve(K, f)
            np.testing.assert_allclose(D[:3], ref, rtol=1e-5, atol=1e-5 * np.abs(ref).max())


def test_penalty_error_is_first_order():
    """The joints' stiff springs: error ≈ c/penalty against the paper's closed forms."""
    ops()
    from pmstiff import Design
    from pmstiff.fea.linear import penalty_study
    from pmstiff.machines.upr_pru.stiffness import deformation as analytic
    d = Design()
    spec, q = upr_pru_spec(d, 0.6, 0.2, 0.1)
    w = np.array([100.0, -50.0, 200.0, 10.0, 20.0, -5.0])
    st = penalty_study(spec, q, w, analytic(d, 0.6, 0.2, 0.1, w), penalties=(1e2, 1e3, 1e4))
    err = np.array([r["error"] for r in st["rows"]])
    np.testing.assert_allclose(err[:-1] / err[1:], 10.0, rtol=0.05)
    assert 0.1 < st["coefficient"] < 100.0
    print(f"penalty error coefficient c = {st['coefficient']:.3g} (error ≈ c/penalty)")


def upr_pru_spec(design, z, beta, gamma):
    from pmstiff.fea.spec import FrameSpec, MemberSpec, Segment
    from pmstiff.machines.upr_pru.model import Manipulator
    m = Manipulator(design)
    cl = m.closures
    As = design.k_shear * design.area
    seg = Segment(None, design.E, design.G, design.area, design.inertia, design.inertia,
                  design.polar_inertia, As, As)
    members = tuple(MemberSpec(n, v["from"], v["to"], (seg,)) for n, v in cl["flexible_links"].items())
    spec = FrameSpec(m.model, cl["platform"],
                     tuple((a, b, t) for (a, b), t in zip(cl["closed_loop"], cl["type"])),
                     tuple(cl["actuated"]), members)
    return spec, m.configuration(z, beta, gamma)


def test_upr_pru_generic_fe_matches_paper_closed_forms():
    ops()
    from pmstiff import Design
    from pmstiff.fea import relative_errors
    from pmstiff.machines.upr_pru.kinematics import random_reachable_poses
    from pmstiff.machines.upr_pru.stiffness import deformation as analytic
    d = Design()
    z, b, g = random_reachable_poses(d, 3, seed=11)
    w = np.random.default_rng(5).uniform(-100, 100, (3, 6))
    worst = 0.0
    for k in range(3):
        spec, q = upr_pru_spec(d, z[k], b[k], g[k])
        D = solve(spec, q, w[k])
        worst = max(worst, *relative_errors(D, analytic(d, z[k], b[k], g[k], w[k]), length=d.l))
    print(f"2UPR–2PRU generic FE vs paper closed forms: {worst:.2e}")
    assert worst < 1e-5


def test_layout_errors():
    ops()
    from pmstiff.fea.spec import FrameSpec, MemberSpec
    spec, *_ = cantilever_spec([rect_segment()])
    bad = FrameSpec(spec.model, "tip", (), ("act",), (MemberSpec("arm", "root", "nowhere",
                                                                spec.members[0].segments),))
    with pytest.raises(DesignError, match="'nowhere'"):
        solve(bad, None, np.ones(6))
    bad = FrameSpec(spec.model, "tip", (), ("act",), (MemberSpec("arm", "tip", "root",
                                                                spec.members[0].segments),))
    with pytest.raises(DesignError, match="not below"):
        solve(bad, None, np.ones(6))
    long = (rect_segment(0.5), rect_segment(0.5))
    bad = FrameSpec(spec.model, "tip", (), ("act",), (MemberSpec("arm", "root", "tip", long),))
    with pytest.raises(DesignError, match="segment lengths"):
        solve(bad, None, np.ones(6))


# -- corotational model ------------------------------------------------------------------------

def test_corotational_cantilever_end_moment_arc():
    """A member under an end moment φ·E·I/L bends into an arc (polygon of n chords)."""
    ops()
    from pmstiff.fea.corotational import deformation_path
    seg = rect_segment()
    spec, L, R, _ = cantilever_spec([seg])
    n, phi = 32, np.pi / 2
    # bending about section z (base z here): moment along base z
    M = phi * E * seg.Iz / L
    out = deformation_path(spec, np.zeros(spec.model.nq), [0, 0, 0, 0, 0, M], (0.5, 1.0),
                           elements=n, max_step=0.05)
    assert out["converged"]
    for lam, D in zip(out["factors"], out["D"]):
        a = lam * phi
        np.testing.assert_allclose(D[3:], [0.0, 0.0, a], atol=1e-4 * a)
        mid = (np.arange(n) + 0.5) * a / n
        tip_local = L / n * np.array([np.cos(mid).sum(), np.sin(mid).sum(), 0.0])
        start = np.array([L * np.cos(np.pi / 6), L * np.sin(np.pi / 6), 0.0])
        np.testing.assert_allclose(D[:3], R @ tip_local - start, atol=1e-4 * L)


@pytest.mark.parametrize("turn", [0.5, np.pi / 2])
def test_corotational_u_joint_second_axis_turns(turn):
    """Two sprung revolutes in series (a U: x fixed in the base, then y on the cross) under a dead
    moment (Mx, My, 0): θ1 = Mx/k1 and the second spring takes the moment along the turned axis,
    θ2 = My·cos θ1/k2 (closed form, large angles; at θ1 = 90° the second axis is the base's z and
    takes nothing); axes fixed in space would give My/k2."""
    ops()
    from scipy.spatial.transform import Rotation

    from pmstiff.fea.corotational import deformation_path
    from pmstiff.fea.spec import FrameSpec
    text = urdf(joint("u1", "revolute", "base", "cross", axis=(1, 0, 0)) + link("cross")
                + joint("u2", "revolute", "cross", "arm", axis=(0, 1, 0)) + link("arm")
                + link("tip", (0, 0, 0.5), "arm"))
    k1, k2 = 1.0e4, 2.0e4
    spec = FrameSpec(model(text), "tip", (), ("u1", "u2"), (),
                     actuator_stiffness={"u1": k1, "u2": k2})
    Mx, My = turn * k1, 0.3 * k2
    out = deformation_path(spec, np.zeros(2), [0, 0, 0, Mx, My, 0], (0.5, 1.0), max_step=0.05)
    assert out["converged"]
    for lam, D in zip(out["factors"], out["D"]):
        t1 = lam * Mx / k1
        R = Rotation.from_rotvec([t1, 0, 0]) * Rotation.from_rotvec([0, lam * My * np.cos(t1) / k2, 0])
        # stiff parts at 1e5 × the springs: errors of a few 1e-5 (first order in 1/stiff)
        np.testing.assert_allclose(D[3:], R.as_rotvec(), rtol=1e-4, atol=1e-4)
        np.testing.assert_allclose(D[:3], R.apply([0, 0, 0.5]) - [0, 0, 0.5], atol=1e-4)
        fixed = Rotation.from_rotvec([t1, 0, 0]) * Rotation.from_rotvec([0, lam * My / k2, 0])
        assert np.linalg.norm(fixed.as_rotvec() - D[3:]) > 100 * np.linalg.norm(R.as_rotvec() - D[3:])


@pytest.mark.parametrize("load", ["moment", "force"])
def test_corotational_pin_swings_90_degrees_and_keeps_its_moment_arm(load):
    """A sprung revolute about z (k, N·m/rad) carrying a rigid arm of length L along x. A dead
    moment k·π/2 turns it 90°: the arm's tip at L·(cos φ, sin φ). A dead transverse force F at the
    tip turns it to k·φ = F·L·cos φ (the moment arm shrinks as it turns): F = k·φ*/(L·cos φ*)
    gives φ* = 1 rad. A fixed-axis joint or a small-rotation arm would give F·L/k = 1.85 rad."""
    ops()
    from pmstiff.fea.corotational import deformation_path
    from pmstiff.fea.spec import FrameSpec
    L, k = 0.4, 2.0e3
    text = urdf(joint("pin", "revolute", "base", "arm") + link("arm") + link("tip", (L, 0, 0), "arm"))
    spec = FrameSpec(model(text), "tip", (), ("pin",), (), actuator_stiffness={"pin": k})
    if load == "moment":
        phi, w = np.pi / 2, [0, 0, 0, 0, 0, k * np.pi / 2]
    else:
        phi = 1.0
        w = [0, k * phi / (L * np.cos(phi)), 0, 0, 0, 0]
    out = deformation_path(spec, np.zeros(1), w, (1.0,), max_step=0.05)
    assert out["converged"]
    D = out["D"][-1]
    # the stiff pin and arm beams are 1e5 × the spring: the angle is 2e-5 off (1/stiff), not more
    np.testing.assert_allclose(D[3:], [0, 0, phi], atol=1e-4 * phi)
    np.testing.assert_allclose(D[:3], [L * (np.cos(phi) - 1), L * np.sin(phi), 0], atol=1e-4 * L)
    stiffer = deformation_path(spec, np.zeros(1), w, (1.0,), max_step=0.05, stiff=1e6, soft=1e-6)
    assert abs(stiffer["D"][-1][5] - phi) < 0.2 * abs(D[5] - phi)     # and it goes with 1/stiff
