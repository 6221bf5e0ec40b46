"""pmstiff.identify and its pieces against independent computations: the engine through the YAML text for the
sensitivities, noise draws for the standard errors, closed series springs, a missing compliance, bad input."""

import re
import warnings

import numpy as np
import pytest

import pmstiff
from pmstiff import ConvergenceError, InputError, PmStiffWarning, UnreachablePoseError, identify
from pmstiff.core.mechanism import Mechanism
from pmstiff.identification import read_records, records, write_records
from pmstiff.identification.fit import Problem, solve
from pmstiff.identification.parameters import fitted_yaml, parse_parameters
from pmstiff.identification.sensitivity import Sensitivity
from tests.support.identification import (
    AXIAL,
    TARGETS_3RPS,
    loaded_records,
    poses,
    target_motion,
    three_rps,
    true_machine,
)

ACT = [f"actuator:leg{i}_p" for i in (1, 2, 3)]
TILT = [f"joint:leg{i}_r:ry" for i in (1, 2, 3)]
NOISE = 1.0e-5


@pytest.fixture(scope="module")
def m():
    return three_rps()


@pytest.fixture(scope="module")
def rec(m):
    rng = np.random.default_rng(2)
    return loaded_records(m, poses(m, 30, rng), TARGETS_3RPS, rng, peak=4e-3, masks=AXIAL)


def measured(mt, rec, rng, noise=NOISE):
    y = target_motion(mt, rec, mt.deformation(rec.q, rec.wrench))
    return rec.with_measurements(y + rng.normal(scale=noise, size=y.shape))


def test_the_deflection_at_the_start_is_the_engines(m, rec):
    s = Sensitivity(m, rec.q[:5], parse_parameters(m, ACT + TILT))
    D = s.deflection([1e7] * 3 + [1e6] * 3, rec.wrench[:5], False)[0]
    assert np.abs(D - m.deformation(rec.q[:5], rec.wrench[:5])).max() < 1e-10 * np.abs(D).max()


def test_analytic_sensitivities_match_central_differences_of_the_engine(m, rec):
    """Every kind of parameter; the differences go through the YAML text, the parser and the engine."""
    names = ["actuator:leg1_p", ["actuator:leg2_p", "actuator:leg3_p"], "joint:leg1_r:ry", "joint:leg2_r",
             "member:leg1:E", "member:leg2:G", "material:steel:E"]
    names[-1] = "member:leg3:E"                        # a material shared with legs 1-2 would set them twice
    P = parse_parameters(m, names)
    qs, w = rec.q[:4], rec.wrench[:4]
    v0 = np.array([p.start for p in P]) * np.linspace(0.8, 1.2, len(P))
    D, dD = Sensitivity(m, qs, P).deflection(v0, w)
    h = 1e-4
    for j in range(len(P)):
        up, down = v0.copy(), v0.copy()
        up[j] *= np.exp(h)
        down[j] *= np.exp(-h)
        build = lambda v: Mechanism.from_texts(m.description.urdf_text, fitted_yaml(m, P, v)).deformation(qs, w)
        fd = (build(up) - build(down)) / (2 * h)
        assert np.abs(fd - dD[..., j]).max() < 1e-6 * np.abs(D).max(), P[j].label
        assert np.abs(dD[..., j]).max() > 1e-4 * np.abs(D).max(), P[j].label    # each one matters here
    assert np.abs(Sensitivity(m, qs, P).deflection(v0, w, False)[0] - build(v0)).max() < 1e-10 * np.abs(D).max()


def test_noise_coverage_of_two_sigma(m, rec):
    """Engine as the plant, 100 noise draws: the true value within 2σ in 90–99 % of the fits (pooled over
    six parameters, expected 95.4 %)."""
    names = ACT + TILT
    true = np.array([1.2e7, 0.8e7, 1.1e7, 0.9e6, 1.25e6, 1.0e6])
    mt = true_machine(m, names, true)
    y0 = target_motion(mt, rec, mt.deformation(rec.q, rec.wrench)).reshape(len(rec), -1)
    prob = Problem(m, rec, parse_parameters(m, names), NOISE, None)
    rng = np.random.default_rng(7)
    inside, ratios = [], []
    for _ in range(100):
        res = solve(m, prob, y0 + rng.normal(scale=NOISE, size=y0.shape), NOISE)
        inside.append(np.abs(res.estimate - true) <= 2 * res.std_error)
        ratios.append(res.rms_ratio)
    cover = np.mean(inside)
    assert 0.90 <= cover <= 0.99, cover
    assert 0.9 < np.mean(ratios) < 1.05


