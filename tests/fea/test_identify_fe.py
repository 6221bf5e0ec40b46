"""Identification from an independent plant (issue 27): the "true" machine (described values changed by up to
±30 %) measured with the corotational, geometrically nonlinear OpenSees model built from its own description
(not the engine), 10 µm noise, 3 targets, 30 poses, loads that move every target by at least 100 µm.

The loads that give 1 % precision at 10 µm (targets moved by up to 2 mm on the 6-UPS, 4 mm on the 3-RPS) are
in the nonlinear range: the plant departs from the linear model by 0.2 % (6-UPS) and 0.5 % (3-RPS) of the
deflection (medians over the records). On the 6-UPS that biases the linear fit by 0.05 % at most; on the
3-RPS with soft R-joint tilt bearings it biases the bearings by up to 3 %, and the nonlinear model
(``nonlinear=True``) is needed. The plant's measurements are made once per module.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from pmstiff import identify
from tests.support import OPENSEES_HINT, require_module, requires_opensees
from tests.support.identification import (
    AXIAL,
    TARGETS_3RPS,
    TARGETS_6UPS,
    loaded_records,
    poses,
    six_ups,
    target_motion,
    three_rps,
    true_machine,
)

pytestmark = pytest.mark.fe
NOISE = 1.0e-5
#: The pin and slide beams' length ε is the FE's default, 1e-2 of the longest member (6.6 mm on the 3-RPS). Until
#: 0.4 it was 1e-3 (0.7 mm), about what a 1e7 N/m actuator compresses under these loads: its spring beam
#: collapsed and the FE stopped at 40–80 % of the load (13 of these 30 3-RPS records).
#: Load steps of 25 % (the default is 5 %): the answer is the same equilibrium (checked on record 0 against
#: the default steps) at a fifth of the time.
MAX_STEP = 0.25


@dataclass
class Plant:
    m: object            # the machine as described
    names: list
    true: np.ndarray     # the plant's values
    measured: object     # records with the FE's target motions plus noise
    clean: np.ndarray    # (N, T, 3) the FE's target motions without noise (m)
    departure: np.ndarray  # (N,) |FE − engine's linear model| / |linear| of the platform deflection, true values


def measure(m, rec, names, start, rng) -> Plant:
    require_module("openseespy.opensees", OPENSEES_HINT)
    from pmstiff.fea.corotational import deformation_path
    from pmstiff.fea.linear import spec_of
    true = start * rng.uniform(0.7, 1.3, len(start))
    mt = true_machine(m, names, true)
    spec = spec_of(mt)

    def fe(i, **steps):
        out = deformation_path(spec, rec.q[i], rec.wrench[i], elements=2, **steps)
        assert out["converged"], (i, out["reached"])
        return out["D"][-1]

    D = np.array([fe(i, max_step=MAX_STEP) for i in range(len(rec))])
    assert np.abs(fe(0) - D[0]).max() < 1e-4 * np.abs(D[0]).max()          # the default steps: the same answer
    y = target_motion(mt, rec, D, finite=True)
    assert np.linalg.norm(y, axis=-1).min() >= 100e-6
    lin = mt.deformation(rec.q, rec.wrench)
    departure = np.abs(D - lin).max(1) / np.abs(lin).max(1)
    noisy = y + rng.normal(scale=NOISE, size=y.shape)
    return Plant(m, names, true, rec.with_measurements(noisy), y, departure)


@pytest.fixture(scope="module")
def ups() -> Plant:
    rng = np.random.default_rng(11)
    m = six_ups()
    rec = loaded_records(m, poses(m, 30, rng), TARGETS_6UPS, rng, peak=2e-3)
    return measure(m, rec, [f"actuator:leg{i}_p" for i in range(1, 7)], np.full(6, 5.0e7), rng)


@pytest.fixture(scope="module")
def rps() -> Plant:
    rng = np.random.default_rng(5)
    m = three_rps()
    rec = loaded_records(m, poses(m, 30, rng), TARGETS_3RPS, rng, peak=4e-3, masks=AXIAL)
    names = [f"actuator:leg{i}_p" for i in (1, 2, 3)] + [f"joint:leg{i}_r:ry" for i in (1, 2, 3)]
    return measure(m, rec, names, np.array([1e7] * 3 + [1e6] * 3), rng)


def errors(p: Plant, res) -> np.ndarray:
    return res.estimate / p.true - 1


def report(what: str, p: Plant, res, bias) -> None:
    print(f"\n{what}: plant departs from linear by {np.median(p.departure):.2%} (median, max "
          f"{p.departure.max():.2%}); errors {np.round(100 * errors(p, res), 3)} %, σ "
          f"{np.round(100 * res.std_error / res.estimate, 3)} %, residual {res.rms_ratio:.3g}× the noise; the "
          f"linear model's bias (noiseless fit) {np.round(100 * bias, 3)} %")


@requires_opensees
def test_6ups_actuator_stiffnesses_from_the_corotational_plant(ups):
    """The linear model suffices here: the plant's 0.2 % departure from it moves no estimate by 0.1 %."""
    m, names = ups.m, ups.names
    res = identify(m, ups.measured, names, noise=NOISE)
    bias = errors(ups, identify(m, ups.measured.with_measurements(ups.clean), names, noise=NOISE))
    report("6-UPS, linear model", ups, res, bias)
    assert np.median(ups.departure) > 1e-3                    # the plant is not the linear model
    assert np.abs(bias).max() < 1e-3                           # measured 0.05 %
    err = errors(ups, res)
    assert np.abs(err).max() < 0.01, err
    assert np.all(np.abs(err) < 3 * res.std_error / res.estimate)         # within the reported 3σ
    assert res.determined.all() and res.adequate and 0.8 < res.rms_ratio < 1.2
    assert not res.undetermined and res.model == "linear"


@requires_opensees
def test_3rps_actuators_and_r_joint_bearings_from_the_corotational_plant(rps):
    """The linear model misses the tilt bearings by up to 3 % and its residual shows it; the nonlinear one
    (the engine's equilibrium per record) recovers every value within 1 %."""
    m, names = rps.m, rps.names
    linear = identify(m, rps.measured, names, noise=NOISE)
    bias = errors(rps, identify(m, rps.measured.with_measurements(rps.clean), names, noise=NOISE))
    report("3-RPS, linear model", rps, linear, bias)
    assert np.median(rps.departure) > 3e-3
    assert np.abs(bias).max() > 0.015 and np.abs(errors(rps, linear)).max() > 0.01           # measured 2.9 %
    assert linear.adequate is False and linear.rms_ratio > 3 and "misses a compliance" in linear.verdict

    res = identify(m, rps.measured, names, noise=NOISE, nonlinear=True)
    report(f"3-RPS, nonlinear model ({res.rounds} rounds)", rps, res, bias)
    err = errors(rps, res)
    assert np.abs(err).max() < 0.01, err
    assert np.all(np.abs(err) < 3 * res.std_error / res.estimate)
    assert res.determined.all() and res.adequate and 0.8 < res.rms_ratio < 1.2
    assert res.model == "nonlinear" and 2 <= res.rounds <= 4
    # the residual is the nonlinear model's, and the start's prediction the described machine's equilibrium
    assert np.abs(res.prediction_start - linear.prediction_start).max() > 3 * NOISE
    fitted = res.mechanism
    assert fitted.actuator_stiffness["leg2_p"] == pytest.approx(res.estimate[1], rel=1e-12)
    assert fitted.joint_stiffness["leg3_r"][4, 4] == pytest.approx(res.estimate[5], rel=1e-12)
