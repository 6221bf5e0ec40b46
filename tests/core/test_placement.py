"""Where to put the path (docs/path.md 5): the placement found against an exhaustive grid over the same
bounds, evaluated here point by point through path_error, and its error reproduced."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from pmstiff import Mechanism, gallery
from pmstiff.errors import InputError, UnreachablePoseError

W = np.array([300.0, 200.0, -800.0, 0.0, 0.0, 10.0])


@pytest.fixture(scope="module")
def rps():
    g = gallery.build("3-rps")
    return Mechanism.from_texts(g.description.urdf_text, g.description.yaml_text + "tool: {offset: [0, 0, -0.12]}\n")


def circle(n: int = 12) -> dict:
    t = np.linspace(0.0, 1.0, n)
    return {"z": 0.6 + 0.02 * t, "rx": 0.05 * np.sin(2 * np.pi * t), "ry": 0.05 * np.cos(2 * np.pi * t)}


def _cost(m, path, offset, measure):
    moved = {c: v + offset.get(c, 0.0) for c, v in path.items()}
    e = m.path_error(moved, W, on_invalid="nan")
    err = np.linalg.norm(e.translation, axis=1)
    return np.inf if not e.valid.all() else (err.max() if measure == "max" else err.mean())


@pytest.mark.parametrize("measure", ["max", "mean"])
def test_placement_beats_an_exhaustive_grid(rps, measure):
    path, over = circle(), {"rx": (-0.3, 0.3), "ry": (-0.3, 0.3)}
    p = rps.place_path(path, W, over=over, measure=measure)
    values = np.linspace(-0.3, 0.3, 11)
    best = min(_cost(rps, path, {"rx": a, "ry": b}, measure) for a, b in itertools.product(values, values))
    assert p.error <= best * (1 + 1e-12)
    # its error is what path_error gives at that placement
    assert abs(_cost(rps, path, p.offset, measure) - p.error) <= 1e-12 * p.error
    table = np.linalg.norm(p.table.translation, axis=1)
    assert abs((table.max() if measure == "max" else table.mean()) - p.error) <= 1e-12 * p.error
    # the grid's errors are the error against placement
    assert p.grid_error.shape == (5, 5)
    assert abs(p.grid_error[0, 2] - _cost(rps, path, {"rx": -0.3, "ry": 0.0}, measure)) <= 1e-12 * p.error
    # and the placement matters: the worst grid placement is much worse
    assert np.nanmax(p.grid_error) > 1.3 * p.error


def test_placement_input_errors():
    m = gallery.build("2upr-2pru")
    path = {"z": [0.6, 0.61], "ry": [0.0, 0.0], "rx": [0.0, 0.0]}
    with pytest.raises(InputError, match="'x' is not a task coordinate"):
        m.place_path(path, W, over={"x": (0, 1)})
    with pytest.raises(InputError, match=r"over\['z'\] = \(1, 0\): expected finite low <= high"):
        m.place_path(path, W, over={"z": (1, 0)})
    with pytest.raises(InputError, match="measure = 'median'"):
        m.place_path(path, W, over={"z": (0, 0.01)}, measure="median")
    with pytest.raises(InputError, match="grid = 200 over 2 offsets is 40000 placements"):
        m.place_path(path, W, over={"z": (0, 0.01), "rx": (0, 0.01)}, grid=200)
    with pytest.raises(UnreachablePoseError, match="no placement of the grid"):
        m.place_path(path, W, over={"ry": (1.5, 1.6)})


def test_bounds_that_are_not_two_numbers_and_points_that_are_not_finite():
    m = gallery.build("2upr-2pru")
    path = {"z": [0.6, 0.61], "ry": [0.0, 0.0], "rx": [0.0, 0.0]}
    with pytest.raises(InputError, match=r"over\['z'\] = '01': expected \(low, high\) offsets, two numbers"):
        m.place_path(path, W, over={"z": "01"}, grid=2, refine=0)
    with pytest.raises(InputError, match=r"over\['z'\] = \(False, True\): expected \(low, high\) offsets"):
        m.place_path(path, W, over={"z": (False, True)}, grid=2, refine=0)
    with pytest.raises(InputError, match=r"path point 1: z = nan mm, ry = 0°, rx = 0°: expected finite values"):
        m.place_path({**path, "z": [0.6, np.nan]}, W, over={"z": (0.0, 0.01)}, grid=2, refine=0)
    # numpy scalars are numbers: the same placement as Python floats
    a = m.place_path(path, W, over={"z": (np.float32(0.0), np.float64(0.01))}, grid=2, refine=0)
    b = m.place_path(path, W, over={"z": (0.0, float(np.float64(0.01)))}, grid=2, refine=0)
    assert a.offset == b.offset and a.error == b.error


def test_the_search_says_only_what_the_placement_found_says(rps):
    """Trial placements past the joints' URDF limits printed a warning each search round (8 lines on the command
    line); now place_path tells what the placement it returns tells, the same words as path_error there."""
    import warnings

    path, over = circle(6), {"z": (-0.6, 0.6)}
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        p = rps.place_path(path, W, over=over, grid=5, refine=3)
    with warnings.catch_warnings(record=True) as direct:
        warnings.simplefilter("always")
        rps.path_error({c: v + p.offset.get(c, 0.0) for c, v in path.items()}, W, on_invalid="nan")
    assert [str(w.message) for w in seen] == [str(w.message) for w in direct]
    with warnings.catch_warnings(record=True) as trials:            # the grid itself does go past the limits
        warnings.simplefilter("always")
        rps.path_error({c: v + (0.6 if c == "z" else 0.0) for c, v in path.items()}, W, on_invalid="nan")
    assert any("URDF limits" in str(w.message) for w in trials)