def test_series_springs_are_one_combination(m, rec):
    """The R joint's bearing along the leg is in series with the actuator: 1/k_a + 1/k_z is all the data hold."""
    rng = np.random.default_rng(3)
    names = ["actuator:leg1_p", "joint:leg1_r:z", "actuator:leg2_p", "actuator:leg3_p"] + TILT
    true = np.array([1.2e7, 4.0e8, 1.0e7, 0.9e7, 1.0e6, 1.1e6, 0.9e6])
    res = identify(m, measured(true_machine(m, names, true), rec, rng), names, noise=NOISE)
    assert res.undetermined == ("actuator:leg1_p and joint:leg1_r:z appear only in series: only their series "
                                "value is determined",)
    assert list(res.determined) == [False, False, True, True, True, True, True]
    assert np.isinf(res.std_error[:2]).all()
    series = lambda k: 1 / (1 / k[0] + 1 / k[1])
    assert series(res.estimate) == pytest.approx(series(true), rel=0.01)
    assert np.all((res.estimate[:2] / res.start[:2] > 0.5) & (res.estimate[:2] / res.start[:2] < 2))   # not wild
    assert res.singular_values[-1] < 1e-8 * res.singular_values[0] and res.condition > 1e8


def test_an_unloaded_joint_axis_is_not_determined(m, rec):
    """The bearing's rotation about the leg: a spherical joint on top carries no moment about it."""
    rng = np.random.default_rng(4)
    res = identify(m, measured(m, rec, rng), ACT + ["joint:leg2_r:rz"], noise=NOISE)
    assert res.undetermined == ("joint:leg2_r:rz is not determined: no record loads it",)
    assert res.estimate[3] == pytest.approx(1.0e4, rel=1e-12) and res.start[3] == 1.0e4 and np.isinf(res.std_error[3])
    assert res.determined[:3].all() and np.isnan(res.correlation[3]).all()


def test_a_missing_compliance_shows_in_the_residual(rec):
    """Plant with tilt bearings, model without them: the residual is many times the noise (46× here,
    docs/identify.md 4) and the result says so."""
    rng = np.random.default_rng(5)
    plant, model = three_rps(), three_rps(bearings=False)
    res = identify(model, measured(plant, rec, rng), ACT, noise=NOISE)
    assert res.adequate is False and 20 < res.rms_ratio < 100
    assert f"is {res.rms_ratio:.3g}× the stated noise" in res.verdict and "misses a compliance" in res.verdict
    good = identify(plant, measured(plant, rec, rng), ACT, noise=NOISE)
    assert good.adequate and 0.85 < good.rms_ratio < 1.15


def test_estimated_noise_and_group_parameter(m, rec):
    """Without a stated noise σ comes from the residual; a group of three actuators is one value."""
    rng = np.random.default_rng(6)
    mt = true_machine(m, ACT + TILT, [1.1e7] * 3 + [1e6] * 3)
    res = identify(m, measured(mt, rec, rng), {"legs": ACT})
    assert res.parameters == ("legs",) and res.noise is None and res.adequate is None
    assert res.estimate[0] == pytest.approx(1.1e7, rel=0.01)
    assert res.noise_used == pytest.approx(NOISE, rel=0.1)
    assert all(v == res.estimate[0] for v in res.mechanism.actuator_stiffness.values())


def test_write_the_fitted_machine(m, rec, tmp_path):
    rng = np.random.default_rng(8)
    res = identify(m, measured(m, rec, rng), ACT + TILT, noise=NOISE)
    yaml_path, urdf_path = res.write(tmp_path / "fitted.yaml")
    assert urdf_path == tmp_path / "fitted.urdf" and urdf_path.read_text() == m.description.urdf_text
    back = Mechanism.load(yaml_path)
    assert [back.actuator_stiffness[f"leg{i}_p"] for i in (1, 2, 3)] == list(res.estimate[:3])
    assert [back.joint_stiffness[f"leg{i}_r"][4, 4] for i in (1, 2, 3)] == list(res.estimate[3:])
    q = rec.q[0]
    assert np.allclose(back.compliance(q), res.mechanism.compliance(q), rtol=1e-12, atol=0)
    with pytest.raises(InputError, match="cannot write"):
        res.write(tmp_path / "missing" / "fitted.yaml")
    assert not (tmp_path / "missing").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fitted.urdf", "fitted.yaml"]


def test_csv_round_trip(m, rec, tmp_path):
    rng = np.random.default_rng(9)
    r = measured(m, rec.subset(np.arange(5)), rng)
    write_records(tmp_path / "data.csv", m, r)
    back = read_records(m, tmp_path / "data.csv")
    assert np.abs(back.q - r.q).max() < 1e-9
    for a, b in ((back.wrench, r.wrench), (back.targets, r.targets), (back.displacement, r.displacement)):
        assert np.array_equal(a, b)
    head = (tmp_path / "data.csv").read_text().splitlines()[0]
    assert head == "record,z,rx,ry,fx,fy,fz,mx,my,mz,px,py,pz,dx,dy,dz"


