"""``identify(..., nonlinear=True)``: the engine's nonlinear equilibrium per record, fitted in rounds that hold its
offset from the linear model (pmstiff.identification.nonlinear). The plant here is the same nonlinear model (the
loop must reach its exact values); tests/fe/test_identify_fe.py measures an independent corotational FE plant."""

import numpy as np
import pytest

from pmstiff import ConvergenceError, InputError, PmStiffWarning, identify
from pmstiff.identification import predict, records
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
TRUE = np.array([1.2e7, 0.8e7, 1.1e7, 0.9e6, 1.25e6, 1.0e6])


@pytest.fixture(scope="module")
def m():
    return three_rps()


@pytest.fixture(scope="module")
def rec(m):
    rng = np.random.default_rng(2)
    return loaded_records(m, poses(m, 6, rng), TARGETS_3RPS, rng, peak=4e-3, masks=AXIAL)


def test_the_nonlinear_prediction_is_the_equilibrium_s_targets(m, rec):
    """Targets at Mechanism.equilibrium's D (translation, log of the rotation) moved by exp(θ) (scipy), and the
    rotation rows θ; at a thousandth of the load the linear prediction."""
    r = rec.subset(np.arange(3))
    D = np.array([m.equilibrium(q, w, elements=2, estimate=False).D for q, w in zip(r.q, r.wrench)])
    y = predict(m, r, nonlinear=True, elements=2)
    assert np.abs(y - target_motion(m, r, D, finite=True)).max() < 1e-12
    with_rot = r.with_measurements(y, D[:, 3:])
    assert np.array_equal(predict(m, with_rot, nonlinear=True, elements=2)[:, 9:], D[:, 3:])
    small = records(m, q=r.q, wrench=r.wrench * 1e-3, targets=TARGETS_3RPS)
    lin = predict(m, small)
    assert np.abs(predict(m, small, nonlinear=True, elements=1) - lin).max() < 2e-4 * np.abs(lin).max()
    assert np.abs(y - predict(m, r)).max() > 1e-3 * np.abs(y).max()         # at the full load it is not linear


def test_the_nonlinear_fit_recovers_its_own_model_exactly(m, rec):
    """Noiseless records of the nonlinear model (2 springs per member, as the fit's): the linear fit misses the
    tilt bearings by percent; the nonlinear fit recovers every value to 1e-4 (measured 1e-5: the rounds stop
    when one moves no value by 0.1 σ), its residual nothing."""
    names = ACT + TILT
    y = predict(true_machine(m, names, TRUE), rec, nonlinear=True, elements=2)
    data = rec.with_measurements(y)
    linear = identify(m, data, names, noise=NOISE)
    assert np.abs(linear.estimate / TRUE - 1).max() > 0.02 and linear.adequate is False
    res = identify(m, data, names, noise=NOISE, nonlinear=True, elements=2)
    assert np.abs(res.estimate / TRUE - 1).max() < 1e-4, res.estimate / TRUE - 1
    assert res.rms_ratio < 1e-3 and res.adequate and res.model == "nonlinear" and 2 <= res.rounds <= 4
    assert np.abs(res.prediction_start - predict(m, rec, nonlinear=True, elements=2).reshape(len(rec), -1)).max() \
        < 1e-12
    assert linear.model == "linear" and linear.rounds == 0


def test_nonlinear_options_and_failures(m, rec, monkeypatch):
    r = rec.subset(np.arange(3))
    data = r.with_measurements(predict(true_machine(m, ACT, TRUE[:3]), r, nonlinear=True, elements=1))
    with pytest.raises(InputError, match="nonlinear = 'yes': expected True or False"):
        identify(m, data, ACT, nonlinear="yes")
    with pytest.raises(InputError, match="elements = 2 with the linear model"):
        identify(m, data, ACT, elements=2)
    with pytest.raises(InputError, match="elements = 0: expected None"):
        predict(m, data, nonlinear=True, elements=0)
    from pmstiff.identification import nonlinear
    monkeypatch.setattr(nonlinear, "MAX_ROUNDS", 1)
    with pytest.warns(PmStiffWarning, match=r"did not settle in 1 rounds: the last one moved an estimate by \d+"):
        res = identify(m, data, ACT, noise=NOISE, nonlinear=True, elements=1)
    assert res.rounds == 1
    big = records(m, q=[m.home], wrench=[[2e5, -1e5, -5e5, 2e4, 1e4, 0.0]], targets=TARGETS_3RPS)
    with pytest.raises(ConvergenceError, match="record 0: limit point at load factor 0.*below the machine's limit"):
        predict(m, big, nonlinear=True, elements=1)
