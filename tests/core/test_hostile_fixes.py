"""One focused test per cause the hostile sweep found (issue 24, item 3; tests/core/test_hostile_api.py
is the sweep): each asserts the number the fix is about, against an independent computation."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from pmstiff import Mechanism, gallery
from pmstiff.core.kinematics.configuration import ASSEMBLED_TOL
from pmstiff.core.spatial.screws import GRAVITY_MAX
from pmstiff.errors import ConvergenceError, InputError, PmStiffWarning
from tests.support.machines import rps3

W = np.array([10.0, -20.0, 300.0, 1.0, -2.0, 0.5])


@pytest.fixture(scope="module")
def rps():
    return gallery.build("3-rps")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("rps")
    urdf, yaml_path = gallery.write("3-rps", d)
    return urdf.read_text(), yaml_path.read_text(), urdf.name, yaml_path.name


def _load(tmp_path, files, urdf_text=None, yaml_text=None):
    u, y, un, yn = files
    (tmp_path / un).write_text(u if urdf_text is None else urdf_text)
    (tmp_path / yn).write_text(y if yaml_text is None else yaml_text)
    return Mechanism.load(tmp_path / yn)


def _closure_gaps(m, q) -> list[float]:
    """Each closure's largest position gap (m), from the two frames' placements (every closure is 3d)."""
    return [float(np.abs(m.placement(q, c.frame2).translation - m.placement(q, c.frame1).translation).max())
            for c in m.closures]


# -- 1. a configuration that is not assembled ----------------------------------------------------------
def test_open_configuration_refused_with_its_residual_and_closure(rps):
    q = rps.home + 0.05
    gaps = _closure_gaps(rps, q)
    assert max(gaps) == pytest.approx(rps.closure_residual(q), rel=1e-12)          # 3d closures: the same
    worst = rps.closures[int(np.argmax(gaps))]
    for call in (lambda: rps.stiffness(q), lambda: rps.compliance(q), lambda: rps.deformation(q, W),
                 lambda: rps.stiffness_index(q, W), lambda: rps.solve(q, W), lambda: rps.modes(q, 2),
                 lambda: rps.mass_matrix(q), lambda: rps.equilibrium(q, W), lambda: rps.tangent_stiffness(q, W),
                 lambda: rps.deformation(q, W, gravity=(0, 0, -9.81))):
        with pytest.raises(InputError) as err:
            call()
        msg = str(err.value)
        assert f"closure residual {max(gaps):.3g} (m | rad)" in msg, msg
        assert f"at closure [{worst.frame1}, {worst.frame2}]" in msg and "assembled" in msg


def test_assembled_tolerance_is_relative_to_the_machine(rps):
    # Moving the leg 1 slider opens both closures (the platform rides on leg 1) by that much.
    i = rps.model.joints[rps.model.getJointId("leg1_p")].idx_q
    tol = ASSEMBLED_TOL * max(1.0, rps.length_scale)
    near, far = rps.home.copy(), rps.home.copy()
    near[i] += 0.3 * tol
    far[i] += 3 * tol
    assert rps.closure_residual(near) < tol < rps.closure_residual(far)
    K0 = rps.stiffness(rps.home)
    assert np.abs(rps.stiffness(near) - K0).max() < 1e-6 * np.abs(K0).max()
    with pytest.raises(InputError, match=f"closure residual {rps.closure_residual(far):.3g} "):
        rps.stiffness(far)


def test_open_row_of_a_batch(rps):
    Q = np.stack([rps.home, rps.home + 0.05, rps.home])
    with pytest.raises(InputError, match=r"configuration 1 of the batch: closure residual 0\.05"):
        rps.stiffness(Q)
    K = rps.stiffness(Q, on_invalid="nan")
    assert np.isnan(K[1]).all() and np.array_equal(K[0], K[2])
    np.testing.assert_allclose(K[0], rps.stiffness(rps.home), rtol=1e-12, atol=0)
    kappa = rps.stiffness_index(Q, W, on_invalid="nan")
    assert np.isnan(kappa[1]) and kappa[0] == pytest.approx(rps.stiffness_index(rps.home, W), rel=1e-12)
    D = rps.deformation(Q, W, on_invalid="nan", gravity=(0, 0, -9.81))
    assert np.isnan(D[1]).all()
    np.testing.assert_allclose(D[2], rps.deformation(rps.home, W, gravity=(0, 0, -9.81)), rtol=1e-12)


def test_quaternion_norm_refused():
    u, y, _ = rps3()
    m = Mechanism.from_texts(u, y, source="rps3.yaml")
    i = m.model.joints[m.model.getJointId("leg0_s")].idx_q
    K0 = m.stiffness(m.home)
    for scale in (0.0, 0.5, 2.0):
        q = m.home.copy()
        q[i:i + 4] *= scale
        with pytest.raises(InputError, match=f"joint 'leg0_s' has a quaternion .* of norm {scale:g};"):
            m.stiffness(q)
        with pytest.raises(InputError, match="leg0_s"):
            m.placement(q, "platform")
    q = m.home.copy()
    q[i:i + 4] *= 1 + 1e-12                           # round-off: accepted, the same K
    assert np.abs(m.stiffness(q) - K0).max() < 1e-9 * np.abs(K0).max()


# -- 2, 3. values that are not finite in assemble ----------------------------------------------------------
def test_nan_task_is_an_input_error(rps):
    task = rps.task_values(rps.home)
    for bad in (np.nan, np.inf):
        with pytest.raises(InputError, match=f"task\\['z'\\] = {bad} is not finite"):
            rps.assemble(task=dict(task, z=bad))
    assert np.isnan(rps.assemble(task=dict(task, z=np.nan), on_invalid="nan")).all()


def test_nan_row_of_a_batch_is_a_nan_row(rps):
    task = rps.task_values(rps.home)
    z = np.array([0.64, np.nan, 0.66])
    with pytest.raises(InputError, match=r"task pose 1 = \{'z': nan.* is not finite"):
        rps.assemble(task=dict(task, z=z))
    Q = rps.assemble(task=dict(task, z=z), on_invalid="nan")
    good = rps.assemble(task=dict(task, z=z[[0, 2]]))
    assert np.isnan(Q[1]).all()
    np.testing.assert_allclose(Q[[0, 2]], good, rtol=0, atol=1e-12)
    A = np.stack([rps.actuator_values(q) for q in good])
    Qa = rps.assemble(actuators=np.insert(A, 1, np.nan, axis=0), on_invalid="nan")
    assert np.isnan(Qa[1]).all()
    np.testing.assert_allclose(Qa[[0, 2]], good, rtol=0, atol=1e-9)


# -- 4. a wrench batch that does not match the poses ---------------------------------------------------------
def test_wrench_batch_length(rps):
    Q = rps.assemble(task=dict(rps.task_values(rps.home), z=np.array([0.64, 0.65, 0.66])))
    with pytest.raises(InputError, match=r"^2 wrenches \(shape \(2, 6\)\) for 3 configurations"):
        rps.deformation(Q, np.stack([W, W]))
    Ws = np.stack([W, 2 * W, -W])
    D = rps.deformation(Q, Ws)
    for k in range(3):                                   # one wrench per configuration, in order
        np.testing.assert_allclose(D[k], np.linalg.solve(rps.stiffness(Q[k]), Ws[k]), rtol=1e-9)


# -- 5. absurd gravity -------------------------------------------------------------------------------------
def test_gravity_above_the_bound_warns(rps):
    q, zero = rps.home, np.zeros(6)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PmStiffWarning)
        D1 = rps.deformation(q, zero, gravity=(0, 0, -9.81))
        rps.deformation(q, zero, gravity=(0, 0, -GRAVITY_MAX))            # the bound itself: silent
    with pytest.warns(PmStiffWarning, match=r"\|g\| = 9810 m/s², is over 100 m/s²"):
        D2 = rps.deformation(q, zero, gravity=(0, 0, -9810.0))
    np.testing.assert_allclose(D2, 1000 * D1, rtol=1e-9, atol=1e-9 * np.abs(D2).max())   # linear in g
    with pytest.warns(PmStiffWarning, match=r"1e\+09 m/s²"):
        rps.solve(q, zero, gravity=(0, 0, -1e9))


# -- 6. URDF <inertial> ------------------------------------------------------------------------------------
def test_platform_mass_no_longer_vanishes(tmp_path, files, rps):
    u, y, un, _ = files
    platform = float(re.search(r'<mass value="([^"]+)"/>', u).group(1))
    assert platform == pytest.approx(40.8, abs=0.05)
    M = rps.mass_matrix(rps.home)
    legs = sum(7850.0 * np.pi * 0.05**2 / 4 * np.linalg.norm(                    # steel rods, d = 50 mm
        rps.placement(rps.home, mb.to_frame).translation - rps.placement(rps.home, mb.from_frame).translation)
        for mb in rps.members)
    # Along z the platform moves by one, each leg's tip by one and its foot not at all: a bar's
    # consistent mass there is m/3, so M_zz = m_platform + Σ m_leg/3 (50.9 kg; 10.1 kg without the platform).
    assert M[2, 2] == pytest.approx(platform + legs / 3, rel=1e-9)
    assert M[2, 2] == pytest.approx(50.9, abs=0.05)
    for bad, shown in (("-40", "-40.0"), ("nan", "nan"), ("0", "0.0"), ("heavy", "'heavy'")):
        with pytest.raises(InputError) as err:
            _load(tmp_path, files, urdf_text=re.sub(r'<mass value="[^"]+"/>', f'<mass value="{bad}"/>', u))
        msg = str(err.value)
        assert msg.startswith(str(tmp_path / un)) and "link 'platform'" in msg and f"got {shown}" in msg, msg


def test_urdf_inertia_and_payload_share_one_check(tmp_path, files):
    u, y, _, _ = files
    bad = {"ixx": 0.1, "iyy": 0.2, "izz": 0.5}                  # 0.5 > 0.1 + 0.2
    u2 = u
    for k, v in bad.items():
        u2 = re.sub(rf'{k}="[^"]+"', f'{k}="{v}"', u2)
    with pytest.raises(InputError, match=r"link 'platform' <inertial> <inertia>: principal moments \[0\.1, 0\.2, 0\.5\]"):
        _load(tmp_path, files, urdf_text=u2)
    with pytest.raises(InputError, match=r"key payload\.inertia: principal moments \[0\.1, 0\.2, 0\.5\]"):
        _load(tmp_path, files, yaml_text=y + "payload: {mass: 1.0, inertia: [0.1, 0.2, 0.5, 0, 0, 0]}\n")
    with pytest.raises(InputError, match=r"principal moments \[-0\.8, "):
        _load(tmp_path, files, urdf_text=re.sub(r'ixx="[^"]+"', 'ixx="-0.8"', u))
    # A thin disc written with six digits (ixx + iyy = izz up to rounding) is physical.
    disc = re.sub(r'ixx="[^"]+"', 'ixx="0.333333"', re.sub(r'iyy="[^"]+"', 'iyy="0.333333"',
                                                             re.sub(r'izz="[^"]+"', 'izz="0.666667"', u)))
    assert _load(tmp_path, files, urdf_text=disc).description.urdf_text == disc


# -- 9. errors from outside the family at load ------------------------------------------------------------
def test_load_none_and_a_binary_file(tmp_path):
    with pytest.raises(InputError, match=r"Mechanism\.load\(None\): expected the path"):
        Mechanism.load(None)
    path = tmp_path / "robot.yaml"
    path.write_bytes(bytes(range(256)))
    with pytest.raises(InputError, match=re.escape(f"{str(path)!r}: not UTF-8 text (byte 0x80 at position 128)")):
        Mechanism.load(path)


# -- also: far poses, a missing wrench, a zero axis ------------------------------------------------------------
def test_far_reachable_pose_by_continuation(rps):
    task = rps.task_values(rps.home)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmStiffWarning)           # the legs are past their stroke
        q = rps.assemble(task=dict(task, z=100.65))
        Q = rps.assemble(task=dict(task, z=np.array([0.65, 5.0, 100.65])))     # the batch's continuation
    assert rps.task_values(q)["z"] == pytest.approx(100.65, abs=1e-9)
    assert rps.closure_residual(q) < 1e-11
    np.testing.assert_allclose(q, Q[2], rtol=0, atol=1e-9)       # the same branch as the batch's


def test_out_of_reach_names_the_closure(rps):
    a = rps.actuator_values(rps.home)
    with pytest.raises(ConvergenceError) as err:
        rps.assemble(actuators=np.r_[0.01 * a[0], 10 * a[1:]])
    msg = str(err.value)
    found = re.search(r"largest at closure \[(\w+), (\w+)\] \(from the start; by continuation from it the loops "
                      r"close up to (\d+)% of the way\)", msg)
    assert found and (found[1], found[2]) in [(c.frame1, c.frame2) for c in rps.closures], msg
    assert 0 <= int(found[3]) < 100


def test_one_rule_for_a_missing_wrench(rps):
    rule = r"wrench None: expected a wrench \(6,\) in N, N·m; pass zeros for none"
    for call in (rps.deformation, rps.stiffness_index, rps.solve, rps.equilibrium, rps.tangent_stiffness):
        with pytest.raises(InputError, match=rule):
            call(rps.home, None)
    eq = rps.equilibrium(rps.home, np.zeros(6), steps=1)
    assert np.abs(eq.D).max() < 1e-12 and eq.load_factor == 1.0


@pytest.mark.parametrize("joint", ["leg1_p", "leg1_r"])
def test_zero_axis_named_at_load(tmp_path, files, joint):
    u = files[0]
    block = re.search(rf'<joint name="{joint}" type="(\w+)">.*?</joint>', u, re.S)
    u2 = u[:block.start()] + re.sub(r'<axis xyz="[^"]*"/>', '<axis xyz="0 0 0"/>', block[0]) + u[block.end():]
    with pytest.raises(InputError, match=rf"joint '{joint}' \({block[1]}\) has <axis xyz='0 0 0'>"):
        _load(tmp_path, files, urdf_text=u2)


def test_a_limb_rigid_against_a_wrench_is_named_rigid_on_every_path():
    """A 3-RPS with rigid legs (no members, only its actuators' springs): each leg's second constraint wrench,
    a force along its revolute axis, meets no compliance, so K_M is infinite in x, y and rz. The screw view's
    C_L is then singular; it said "balanced condition number nan" instead of the rigid direction (the energy
    method's words), on one pose, method="limbs", and a compiled batch."""
    from pmstiff.errors import SingularPoseError

    urdf, yaml, _ = rps3()
    yaml = yaml.split("elastic:\n")[0] + "elastic:\n  actuators: {leg0_p: 1.0e+7, leg1_p: 1.0e+7, leg2_p: 1.0e+7}\n"
    m = Mechanism.from_texts(urdf, yaml)
    qs = np.tile(m.home, (70, 1))
    for call in (lambda: m.stiffness(m.home), lambda: m.stiffness(m.home, method="limbs"),
                 lambda: m.compliance(qs), lambda: m.stiffness(qs, method="energy")):
        with pytest.raises(SingularPoseError, match="the platform is rigid in x, y, rz "):
            call()
    assert np.isnan(m.stiffness(qs, on_invalid="nan")).all()


def test_description_slips_a_user_writing_a_new_machine_made():
    """Found writing a 6-PUS and a 3-UPU from the docs: a member from a frame to itself was told to swap its
    ends; a 3-DoF joint named as an actuator, with its spring given, was told its spring's joint was not
    actuated; a task angle in degrees or a length in mm assembled (or failed) without a word; a machine with
    no members printed an empty heading in its summary."""
    urdf, yaml, _ = rps3()
    with pytest.raises(InputError, match="`from` and `to` are the same frame 'leg1_tip'"):
        Mechanism.from_texts(urdf, yaml.replace("from: leg1_lower, to: leg1_tip", "from: leg1_tip, to: leg1_tip"))
    springs = "  actuators: {leg0_p: 1.0e+7, leg1_p: 1.0e+7, leg2_p: 1.0e+7}\n"
    with pytest.raises(InputError, match=r"name_mot\[0\]: joint 'leg0_s' has 3 degrees of freedom"):
        Mechanism.from_texts(urdf, yaml.replace("name_mot: ['leg0_p'", "name_mot: ['leg0_s'") + springs)
    m = Mechanism.from_texts(urdf, yaml)
    home = m.task_values(m.home)
    for key, value, words in (("rx", 30.0, r"rx = 30 rad \(1718.87 deg\) is more than a full turn; task angles are "
                                          r"in radians \(a value in degrees\?\)"),
                              ("z", 650.0, "z = 650 m is over 100 times the machine's size")):
        with pytest.warns(PmStiffWarning, match=words):
            try:                                        # the turn may close the loops the short way round
                m.assemble(task=dict(home, **{key: value}))
            except ConvergenceError:
                pass
    with warnings.catch_warnings():
        warnings.simplefilter("error")                  # in range: no word
        m.assemble(task=dict(home, rx=0.05))
        m.assemble(task={c: home[c] + np.array([0.0, 0.01]) for c in home})
    rigid = Mechanism.from_texts(urdf, yaml.split("elastic:\n")[0] + "elastic:\n" + springs)
    assert "flexible members: none (rigid links)" in rigid.summary()


def test_stepped_members_that_do_not_fit_say_so_and_check_reports_their_series_stiffness():
    """Found writing a 3-PRS with stepped legs: segments longer than the member passed `check` and failed later
    without naming the member; a last segment's `length` short of the member was ignored without a word; and
    `check` printed EA/L of the first segment's section over the whole length. The summary's axial, bending
    and torsional figures are the series closed forms of the segments."""
    urdf, yaml, geo = rps3()
    rod = yaml.split("sections: {rod: ")[1].split("}")[0] + "}"
    yaml = yaml.replace("sections: {rod: " + rod, "sections: {rod: " + rod + ", tube: {shape: hollow_circle, d: 0.05, "
                        "t: 0.005}")
    member = "{name: leg1, from: leg1_lower, to: leg1_tip, section: rod, material: steel}"
    assert member in yaml
    stepped = lambda segs: yaml.replace(member, "{name: leg1, from: leg1_lower, to: leg1_tip, material: steel, "
                                                f"segments: {segs}}}")
    L = float(np.linalg.norm(geo["P"][1] - geo["B"][1]))
    with pytest.warns(PmStiffWarning, match=r"member 'leg1': its segments before the last add up to 5 m, at least"):
        m = Mechanism.from_texts(urdf, stepped("[{length: 5.0, section: tube}, {section: rod}]"))
    with pytest.raises(InputError, match=r"member 'leg1': segment 0: the segments' lengths add up to more"):
        m.stiffness(m.home)
    with pytest.warns(PmStiffWarning, match=r"segments\[1\]\.length = 0.1 m has no effect: the last segment takes "
                                            rf"the rest of the member, {L - 0.2:.6g} m"):
        Mechanism.from_texts(urdf, stepped("[{length: 0.2, section: tube}, {length: 0.1, section: rod}]"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = Mechanism.from_texts(urdf, stepped("[{length: 0.2, section: tube}, {section: rod}]"))
    mat = m.members[1].material
    tube, rodsec = (s for _, s in m.members[1].segments)
    axial = 1 / (0.2 / (mat.E * tube.A) + (L - 0.2) / (mat.E * rodsec.A))
    tip = 1 / ((L**3 - (L - 0.2) ** 3) / (3 * mat.E * tube.Iy) + (L - 0.2) ** 3 / (3 * mat.E * rodsec.Iy))
    torsion = 1 / (0.2 / (mat.G * tube.J) + (L - 0.2) / (mat.G * rodsec.J))
    line = next(x for x in m.summary().splitlines() if "2 segments in series" in x)
    assert f"axial EA/L = {axial:.4g} N/m" in line and f"3EI/L^3 = {tip:.4g} / {tip:.4g}" in line
    assert f"torsion GJ/L = {torsion:.4g} N·m/rad" in line


def test_explore_and_load_slips_a_new_user_made(tmp_path):
    """Found by a new user's sweeps and loads: designs that leave a field unset next to one that sets it made
    the coordinate text ('None') or failed after the whole sweep; designs that are not parameter sets, a
    task_poses or an evaluator of the wrong kind, a batch of wrenches for one configuration, and an
    optimisation result written to a path that cannot be a folder raised from inside."""
    from pmstiff.explore.gallery_sweep import gallery_evaluator
    from pmstiff.explore.sweep import sweep

    ev = gallery_evaluator("3-rps")
    grid = dict(step_deg=20, limit_deg=20, evaluator=ev)
    w = [0.0, 0.0, -1000.0, 0.0, 0.0, 0.0]
    for designs in ([gallery.params("3-rps", actuator_stiffness=1e8), gallery.params("3-rps")],
                    [gallery.params("3-rps"), gallery.params("3-rps", actuator_stiffness=1e8)]):
        ds = sweep(designs, [0.65], w, **grid)
        k = [float(d.actuator_stiffness) if d.actuator_stiffness is not None else np.nan for d in designs]
        np.testing.assert_array_equal(ds["actuator_stiffness"].values, k)
        assert ds["digest"].values.tolist() == [ev.digest(d) for d in designs]
    for bad, words in (([[0.04]], r"design \[0.04\]: expected the generator parameters of '3-rps'"),
                       (["abc"], "design 'abc': expected")):
        with pytest.raises(InputError, match=words):
            sweep(bad, [0.65], w, **grid)
    with pytest.raises(InputError, match="task_poses = 'a': expected a positive integer"):
        sweep([gallery.params("3-rps")], [0.65], w, task_poses="a", **grid)
    with pytest.raises(InputError, match="evaluator = '3-rps': expected an Evaluator"):
        sweep([gallery.params("3-rps")], [0.65], w, step_deg=20, limit_deg=20, evaluator="3-rps")
    m = gallery.build("3-rps")
    with pytest.raises(InputError, match=r"a batch of loads \(shape \(2, 6\)\) for one configuration"):
        m.equilibrium(m.home, np.ones((2, 6)), elements=1, estimate=False)
    from pmstiff.explore.optimize import OptimizationResult
    (tmp_path / "file").write_text("x")
    for where, words in ((tmp_path / "file", "cannot write in"), (None, r"write\(None\)")):
        with pytest.raises(InputError, match=words):
            OptimizationResult.write(None, where)


def test_optimize_names_bounds_and_heights_that_are_not_numbers():
    """Bounds of strings, None, a tuple or an infinite upper bound, and heights of text, raised inside
    optimize (or named a design instead of the bound)."""
    from pmstiff.explore.optimize import Bounds, optimize

    for bounds in (Bounds(lower=("a",) * 6), None, (0.1,) * 6, Bounds(upper=(np.inf,) * 6)):
        with pytest.raises(InputError, match=r"expected Bounds\(lower, upper\), six finite"):
            optimize(generations=1, population=4, bounds=bounds)
    with pytest.raises(InputError, match="heights = 'abc': expected positive heights"):
        optimize(generations=1, population=4, heights="abc")


def test_the_rigid_directions_of_a_planar_machine_of_rigid_links_are_named():
    """A five-bar with rigid links and two actuator springs: out of its plane (z, rx, ry) nothing deforms, and
    in it the platform frame turns with its distal link, so one combination of x, y, rz is rigid too; a
    user was told "expected elastic data on every limb", though every limb had its spring."""
    from pmstiff.errors import SingularPoseError
    from tests.support import five_bar

    m = Mechanism.from_texts(*five_bar.texts(members_on=False))
    with pytest.raises(SingularPoseError, match=r"rigid in z, rx, ry and 1 other direction \(no member"):
        m.stiffness(m.home)