def test_design_beats_random_sets(m):
    """Greedy D-optimal choice of 8 of 40 poses × 6 wrenches: a mean expected relative σ at least 10 % smaller
    than the median of 20 random sets of 8 (1.6 % against 1.9 %, 16 % smaller: docs/identify.md 5); the expected
    σ is the one identify reports on the same set (engine plant)."""
    rng = np.random.default_rng(10)
    cand = poses(m, 40, rng)
    wrenches = np.vstack([np.eye(6)[:3] * 5e3, np.eye(6)[3:] * 1e3])
    names = ACT + TILT
    design = pmstiff.design_experiment(m, cand, wrenches, names, 8, targets=TARGETS_3RPS, noise=NOISE)
    assert len(set(design.index)) == 8 and design.criterion == "D"
    all_recs = records(m, task=cand, wrench=np.zeros(6), targets=TARGETS_3RPS)
    W = len(wrenches)
    prob = Problem(m, records(m, q=np.repeat(all_recs.q, W, 0), wrench=np.tile(wrenches, (40, 1)),
                              targets=TARGETS_3RPS), parse_parameters(m, names), NOISE, None)
    J = prob.predict(prob.start)[1] / NOISE
    from pmstiff.identification.design import expected_std
    random_means = [np.mean(expected_std(J[rng.choice(len(J), 8, replace=False)].reshape(-1, 6),
                                         np.exp(prob.start)) / np.exp(prob.start)) for _ in range(20)]
    assert np.mean(design.relative) < 0.9 * np.median(random_means)
    print(f"designed {np.mean(design.relative):.4g}, random median {np.median(random_means):.4g}")
    res = identify(m, measured(m, design.records, rng), names, noise=NOISE)
    assert np.allclose(res.std_error, design.expected_std, rtol=0.1)    # σ at the estimate, not the start
    o1 = pmstiff.design_experiment(m, cand, wrenches, names, 8, targets=TARGETS_3RPS, criterion="O1")
    assert list(o1.index) == list(design.index)        # O1 ranks sets of equal size as D does


