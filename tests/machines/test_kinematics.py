import numpy as np
import pytest
from hypothesis import given, settings
from scipy.spatial.transform import Rotation

from pmstiff import Design, InputError, UnreachablePoseError
from pmstiff.machines.upr_pru.kinematics import (
    angles_from_rotation,
    assemble,
    helix_poses,
    inverse_displacement,
    tool_tip,
)
from tests.support import reachable_pose


def eq4(d, z, b, g):
    """Paper Eq. 4 typed as printed."""
    sec, tan = 1 / np.cos(b), np.tan(b)
    return np.array([
        np.sqrt((z * sec - d.l1 * np.sin(g))**2 + (d.l2 - d.l1 * np.cos(g))**2),
        np.sqrt((z * sec + d.l1 * np.sin(g))**2 + (d.l1 * np.cos(g) - d.l2)**2),
        z + d.l3 * np.sin(b) - np.sqrt(d.l**2 - (z * tan + d.l4 - d.l3 * np.cos(b))**2),
        z - d.l3 * np.sin(b) - np.sqrt(d.l**2 - (z * tan - d.l4 + d.l3 * np.cos(b))**2),
    ])


@settings(max_examples=300, deadline=None)
@given(reachable_pose())
def test_inverse_displacement_is_eq4(pose):
    d = Design()
    assert np.abs(inverse_displacement(d, *pose) - eq4(d, *pose)).max() < 1e-12


@settings(max_examples=200, deadline=None)
@given(reachable_pose())
def test_assembly_geometry(pose):
    d = Design()
    z, b, g = pose
    a = assemble(d, z, b, g)
    R = Rotation.from_euler("YX", [b, g]).as_matrix()                 # intrinsic y then x
    assert np.abs(a.R - R).max() < 1e-15
    assert np.abs(a.p - [z * np.tan(b), 0, z]).max() < 1e-15
    link = np.linalg.norm(a.A - a.B, axis=-1)
    assert np.abs(link[:2] - a.q[:2]).max() < 1e-15
    assert np.abs(link[2:] - d.l).max() < 1e-12                       # PRU links keep their length
    assert np.abs(a.B[2:, :2] - [[-d.l4, 0], [d.l4, 0]]).max() == 0   # sliders on x = ∓l4
    # Every joint angle rebuilds the platform orientation along its chain.
    for i in range(2):
        t1, t2, q, t3 = a.joints[i]
        Rc = (Rotation.from_euler("YX", [t1, t2]) * Rotation.from_euler("X", t3)).as_matrix()
        assert np.abs(Rc - R).max() < 1e-13
        assert np.abs(a.B[i] + Rotation.from_euler("YX", [t1, t2]).apply([0, 0, q]) - a.A[i]).max() < 1e-13
    for i in range(2, 4):
        q, tr, tu1, tu2 = a.joints[i]
        Rc = (Rotation.from_euler("Y", tr) * Rotation.from_euler("YX", [tu1, tu2])).as_matrix()
        assert np.abs(Rc - R).max() < 1e-13
        assert a.B[i, 2] == q
        assert np.abs(a.B[i] + Rotation.from_euler("Y", tr).apply([0, 0, d.l]) - a.A[i]).max() < 1e-13
    assert np.allclose(angles_from_rotation(a.R), (b, g), atol=1e-15)


def test_batch_equals_scalar():
    d = Design()
    z = np.linspace(0.45, 0.75, 7)[:, None]
    b = np.radians(np.linspace(-30, 30, 5))
    a = assemble(d, z, b, 0.1)
    assert a.q.shape == (7, 5, 4)
    for i in range(7):
        for j in range(5):
            assert np.array_equal(a.q[i, j], inverse_displacement(d, z[i, 0], b[j], 0.1))


