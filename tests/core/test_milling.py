"""Mean milling forces (pmstiff.core.machining.milling) against a direct quadrature of the instantaneous chip-thickness
forces of every tooth over one tooth period, written here from the mechanistic model (Altintas, ch. 2)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import quad

from pmstiff.core.machining.milling import Cut, immersion, mean_forces, tooth_forces, wrenches
from pmstiff.errors import InputError, PmStiffWarning

# Al 7050 with a carbide end mill (coefficients of the order Altintas tabulates), SI.
BASE = dict(K_tc=796.1e6, K_rc=168.8e6, K_ac=222.0e6, K_te=27.7e3, K_re=30.8e3, K_ae=1.7e3, teeth=3,
            feed_per_tooth=0.1e-3, axial_depth=5e-3, diameter=20e-3)


def _instant(theta: float, cut: Cut, st: float, ex: float, k: int) -> float:
    """Component k (Fx, Fy, Fz, torque) of the sum over the teeth at cutter angle theta."""
    total = 0.0
    for j in range(cut.teeth):
        phi = (theta + j * 2 * math.pi / cut.teeth) % (2 * math.pi)
        if not st <= phi <= ex:
            continue
        h = cut.feed_per_tooth * math.sin(phi)
        a = cut.axial_depth
        Ft, Fr, Fa = a * (cut.K_tc * h + cut.K_te), a * (cut.K_rc * h + cut.K_re), a * (cut.K_ac * h + cut.K_ae)
        total += (-Ft * math.cos(phi) - Fr * math.sin(phi), Ft * math.sin(phi) - Fr * math.cos(phi), Fa,
                  Ft * cut.diameter / 2)[k]
    return total


@pytest.mark.parametrize("mode,radial", [("up", 5e-3), ("down", 5e-3), ("up", 20e-3), ("down", 13e-3)])
def test_mean_forces_equal_the_quadrature_over_a_tooth_period(mode, radial):
    cut = Cut(**BASE, radial_depth=radial, mode=mode)
    st, ex = immersion(cut)
    period = 2 * math.pi / cut.teeth
    # the teeth enter and leave the arc at these angles of the period: integrate piecewise between them
    breaks = sorted({0.0, period} | {(b - j * period) % (2 * math.pi) for b in (st, ex) for j in range(cut.teeth)
                                     if 0.0 < (b - j * period) % (2 * math.pi) < period})
    mean = []
    for k in range(4):
        total = sum(quad(_instant, a, b, args=(cut, st, ex, k), epsabs=0, epsrel=1e-13, limit=200)[0]
                    for a, b in zip(breaks[:-1], breaks[1:]))
        mean.append(total / period)
    mean = np.array(mean)
    got = mean_forces(cut)
    assert np.abs(got - mean).max() <= 1e-9 * np.abs(mean).max()
    assert got[3] > 0                                         # the cut resists the spindle
    assert (got[0] < 0) == (mode == "up")                     # down milling pulls the tool along the feed


def test_up_and_down_milling_mirror_their_arcs():
    up, down = Cut(**BASE, radial_depth=4e-3), Cut(**BASE, radial_depth=4e-3, mode="down")
    a = math.acos(1 - 2 * 4e-3 / 20e-3)
    assert immersion(up) == (0.0, a) and immersion(down) == pytest.approx((math.pi - a, math.pi), abs=1e-15)
    # a full slot is both
    assert np.allclose(mean_forces(Cut(**BASE, radial_depth=20e-3)),
                       mean_forces(Cut(**BASE, radial_depth=20e-3, mode="down")), rtol=1e-13, atol=1e-12)
    # the normal force changes sign between up and down milling at light immersion
    assert mean_forces(up)[1] * mean_forces(down)[1] < 0


def test_wrenches_follow_the_feed_direction():
    cut = Cut(**BASE, radial_depth=5e-3)
    F = mean_forces(cut)
    s = np.linspace(0, 1, 5)
    along_x = wrenches(np.column_stack([s, np.zeros(5), np.zeros(5)]), cut)
    assert np.allclose(along_x, np.tile([F[0], F[1], F[2], 0, 0, F[3]], (5, 1)), rtol=1e-14, atol=0)
    # along +y: the feed frame is turned by 90° about z (x_f = y, y_f = z × y = −x)
    along_y = wrenches(np.column_stack([np.zeros(5), s, np.full(5, 0.3)]), cut)
    assert np.allclose(along_y, np.tile([-F[1], F[0], F[2], 0, 0, F[3]], (5, 1)), rtol=1e-14, atol=1e-12)
    # the axial part of a segment is dropped: a ramp has the feed of its projection
    ramp = wrenches(np.column_stack([s, np.zeros(5), 0.1 * s]), cut)
    assert np.allclose(ramp, along_x, rtol=1e-14, atol=1e-12)
    with pytest.raises(InputError, match="expected \\(N, 3\\) and \\(3,\\) arrays of numbers"):
        wrenches("abc", cut)
    with pytest.raises(InputError, match=r"axis of shape \(2,\)"):
        wrenches(np.zeros((3, 3)) + np.arange(3)[:, None], cut, axis=(0.0, 1.0))
    with pytest.raises(InputError, match="path point 1: the segment to the next point has no component"):
        wrenches(np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0.5]]), cut)


@pytest.mark.parametrize("change,match", [({"teeth": 0}, "teeth = 0"), ({"radial_depth": 0.03}, "over the diameter"),
                                          ({"mode": "climb"}, "mode = 'climb'"), ({"feed_per_tooth": -1e-4}, "feed_per_tooth"),
                                          ({"K_tc": float("nan")}, "K_tc = nan")])
def test_bad_cutting_data(change, match):
    with pytest.raises(InputError, match=match):
        Cut(**{**BASE, "radial_depth": 5e-3, **change})


def test_numpy_scalars_are_numbers():
    plain = Cut(**BASE, radial_depth=5e-3)
    numpy = Cut(**{**BASE, "teeth": np.int64(3), "diameter": np.float32(0.02), "K_tc": np.float32(796.1e6)},
                radial_depth=np.float64(5e-3))
    assert type(numpy.teeth) is int and type(numpy.diameter) is float and numpy.teeth == 3
    same = Cut(**{**BASE, "diameter": float(np.float32(0.02)), "K_tc": float(np.float32(796.1e6))}, radial_depth=5e-3)
    assert np.array_equal(mean_forces(numpy), mean_forces(same))
    assert np.abs(mean_forces(numpy) - mean_forces(plain)).max() <= 1e-6 * np.abs(mean_forces(plain)).max()


@pytest.mark.parametrize("call,match", [
    (lambda cut: mean_forces(None), r"cut = None: expected a Cut"),
    (lambda cut: wrenches(np.eye(3), {**BASE, "radial_depth": 5e-3}), r"cut = \{'K_tc'.*expected a Cut.*Cut\(\*\*cut\)"),
    (lambda cut: wrenches(np.eye(3), None), r"cut = None: expected a Cut"),
    (lambda cut: tooth_forces(cut, "abc"), r"phi = 'abc': expected finite immersion angles \(rad\)"),
    (lambda cut: tooth_forces(cut, np.nan), r"phi = nan: expected finite"),
    (lambda cut: tooth_forces(cut, None), r"phi = None: expected finite"),
])
def test_not_a_cut_and_bad_angles(call, match):
    with pytest.raises(InputError, match=match):
        call(Cut(**BASE, radial_depth=5e-3))


def test_cutting_data_in_mm_warns():
    with pytest.warns(PmStiffWarning, match=r"axial_depth = 5 m, radial_depth = 5 m, diameter = 20 m, over 1 m.*"
                                            r"in mm\?") as caught:
        Cut(**{**BASE, "axial_depth": 5.0, "diameter": 20.0}, radial_depth=5.0)
    assert caught[0].filename == __file__                      # the warning points at the caller's line
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Cut(**BASE, radial_depth=5e-3)                         # SI data is quiet
