"""The machine at work, timed (docs/path.md): ``path_error`` (linear, batched) on every gallery machine along a
2000-point path around home, and ``compensate`` on the 6-UPS, linear and with the nonlinear model. One
core (``scripts/bench path``: numba's pool on one thread), CPU time after a warm-up; ``path_error`` the best
of three runs (a busy spell of the machine or its hypervisor lengthens a run, never shortens it)."""

from __future__ import annotations

import time
import warnings

import numba
import numpy as np

from pmstiff import gallery


def _path(m, n: int) -> dict:
    t = np.linspace(0.0, 1.0, n)
    home = m.task_values(m.home)
    return {c: v + (0.02 * m.length_scale if c in ("x", "y", "z") else 0.05) * np.sin(2 * np.pi * t + k)
            for k, (c, v) in enumerate(home.items())}


def _cpu(fn) -> float:
    t = time.process_time()
    fn()
    return time.process_time() - t


def run() -> None:
    numba.set_num_threads(1)
    w = np.array([100.0, 50.0, -300.0, 5.0, 3.0, 2.0])
    print("path_error, linear, 2000 points around home (assembly included):")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name in gallery.names():
            m = gallery.build(name)
            path = _path(m, 2000)
            m.path_error({c: v[:100] for c, v in path.items()}, w, on_invalid="nan")   # warm-up: compiled (≥ 64)
            dt = min(_cpu(lambda: m.path_error(path, w, on_invalid="nan")) for _ in range(3))
            print(f"  {name:<10} {2000 / dt:8.0f} points/s")
        m = gallery.build("6-ups")
        load = np.array([2e4, -1e4, -5e4, 2e3, 3e3, 1e3])
        path = _path(m, 200)
        dt = _cpu(lambda: m.compensate(path, load))
        print(f"compensate, 6-UPS, 200 points, linear model: {dt:.2f} s")
        m.compensate({c: v[:2] for c, v in path.items()}, load, nonlinear=True)          # warm-up
        out = {}
        dt = _cpu(lambda: out.setdefault("c", m.compensate(path, load, nonlinear=True)))
        c = out["c"]
        print(f"compensate, 6-UPS, 200 points, nonlinear model: {dt:.1f} s ({dt / 200:.3f} s per point; "
              f"{c.iterations} iteration(s), springs per member {sorted(set(c.elements.tolist()))})")


if __name__ == "__main__":
    run()