def test_unreachable_names_limb_and_pose():
    d = Design()
    with pytest.raises(UnreachablePoseError, match=r"limb 3 \(PRU\).*") as err:
        inverse_displacement(d, 0.75, np.radians(40), 0.0)
    assert "z = 0.75 m" in str(err.value) and "beta = 0.698132 rad (40 deg)" in str(err.value)
    with pytest.raises(UnreachablePoseError, match=r"limb 4 \(PRU\)"):
        inverse_displacement(d, 0.75, np.radians(-40), 0.0)
    a = assemble(d, 0.75, np.radians([-40, 0, 40]), 0.0, on_unreachable="nan")
    assert a.reachable.tolist() == [False, True, False]
    assert np.isnan(a.q[0]).any() and np.isfinite(a.q[1]).all()


@pytest.mark.parametrize("args", [
    (0.6, "x", 0.0), (0.0, 0.1, 0.1), (-0.5, 0, 0), (0.6, np.pi / 2, 0), (0.6, 0, 2.0),
    (np.nan, 0, 0), ([0.5, 0.6], [0.1, 0.2, 0.3], 0),
])
def test_bad_pose_input(args):
    with pytest.raises(InputError, match="expected"):
        assemble(Design(), *args)
    with pytest.raises(InputError, match="on_unreachable"):
        assemble(Design(), 0.6, 0, 0, on_unreachable="ignore")


def test_helix_poses_follow_paper_eq5():
    p = Design.prototype()
    t = np.linspace(0, 20, 81)
    tool, z, b, g = helix_poses(p, t)
    assert np.abs(tool_tip(p, z, b, g) - tool).max() < 1e-15
    w = np.pi / 2
    assert np.allclose(tool[:, 0], 0.005 * np.cos(w * t)) and np.allclose(tool[:, 2], 0.120 + 0.001 * np.pi * t)
    with pytest.raises(InputError, match="h = 0"):
        helix_poses(Design(), t)


def test_random_reachable_poses():
    from pmstiff.machines.upr_pru.kinematics import random_reachable_poses
    d = Design()
    z, b, g = random_reachable_poses(d, 500, seed=3, margin=1e-3)
    a = assemble(d, z, b, g)                                          # raises if any is out of reach
    assert z.shape == (500,) and (a.margin > 1e-3 * d.l**2).all()
    assert (z >= d.z_range[0]).all() and (np.abs(b) <= d.beta_limit).all()
    assert np.array_equal(random_reachable_poses(d, 5, seed=3)[0], random_reachable_poses(d, 5, seed=3)[0])
    with pytest.raises(InputError, match="reachable"):
        random_reachable_poses(d, 5, margin=1.5)                      # radicand ≤ l² always


def test_upr_strokes_closed_form_equals_the_assembly():
    from pmstiff.machines.upr_pru.kinematics import collapsed_upr, upr_strokes
    d = Design(l1=0.5, l2=0.4)
    rng = np.random.default_rng(5)
    z, b, g = rng.uniform(0.3, 0.8, 500), rng.uniform(-1.2, 1.2, 500), rng.uniform(-1.2, 1.2, 500)
    # and 100 poses around the collapse of limb 1 at z = 0.3, β = 0, γ = asin 0.6 (A1 on B1)
    z = np.r_[z, 0.3 + rng.uniform(-0.05, 0.05, 100)]
    b = np.r_[b, rng.uniform(-0.1, 0.1, 100)]
    g = np.r_[g, np.arcsin(0.6) + rng.uniform(-0.1, 0.1, 100)]
    asm = assemble(d, z, b, g, on_unreachable="nan")
    q = np.linalg.norm(asm.A[:, :2] - np.array([[0, -d.l2, 0], [0, d.l2, 0]]), axis=-1)   # |A_i − B_i|
    assert np.abs(upr_strokes(d, z, b, g) - q).max() < 1e-14
    assert 10 < (q < d.d).any(-1).sum() < 100
    assert (collapsed_upr(d, z, b, g) == (q < d.d).any(-1)).all()
    assert (~asm.reachable[(q < d.d).any(-1)]).all()
