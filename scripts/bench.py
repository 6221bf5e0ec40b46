"""Poses per second of κ (stiffness_index) on one core, for each path of pmstiff.

Run through ``scripts/bench`` (which pins every thread pool to one thread).
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np

import pmstiff
from pmstiff import Design, Manipulator
from pmstiff.machines.upr_pru.stiffness import evaluate, stiffness_index


def machine() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (f"{cpu}; {os.cpu_count()} logical cores; {platform.system()} {platform.machine()}; "
            f"Python {platform.python_version()}, numpy {np.__version__}, pmstiff {pmstiff.__version__}")


def best_rate(fn, n: int, repeat: int = 5) -> float:
    fn()                                                     # warm-up (numba compile, caches)
    best = min(_timed(fn) for _ in range(repeat))
    return n / best


def _timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def poses(design: Design, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    return (rng.uniform(*design.z_range, n), rng.uniform(-design.beta_limit, design.beta_limit, n),
            rng.uniform(-design.gamma_limit, design.gamma_limit, n))


def generic_kappa(design, z, b, g, w):
    """The per-pose numpy formulation: evaluate() (screws, C_L, batched inv) then solve."""
    K = evaluate(design, z, b, g, on_unreachable="nan", on_singular="nan").K_M
    ok = np.isfinite(K).all((-1, -2))
    D = np.linalg.solve(np.where(ok[:, None, None], K, np.eye(6)), np.broadcast_to(w, (len(z), 6))[..., None])
    return np.where(ok, 1 / np.einsum("ni,i->n", D[..., 0], w), np.nan)


def main() -> None:
    design = Design()
    w = np.full(6, 100.0)
    print(f"machine: {machine()}")
    print(f"threads: OMP/OPENBLAS/NUMBA = {os.environ.get('OMP_NUM_THREADS', '?')} (one core)")
    n = 100_000
    z, b, g = poses(design, n)
    fast = best_rate(lambda: stiffness_index(design, z, b, g, w, on_invalid="nan"), n)
    generic = best_rate(lambda: generic_kappa(design, z, b, g, w), n, repeat=3)
    k_fast = stiffness_index(design, z, b, g, w, on_invalid="nan")
    k_gen = generic_kappa(design, z, b, g, w)
    ok = np.isfinite(k_gen)
    agree = float(np.max(np.abs(k_fast[ok] / k_gen[ok] - 1)))
    print(f"analytic, compiled batch (stiffness_index), {n} poses: {fast:,.0f} poses/s")
    print(f"analytic, generic numpy path (evaluate + solve), {n} poses: {generic:,.0f} poses/s")
    print(f"ratio compiled / generic: {fast / generic:.1f}x; largest relative difference {agree:.1e}")
    m = Manipulator(design)
    n_p = 1_000
    zp, bp, gp = poses(design, n_p, seed=1)
    pin_rate = best_rate(lambda: stiffness_index(m, zp, bp, gp, w, method="pinocchio", on_invalid="nan"),
                         n_p, repeat=3)
    print(f"pinocchio (frame Jacobians + SVD), {n_p} poses: {pin_rate:,.0f} poses/s")


if __name__ == "__main__":
    main()