def test_bad_input(m, rec):
    rng = np.random.default_rng(12)
    good = measured(m, rec.subset(np.arange(4)), rng)
    with pytest.raises(InputError, match="'actuator:leg9_p'.*expected one of"):
        identify(m, good, ["actuator:leg9_p"])
    with pytest.raises(InputError, match="'joint:leg1_r:rx'.*rigid"):
        identify(m, good, ["joint:leg1_r:rx"])
    with pytest.raises(InputError, match="mixes kinds"):
        identify(m, good, [["actuator:leg1_p", "joint:leg1_r:ry"]])
    with pytest.raises(InputError, match="already set"):
        identify(m, good, ["member:leg1:E", "material:steel:E"])
    d = good.displacement.copy()
    d[2, 1, 0] = np.nan
    with pytest.raises(InputError, match=r"nan.*record 2"):
        good.with_measurements(d)
    one = records(m, q=good.q[:2], wrench=good.wrench[:2], targets=[[0.0, 0.0, 0.0]],
                  displacement=good.displacement[:2, :1])
    with pytest.raises(InputError, match="2 record.* give 6 measured numbers for 6 parameters.*at least 7"):
        identify(m, one, ACT + TILT)
    with pytest.raises(InputError, match="no measured displacement"):
        identify(m, rec, ACT)
    with pytest.raises(InputError, match="noise = -1"):
        identify(m, good, ACT, noise=-1.0)
    with pytest.raises(InputError, match=r"task values of lengths \[2, 3, 2\]"):
        records(m, task=dict(z=[0.65, 0.66], rx=[0, 0, 0], ry=[0, 0]), wrench=np.zeros(6), targets=TARGETS_3RPS)
    with pytest.raises(UnreachablePoseError, match="record 1 .*out of reach"):
        records(m, actuators=[[0.66] * 3, [0.1, 0.1, 2.0]], wrench=np.zeros(6), targets=TARGETS_3RPS)
    with pytest.warns(PmStiffWarning, match="in mm"):
        records(m, q=good.q, wrench=good.wrench, targets=TARGETS_3RPS, displacement=good.displacement * 1e3)
    with pytest.warns(PmStiffWarning, match="outside the platform's body, or in mm"):
        records(m, q=good.q, wrench=good.wrench, targets=TARGETS_3RPS * 1e3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        records(m, q=good.q, wrench=good.wrench, targets=TARGETS_3RPS, displacement=good.displacement)


def test_csv_errors(m, tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("record,z,rx,ry,fx,fy,fz,mx,my,mz,px,py,pz,dx,dy\n0,0.65,0,0,0,0,1,0,0,0,0,0,0,0,0\n")
    with pytest.raises(InputError, match=r"missing \['dz'\]"):
        read_records(m, p)
    p.write_text("record,z,rx,ry,fx,fy,fz,mx,my,mz,px,py,pz,dx,dy,dz\n0,0.65,0,0,0,0,1,0,0,0,0,0,0,0,0,x\n")
    with pytest.raises(InputError, match="line 2, column dz: got 'x'"):
        read_records(m, p)


def test_6ups_actuator_and_member_axial_at_one_pose_are_in_series():
    """At one pose the leg's length is fixed: k_a and E·A/L enter only as 1/k_a + L/(E·A)."""
    from tests.support.identification import TARGETS_6UPS, six_ups
    m6 = six_ups()
    rng = np.random.default_rng(13)
    task = {c: np.full(10, v) for c, v in dict(x=0.1, y=-0.05, z=2.0, rx=0.05, ry=0.0, rz=0.02).items()}
    rec6 = loaded_records(m6, task, TARGETS_6UPS, rng, peak=2e-3)
    names = ["actuator:leg1_p", "member:leg1:E"] + [f"actuator:leg{i}_p" for i in range(2, 7)]
    true = np.array([6e7, 2.3e11, 5e7, 4.5e7, 5.5e7, 5e7, 6e7])
    res = identify(m6, measured(true_machine(m6, names, true), rec6, rng), names, noise=NOISE)
    assert res.undetermined == ("actuator:leg1_p and member:leg1:E appear only in series: only their series value "
                                "is determined",)
    assert list(res.determined) == [False, False] + [True] * 5
    L = np.linalg.norm(m6.placement(rec6.q[0], "leg1_tip").translation
                       - m6.placement(rec6.q[0], "leg1_lower").translation)
    A = np.pi * 0.05 ** 2 / 4
    series = lambda k, E: 1 / k + L / (E * A)
    assert series(*res.estimate[:2]) == pytest.approx(series(*true[:2]), rel=0.01)
    assert np.all(np.abs(np.log(res.estimate[:2] / res.start[:2])) < np.log(2))


def test_6ups_actuator_and_member_axial_over_varied_leg_lengths_separate_weakly():
    """Over 30 poses (legs ±10 %) L changes, so k_a and E·A/L separate, but with a σ many times that of an
    actuator fitted alone (docs/identify.md 4: 11–24 % against 0.8–1.1 % over four draws)."""
    from tests.support.identification import TARGETS_6UPS, six_ups
    m6 = six_ups(2e8)
    rng = np.random.default_rng(1)
    rec6 = loaded_records(m6, poses(m6, 30, rng), TARGETS_6UPS, rng, peak=1e-3)
    names = ["actuator:leg1_p", "member:leg1:E"] + [f"actuator:leg{i}_p" for i in range(2, 7)]
    res = identify(m6, measured(m6, rec6, rng), names, noise=NOISE)
    rel = res.std_error / res.estimate
    assert res.determined.all() and not res.undetermined
    assert np.all((0.08 < rel[:2]) & (rel[:2] < 0.3)) and np.all(rel[2:] < 0.015), rel
    assert res.correlation[0, 1] < -0.9                       # in series: one up, the other down
    assert np.all(np.abs(res.estimate / res.start - 1) < 3 * rel)


def test_with_values_refuses_a_wrong_count(m):
    from pmstiff.identification import with_values
    with pytest.raises(InputError, match="expected 3 finite positive numbers"):
        with_values(m, ACT, [1e7, 1e7])
    with pytest.raises(InputError, match="expected 3 finite positive numbers"):
        with_values(m, ACT, [1e7, -1e7, 1e7])
    assert with_values(m, ACT, [1e7, 2e7, 3e7]).actuator_stiffness == {"leg1_p": 1e7, "leg2_p": 2e7, "leg3_p": 3e7}


def test_measured_rotations_enter_with_their_noise(m, rec, tmp_path):
    """Rotations measured too (rad, base axes): their rows follow the targets' and carry rotation_noise."""
    rng = np.random.default_rng(14)
    names = ACT + TILT
    true = np.array([1.1e7, 0.95e7, 1.05e7, 1.1e6, 0.9e6, 1.0e6])
    mt = true_machine(m, names, true)
    D = mt.deformation(rec.q, rec.wrench)
    y = target_motion(mt, rec, D) + rng.normal(scale=NOISE, size=rec.targets.shape)
    rot = D[:, 3:] + rng.normal(scale=2e-5, size=(len(rec), 3))
    r = rec.with_measurements(y, rot)
    res = identify(m, r, names, noise=NOISE, rotation_noise=2e-5)
    assert res.residual.shape == (len(rec), 12) and np.all(np.abs(res.estimate - true) < 3 * res.std_error)
    only = identify(m, rec.with_measurements(y), names, noise=NOISE)
    assert np.all(res.std_error < only.std_error)                      # the rotations add information
    write_records(tmp_path / "rot.csv", m, r.subset(np.arange(3)))
    back = read_records(m, tmp_path / "rot.csv")
    assert np.array_equal(back.rotation, r.rotation[:3])
    assert (tmp_path / "rot.csv").read_text().splitlines()[0].endswith(",dx,dy,dz,drx,dry,drz")


def test_design_bad_input(m):
    cand = {"z": [0.62, 0.66, 0.7], "rx": [0.0, 0.05, -0.05], "ry": [0.0, 0.0, 0.05]}
    wrenches = np.eye(6) * 1e3
    with pytest.raises(InputError, match="criterion = 'A'"):
        pmstiff.design_experiment(m, cand, wrenches, ACT, 3, criterion="A")
    with pytest.raises(InputError, match="n = 19: expected an integer from 1 to the 18"):
        pmstiff.design_experiment(m, cand, wrenches, ACT, 19)
    with pytest.raises(InputError, match=r"wrenches: got shape \(1, 5\)"):
        pmstiff.design_experiment(m, cand, np.ones(5), ACT, 3)
    with pytest.raises(InputError, match="noise = None"):
        pmstiff.design_experiment(m, cand, wrenches, ACT, 3, noise=None)
    from tests.support.identification import six_ups
    with pytest.raises(InputError, match="records of configurations with 9 coordinates; expected 21"):
        identify(six_ups(), measured(m, records(m, task=cand, wrench=wrenches[:3], targets=TARGETS_3RPS),
                                     np.random.default_rng(0)), ["actuator:leg1_p"])
    with pytest.raises(InputError, match="expected pmstiff.identification.Records"):
        identify(m, {"q": 1}, ACT)
    with pytest.raises(InputError, match="parameters = None"):
        identify(m, measured(m, records(m, task=cand, wrench=wrenches[:3], targets=TARGETS_3RPS),
                             np.random.default_rng(0)), None)


def test_a_wrench_at_a_point_moves_to_o_by_virtual_work(m, rec):
    """Any small platform motion (v at o, ω) does the same work on the wrench at p as on its image at o."""
    p = np.array([0.05, -0.02, 0.3])
    at_p = records(m, q=rec.q[:3], wrench=rec.wrench[:3], targets=TARGETS_3RPS, at=p)
    rng = np.random.default_rng(15)
    for i in range(3):
        v, omega = rng.normal(size=3), rng.normal(size=3)
        r = m.placement(rec.q[i], "platform").homogeneous[:3, :3] @ p
        work_p = rec.wrench[i, :3] @ (v + np.cross(omega, r)) + rec.wrench[i, 3:] @ omega
        assert at_p.wrench[i] @ np.concatenate([v, omega]) == pytest.approx(work_p, rel=1e-12)


def test_sensitivities_on_the_legacy_format_machine():
    """The 2UPR–2PRU's sidecar gives its members as pmstiff 0.1 `flexible_links`: E and G are edited there."""
    from pmstiff import gallery
    m2 = gallery.build("2upr-2pru")
    qs = np.array([m2.home, m2.home])
    w = np.array([[100.0, 50, -300, 10, 5, 2], [0, 0, 1000, 0, 30, 0]])
    P = parse_parameters(m2, ["member:upr1:E", "member:pru3:G"])
    v0 = np.array([p.start for p in P]) * [0.9, 1.1]
    D, dD = Sensitivity(m2, qs, P).deflection(v0, w)
    build = lambda v: Mechanism.from_texts(m2.description.urdf_text, fitted_yaml(m2, P, v)).deformation(qs, w)
    assert "flexible_links" in fitted_yaml(m2, P, v0)
    for j, h in enumerate((1e-4, 1e-4)):
        up, down = v0.copy(), v0.copy()
        up[j] *= np.exp(h)
        down[j] *= np.exp(-h)
        assert np.abs((build(up) - build(down)) / (2 * h) - dD[..., j]).max() < 1e-7 * np.abs(D).max()


def test_a_joint_factor_scales_numbers_written_as_strings():
    """PyYAML reads 2.0e8 (no sign in the exponent) as a string; the edited YAML scales it as the number."""
    import yaml

    from pmstiff.core.description.sidecar import load_yaml
    from pmstiff.identification import with_values
    base = three_rps()
    data = load_yaml(base.description.yaml_text, "t")
    data["elastic"]["joints"]["leg1_r"]["stiffness"] = ["A", "A", "B", float("inf"), "C", "D"]
    text = yaml.safe_dump(data, sort_keys=False, default_flow_style=False)
    for key, number in (("A", "2.0e8"), ("B", "5.0e8"), ("C", "1.0e6"), ("D", "1.0e4")):
        text = text.replace(f"- {key}\n", f"- {number}\n")
    assert "2.0e8" in text and isinstance(load_yaml(text, "t")["elastic"]["joints"]["leg1_r"]["stiffness"][0], str)
    m2 = Mechanism.from_texts(base.description.urdf_text, text)
    K = np.diag(m2.joint_stiffness["leg1_r"])
    doubled = np.diag(with_values(m2, ["joint:leg1_r"], [2.0]).joint_stiffness["leg1_r"])
    assert list(doubled) == [4e8, 4e8, 1e9, np.inf, 2e6, 2e4] and list(K) == [2e8, 2e8, 5e8, np.inf, 1e6, 1e4]


def test_one_axis_of_a_diagonal_matrix_stiffness():
    import yaml

    from pmstiff.core.description.sidecar import load_yaml
    from pmstiff.identification import with_values
    base = three_rps()
    data = load_yaml(base.description.yaml_text, "t")
    K = np.diag([2e8, 2e8, 5e8, 1e9, 1e6, 1e4])
    data["elastic"]["joints"]["leg2_r"]["stiffness"] = K.tolist()
    m2 = Mechanism.from_texts(base.description.urdf_text, yaml.safe_dump(data, sort_keys=False))
    K[4, 4] = 3e6
    assert np.array_equal(with_values(m2, ["joint:leg2_r:ry"], [3e6]).joint_stiffness["leg2_r"], K)


def test_a_named_materials_value_is_set_on_the_material_and_can_be_set_again(m):
    """with_values on 'material:steel:E' sets the named material (it gave each member an inline copy and left
    'steel' as described, so the same parameter then named no member); G stays as described; the members'
    moduli are the value set, each time."""
    from pmstiff.identification import with_values
    G = m.members[0].material.G
    once = with_values(m, ["material:steel:E"], [1.9e11])
    twice = with_values(once, ["material:steel:E", "material:steel:G"], [1.8e11, 7.0e10])
    assert [(x.material.name, x.material.E, x.material.G) for x in once.members] == [("steel", 1.9e11, G)] * 3
    assert [(x.material.E, x.material.G) for x in twice.members] == [(1.8e11, 7.0e10)] * 3
    member = with_values(once, ["member:leg2:E"], [1.5e11])          # one member: its own copy, the rest named
    assert [x.material.E for x in member.members] == [1.9e11, 1.5e11, 1.9e11]


def test_measurements_of_the_wrong_shape_are_refused_not_broadcast(m, rec):
    """A displacement of one target for two, one record's for all, or a scalar was broadcast to (N, T, 3) and
    fitted (wrong values, no word); a rotation likewise."""
    from pmstiff.identification import predict
    rec = rec.with_measurements(predict(m, rec))
    N, T = rec.displacement.shape[:2]
    assert T > 1
    for bad in (rec.displacement[:, :1], rec.displacement[0], 1e-4, rec.displacement.ravel()):
        with pytest.raises(InputError, match=rf"displacement: got shape .*; expected \({N}, {T}, 3\)"):
            rec.with_measurements(bad)
        with pytest.raises(InputError, match="displacement: got shape"):
            records(m, q=rec.q, wrench=rec.wrench, targets=rec.targets, displacement=bad)
    with pytest.raises(InputError, match=rf"rotation: got shape \(3,\); expected \({N}, 3\)"):
        rec.with_measurements(rec.displacement, rotation=[0.0, 0.0, 1e-5])
    np.testing.assert_array_equal(rec.with_measurements(rec.displacement.tolist()).displacement, rec.displacement)


def test_a_spring_far_stiffer_than_described_is_undetermined_and_does_not_bias_the_others():
    """The docs' 3-RPS with one actuator 1000× stiffer than described: the first fit carries it out of the
    records' sight. It came back at its described value, marked determined (σ 0.3 %), and the other two were
    biased by its described compliance (residual 35× the noise). Now it is undetermined where the fit left it,
    and the others are the true values within 3σ (the noise is drawn)."""
    from pmstiff import gallery
    from pmstiff.identification import predict, with_values
    m = gallery.build("3-rps", actuator_stiffness=1.0e7)
    names = ["actuator:leg1_p", "actuator:leg2_p", "actuator:leg3_p"]
    rng = np.random.default_rng(0)
    n = 10
    task = {"z": rng.uniform(0.6, 0.7, n), "rx": rng.uniform(-0.1, 0.1, n), "ry": rng.uniform(-0.1, 0.1, n)}
    w = np.zeros((n, 6))
    w[:, 2], w[:, 3:5] = -3.0e4, rng.uniform(-3.0e3, 3.0e3, (n, 2))
    plan = records(m, task=task, wrench=w, targets=[[0.2, 0.0, 0.0], [-0.1, 0.17, 0.0], [-0.1, -0.17, 0.05]])
    true = [1.0e10, 0.9e7, 1.05e7]
    measured = predict(with_values(m, names, true), plan) + np.random.default_rng(3).normal(scale=NOISE,
                                                                                          size=(n, 3, 3))
    res = identify(m, plan.with_measurements(measured), names, noise=NOISE)
    assert res.determined.tolist() == [False, True, True] and np.isinf(res.std_error[0])
    assert res.estimate[0] > 100 * 1.0e7
    assert (np.abs(res.estimate[1:] - true[1:]) < 3 * res.std_error[1:]).all()
    assert res.adequate and res.undetermined == (next(s for s in res.undetermined if "it went to" in s),)
    assert res.undetermined[0].startswith("actuator:leg1_p is not determined: it went to")


def test_a_fit_sent_to_zero_stiffness_says_it_diverged_and_compares_the_measurements(m, rec):
    from pmstiff import ConvergenceError
    from pmstiff.identification import predict
    with pytest.warns(PmStiffWarning, match="beyond small deflections: in mm"):
        mm = rec.with_measurements(predict(m, rec) * 1e3)                  # measured in mm
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)                      # no numpy warning leaks out
        with pytest.raises(ConvergenceError, match=r"the fit diverged.*1e\+03× what the described machine "
                                                   r"predicts.*in mm, or loads in kN\?"):
            identify(m, mm, ACT)


def test_one_spring_the_records_push_past_infinity_is_a_convergence_error_not_an_inf_estimate(m, rec):
    """Measurements of the wrong sign (unloaded minus loaded) fitted by one bearing axis: the cost falls without
    end as the axis stiffens. It came back inf (noise estimated) or 5.6e12× described (noise stated), "far stiffer
    than described". Now a ConvergenceError as with several parameters. The compliance the records ask for is
    checked against the engine's own deflections through the YAML (a secant near zero compliance), and the
    scale of the measurements is exactly −1."""
    from pmstiff import ConvergenceError
    from pmstiff.identification import predict, with_values
    name = "joint:leg1_r:x"
    y0 = predict(m, rec)
    flipped = rec.with_measurements(-y0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)                      # no numpy warning leaks out
        with pytest.raises(ConvergenceError, match=rf"^the fit diverged: it sent {name} to .*; the measured "
                                                   r"displacements are -1× what the described machine predicts "
                                                   r"\(RMS .* m\): measurements of the wrong sign\?"):
            identify(m, flipped, [name])
        with pytest.raises(ConvergenceError) as err:
            identify(m, flipped, [name], noise=NOISE)
    got = re.search(r"a compliance of (\S+) ± (\S+) times the described one fits them", str(err.value))
    assert got, str(err.value)
    # independent: the engine at compliance shares c = 1e-12 and 1e-6 of the described one (linear near 0)
    k0 = parse_parameters(m, [name])[0].start
    ya, yb = (predict(with_values(m, [name], [k0 / c]), rec).ravel() for c in (1e-12, 1e-6))
    slope = (yb - ya) / (1e-6 - 1e-12)
    best = 1e-12 + slope @ (-y0.ravel() - ya) / (slope @ slope)
    assert float(got[1]) == pytest.approx(best, rel=2e-3) and best < -100
    assert float(got[2]) == pytest.approx(NOISE / np.linalg.norm(slope), rel=0.03)


def test_one_actuator_fitted_to_measurements_in_mm_is_a_convergence_error_not_a_numpy_error():
    """The gallery 3-RPS, one actuator, displacements in mm: the solver sent the stiffness where the reduced
    compliance is singular and numpy's LinAlgError ('Singular matrix') came out of identify."""
    from pmstiff import ConvergenceError, gallery
    from pmstiff.identification import predict
    m = gallery.build("3-rps", actuator_stiffness=1.0e7)
    rng = np.random.default_rng(0)
    home = {"z": 0.65, "rx": 0.0, "ry": 0.0}
    plan = records(m, task={k: v + rng.uniform(-0.02, 0.02, 12) for k, v in home.items()},
                   wrench=rng.normal(size=(12, 6)) * 1e3, targets=[[0.05, 0, 0], [0, 0.05, 0], [0, 0, 0.05]])
    y = predict(m, plan)
    assert 1e-3 < np.abs(y).max() < 4e-3                      # 2 mm in m; its 2 m in mm warns below
    with pytest.warns(PmStiffWarning, match="beyond small deflections: in mm"):
        mm = plan.with_measurements(y * 1e3)
    far = float(np.linalg.norm(plan.targets, axis=-1).max())       # with_measurements knows no machine size
    with pytest.warns(PmStiffWarning, match=rf"5% of the targets' farthest distance from o \({far:.3g} m\)"):
        plan.with_measurements(y * 1e3)
    with pytest.raises(ConvergenceError, match=r"^the fit diverged: it sent the parameters where K_M is singular "
                                               r".*; the measured displacements are 1e\+03× what the described "
                                               r"machine predicts .*: measurements in mm, or loads in kN\? SI units \(m, N\) expected"):
        identify(m, mm, ["actuator:leg1_p"])


def test_records_that_load_nothing_are_an_input_error(m, rec):
    """Every load zero: the displacements say nothing of the stiffness (the fit returned the start values as
    fitted, every parameter 'not determined', and the command line wrote them out)."""
    r0 = records(m, q=rec.q, wrench=np.zeros(6), targets=rec.targets, displacement=np.zeros(rec.targets.shape))
    with pytest.raises(InputError, match=r"every one of the \d+ records has a zero load: nothing loads the machine"):
        identify(m, r0, ACT)


def test_a_fit_a_thousand_times_off_the_description_is_a_divergence(m, rec):
    """Displacements in mm with the legs' E fitted too: the fit landed every value ~1/1300 of its description,
    "determined" (a 3-UPU's records with poses × 57.3 went 1e4× off so); a determined value more than 1000×
    (or under a thousandth of) its described one, not explaining the records or with records of another
    scale than the machine's, is the records'. A machine truly 5000× stiffer in its actuators, whose
    records it explains, is fitted as such."""
    from pmstiff.identification import predict, with_values
    legs = ACT + [f"member:leg{i}:E" for i in (1, 2, 3)]
    with pytest.warns(PmStiffWarning, match="in mm"):
        mm = rec.with_measurements(predict(m, rec) * 1e3)
    with pytest.raises(ConvergenceError, match=r"the fit diverged: it sent member:leg1:E to 0.000\d+× its described "
                                               r"value.*1e\+03× what the described machine predicts"):
        identify(m, mm, legs, noise=NOISE * 1e3)
    start = identify(m, rec.with_measurements(predict(m, rec)), ACT).start
    stiff = identify(m, rec.with_measurements(predict(with_values(m, ACT, 5000 * start), rec)), ACT)
    np.testing.assert_allclose(stiff.estimate / start, 5000.0, rtol=1e-6)


def test_hostile_inputs_of_the_identification_layer_are_named(m, rec, tmp_path):
    """The sweep's cases (numpy, attribute or type errors from inside, silent acceptance): each is an InputError
    naming the value, or a warning where the input has no effect or looks like a unit slip."""
    from pmstiff.identification import Records, design_experiment, predict, with_values, write_records
    good = rec.with_measurements(predict(m, rec))
    nq = m.model.nq
    cases = [
        (lambda: records(m, q=[list(rec.q[0]), list(rec.q[0][:-1])], wrench=np.zeros(6), targets=TARGETS_3RPS),
         rf"q = .*expected configurations \(N, {nq}\)"),
        (lambda: records(m, q="abc", wrench=np.zeros(6), targets=TARGETS_3RPS), "q = 'abc'"),
        (lambda: records(m, q=rec.q, wrench=np.zeros(6), targets=[[0, 0, 0], [1, 1]]), r"targets = .*\(T, 3\)"),
        (lambda: records(m, q=rec.q, wrench=np.zeros(6), targets=np.zeros((0, 3))), r"T ≥ 1"),
        (lambda: records(m, q=rec.q, wrench=None, targets=TARGETS_3RPS), "wrench = None"),
        (lambda: records(m, task={"z": [0.65, np.inf], "rx": 0.0, "ry": 0.0}, wrench=np.zeros(6),
                         targets=TARGETS_3RPS), r"record 1 \(z = inf.*\) is not finite"),
        (lambda: design_experiment(m, "poses.csv", np.zeros(6), ACT, 2), "candidates = 'poses.csv'"),
        (lambda: design_experiment(m, rec.q, "0,0,-1000,0,0,0", ACT, 2), "wrenches = '0,0,-1000"),
        (lambda: design_experiment(m, rec.q, [[0, 0, -1000, 0, 0, 0], [1, 2, 3]], ACT, 2), r"wrenches = "),
        (lambda: design_experiment(m, rec.q, [[True] * 6], ACT, 2), r"wrenches = \[\[True"),
        (lambda: identify(m, good, [5]), "entry 5; expected a name"),
        (lambda: with_values(m, ACT, "abc"), "values = 'abc'"),
        (lambda: write_records(tmp_path / "plan.csv", m, rec), "no measured displacement"),
        (lambda: write_records(tmp_path / "x.csv", m, {"q": rec.q}), "recs = dict"),
        (lambda: predict(m, None), "recs = NoneType"),
        (lambda: Records(rec.q, rec.wrench[:5], rec.targets, good.displacement), r"wrench of shape \(5, 6\)"),
        (lambda: good.subset([10 ** 4]), r"subset\(\[10000\]\)"),
        (lambda: good.subset([]), r"subset\(\[\]\): expected record indices"),
        (lambda: identify(m, good, ACT, noise=NOISE).write(tmp_path / "fit.urdf"), "the URDF is written beside it"),
        (lambda: identify(m, good, ACT, noise=NOISE).write(None), r"write\(None\)"),
    ]
    for call, words in cases:
        with pytest.raises(InputError, match=words):
            call()
    assert not (tmp_path / "fit.urdf").exists() and not (tmp_path / "plan.csv").exists()
    mask = np.arange(len(good)) % 2 == 0                              # a boolean mask picks as its indices
    np.testing.assert_array_equal(good.subset(mask).q, good.subset(np.flatnonzero(mask)).q)
    with pytest.warns(PmStiffWarning, match="rotation_noise = 1e-05 rad has no effect"):
        identify(m, good, ACT, noise=NOISE, rotation_noise=1e-5)
    with pytest.warns(PmStiffWarning, match="beyond small deflections: in mm"):
        rec.with_measurements(good.displacement * 1e3)
    csv = tmp_path / "m.csv"
    write_records(csv, m, good)
    head, rest = csv.read_text().split("\n", 1)
    csv.write_text(head + ",dz\n" + "\n".join(r + ",0.0" for r in rest.strip().split("\n")) + "\n")
    with pytest.raises(InputError, match=r"columns \['dz'\] appear more than once"):
        read_records(m, csv)
    csv.write_text("\ufeff" + head + "\n" + rest)                 # a spreadsheet's byte-order mark
    np.testing.assert_allclose(read_records(m, csv).displacement, good.displacement, rtol=1e-15)


def test_the_plan_says_which_parameters_its_records_cannot_tell_as_identify_does(m):
    """One candidate pose: leg 1's E and G are only in series there. The plan's expected σ was inf for every
    parameter (the information matrix is singular); it is inf for that pair only, and the others' σ is what
    identify gives on the plan's records."""
    from pmstiff import design_experiment
    from pmstiff.identification import predict
    names = ACT + ["member:leg1:E", "member:leg1:G"]
    home = m.task_values(m.home)
    loads = np.vstack([np.eye(6)[:3] * 2e3, np.eye(6)[3:] * 50.0])
    plan = design_experiment(m, {c: [v] for c, v in home.items()}, loads, names, 6, targets=TARGETS_3RPS,
                             noise=NOISE)
    res = identify(m, plan.records.with_measurements(predict(m, plan.records)), names, noise=NOISE)
    assert list(np.isinf(plan.relative)) == list(~res.determined) == [False, False, False, True, True]
    np.testing.assert_allclose(plan.relative[:3], (res.std_error / res.estimate)[:3], rtol=1e-6)


def test_records_with_no_load_and_a_displacement_are_named(m, rec):
    """Two of the records lose their wrench (a column left blank): the fit said only that the model misses a
    compliance."""
    from pmstiff.identification import predict
    y = predict(m, rec)
    wrench = rec.wrench.copy()
    wrench[[3, 7]] = 0.0
    r = records(m, q=rec.q, wrench=wrench, targets=rec.targets, displacement=y)
    with pytest.warns(PmStiffWarning, match=r"records \[3, 7\] have a zero load and measured displacements"):
        identify(m, r, ACT)
