"""Identification from an independent plant: the "true" machine (described values changed by up to ±30 %)
measured with the linear OpenSees frame model built from its own description (not the engine), 10 µm noise,
3 targets, 30 poses, loads that move every target by at least 100 µm."""

import numpy as np
import pytest

from pmstiff import identify
from tests.support import require_module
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

HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"
NOISE = 1.0e-5


def fe_measure(mt, rec, rng):
    """The FE plant's target displacements with noise, and the smallest noiseless target motion (m)."""
    require_module("openseespy.opensees", HINT)
    from pmstiff.fea.linear import deformation
    y = target_motion(mt, rec, deformation(mt, rec.q, rec.wrench))
    return y + rng.normal(scale=NOISE, size=y.shape), float(np.linalg.norm(y, axis=-1).min())


def recover(m, rec, names, start, rng):
    true = start * rng.uniform(0.7, 1.3, len(start))
    y, smallest = fe_measure(true_machine(m, names, true), rec, rng)
    assert smallest >= 100e-6
    return identify(m, rec.with_measurements(y), names, noise=NOISE), true


def test_6ups_actuator_stiffnesses_from_the_fe_plant():
    rng = np.random.default_rng(11)
    m = six_ups()
    rec = loaded_records(m, poses(m, 30, rng), TARGETS_6UPS, rng, peak=2e-3)
    names = [f"actuator:leg{i}_p" for i in range(1, 7)]
    res, true = recover(m, rec, names, np.full(6, 5.0e7), rng)
    err = res.estimate / true - 1
    assert np.abs(err).max() < 0.01, err
    assert np.all(np.abs(err) < 3 * res.std_error / res.estimate)         # within the reported 3σ
    assert res.determined.all() and res.adequate and 0.8 < res.rms_ratio < 1.2
    assert not res.undetermined


def test_3rps_actuators_and_r_joint_bearings_from_the_fe_plant():
    rng = np.random.default_rng(5)
    m = three_rps()
    rec = loaded_records(m, poses(m, 30, rng), TARGETS_3RPS, rng, peak=4e-3, masks=AXIAL)
    names = [f"actuator:leg{i}_p" for i in (1, 2, 3)] + [f"joint:leg{i}_r:ry" for i in (1, 2, 3)]
    res, true = recover(m, rec, names, np.array([1e7] * 3 + [1e6] * 3), rng)
    err = res.estimate / true - 1
    assert np.abs(err).max() < 0.01, err
    assert res.determined.all() and res.adequate
    fitted = res.mechanism
    assert fitted.actuator_stiffness["leg2_p"] == pytest.approx(res.estimate[1], rel=1e-12)
    assert fitted.joint_stiffness["leg3_r"][4, 4] == pytest.approx(res.estimate[5], rel=1e-12)
