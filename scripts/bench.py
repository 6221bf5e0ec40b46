"""Poses per second of κ (stiffness_index) for each path of pmstiff, on 1 and N threads.

Run through ``scripts/bench`` (numpy's BLAS pools pinned to one thread; numba's pool
left at the core count, and set per case with ``numba.set_num_threads``). Every figure
is the best of a few repeats after a warm-up (compilation excluded); the 1- and N-thread
runs of one path alternate, so that a busy spell of the machine (or of its hypervisor)
weighs on both alike. The per-pose Python loop that the compiled path is compared with
is timed in the same run. Then every gallery machine end to end (assembly + κ) on a grid around
home: the compiled pass on 1 and 2 threads, the numpy path and the per-pose loop, and a
``pmstiff map --machine`` of a user's 6-UPS (``bench_gallery.py``); ``scripts/bench gallery`` runs
that part alone; then the machine under load (``bench_loads.py``, ``scripts/bench loads``); then the
machine at work (``bench_path.py``, ``scripts/bench path``).
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass
from typing import Callable

import numba
import numpy as np

import pmstiff
from pmstiff import Design, Manipulator
from pmstiff.machines.upr_pru import batch
from pmstiff.machines.upr_pru.stiffness import evaluate, stiffness_index


def machine() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (f"{cpu}; {os.cpu_count()} logical cores; {platform.system()} {platform.machine()}; "
            f"Python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
            f"threading layer {numba.config.THREADING_LAYER}, pmstiff {pmstiff.__version__}")


def best_rates(group: list["Case"]) -> list[float]:
    """Poses/s of each case of a group (one path on several thread counts), the best of
    ``repeat`` rounds in which the cases alternate."""
    best = [np.inf] * len(group)
    for r in range(max(c.repeat for c in group) + 1):          # round 0: warm-up (compile, caches)
        for i, case in enumerate(group):
            if case.threads is not None:
                numba.set_num_threads(case.threads)
            t = _timed(case.run)
            if r:
                best[i] = min(best[i], t)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return [c.n / t for c, t in zip(group, best)]


def cpu_ticks() -> list[int] | None:
    """The CPU time counters of /proc/stat (user … steal, in ticks), or None off Linux; two
    readings give the share the hypervisor took in between (a VM's cores are not all ours)."""
    try:
        with open("/proc/stat") as f:
            ticks = [int(v) for v in f.readline().split()[1:9]]
    except (OSError, ValueError):
        return None
    return ticks


def _steal_between(a, b) -> str:
    if a is None or b is None or sum(b) == sum(a):
        return ""
    return f" (CPU steal by the hypervisor meanwhile: {100 * (b[7] - a[7]) / (sum(b) - sum(a)):.0f} %)"


def _timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def poses(design: Design, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    return (rng.uniform(*design.z_range, n), rng.uniform(-design.beta_limit, design.beta_limit, n),
            rng.uniform(-design.gamma_limit, design.gamma_limit, n))


def generic_kappa(design, z, b, g, w):
    """The batched numpy formulation: evaluate() (screws, C_L, batched inv) then solve."""
    K = evaluate(design, z, b, g, on_unreachable="nan", on_singular="nan").K_M
    ok = np.isfinite(K).all((-1, -2))
    D = np.linalg.solve(np.where(ok[:, None, None], K, np.eye(6)), np.broadcast_to(w, (len(z), 6))[..., None])
    return np.where(ok, 1 / np.einsum("ni,i->n", D[..., 0], w), np.nan)


def python_loop_kappa(design, z, b, g, w):
    """A pure-Python per-pose loop: the numpy formulation (no compiled kernel), one pose at a time."""
    return np.array([generic_kappa(design, z[i:i + 1], b[i:i + 1], g[i:i + 1], w)[0] for i in range(len(z))])


def mechanism_case(design: Design, w: np.ndarray, n: int = 20_000) -> "Case":
    """The generic engine (pmstiff.Mechanism on the 2UPR-2PRU's URDF + YAML): Pinocchio per pose,
    then batched numpy; configurations from the closed form, so only the stiffness is timed."""
    from pmstiff.machines.upr_pru.kinematics import random_reachable_poses
    manip = Manipulator(design)
    mech = manip.mechanism
    qs = manip.configuration(*random_reachable_poses(design, n, seed=2))
    return Case(f"Mechanism engine (stiffness_index, Pinocchio + batched numpy), {n:,} poses",
                lambda: mech.stiffness_index(qs, w, on_invalid="nan"), n, repeat=3)


@dataclass
class Case:
    """One line of the benchmark: a label, a function of n poses, the pose count, threads."""

    label: str
    run: Callable[[], object]
    n: int
    threads: int | None = None        # None: the path does not use numba's pool
    repeat: int = 5
    group: str = ""                   # cases of one group are timed in alternation


def cases(design: Design, w: np.ndarray) -> list[Case]:
    """The benchmark's cases; a new path (e.g. the generic Mechanism engine) adds one here."""
    n = 1_000_000
    z, b, g = poses(design, n)
    n_all = numba.config.NUMBA_NUM_THREADS
    out = [Case(f"compiled batch (stiffness_index), {t} thread{'s' * (t > 1)}, {n:,} poses",
                lambda: stiffness_index(design, z, b, g, w, on_invalid="nan"), n, t, 15, "flat")
           for t in sorted({1, n_all})]
    ang = np.radians(np.arange(-40, 40.001, 0.1))
    out += [Case(f"compiled product grid (kappa_grid), {t} thread{'s' * (t > 1)}, {3 * ang.size**2:,} poses",
                 lambda: batch.kappa_grid(design, [0.45, 0.6, 0.75], ang, ang, w), 3 * ang.size**2, t,
                 15, "grid")
            for t in sorted({1, n_all})]
    n_g = 100_000
    out.append(Case(f"generic numpy path (evaluate + solve), {n_g:,} poses",
                    lambda: generic_kappa(design, z[:n_g], b[:n_g], g[:n_g], w), n_g, repeat=3))
    n_p = 1_000
    out.append(Case(f"per-pose Python loop (numpy formulation, one pose at a time), {n_p:,} poses",
                    lambda: python_loop_kappa(design, z[:n_p], b[:n_p], g[:n_p], w), n_p, repeat=3))
    m = Manipulator(design)
    n_q = 1_000
    zp, bp, gp = poses(design, n_q, seed=1)
    out.append(Case(f"pinocchio (frame Jacobians + SVD), {n_q:,} poses",
                    lambda: stiffness_index(m, zp, bp, gp, w, method="pinocchio", on_invalid="nan"),
                    n_q, repeat=3))
    out.append(mechanism_case(design, w))
    return out


def main() -> None:
    design = Design()
    w = np.full(6, 100.0)
    print(f"machine: {machine()}")
    print(f"threads: OMP/OPENBLAS = {os.environ.get('OMP_NUM_THREADS', '?')}, "
          f"numba pool {numba.config.NUMBA_NUM_THREADS}")
    rates = {}
    groups: dict[str, list[Case]] = {}
    for case in cases(design, w):
        groups.setdefault(case.group or case.label, []).append(case)
    for group in groups.values():
        before = cpu_ticks()
        results = best_rates(group)
        steal = _steal_between(before, cpu_ticks()) if len(group) > 1 else ""
        for case, rate in zip(group, results):
            rates[case.label] = (case, rate)
            print(f"{case.label}: {rate:,.0f} poses/s" + (steal if case is group[-1] else ""))
    flat = [(c, r) for c, r in rates.values() if c.group == "flat"]
    grid = [r for c, r in rates.values() if c.group == "grid"]
    (_, r1), (cn, rn) = flat[0], flat[-1]
    loop = next(r for c, r in rates.values() if c.label.startswith("per-pose Python loop"))
    generic = next(r for c, r in rates.values() if c.label.startswith("generic numpy"))
    print(f"speed-up on {cn.threads} threads over 1: {rn / r1:.2f}x (compiled batch), "
          f"{grid[-1] / grid[0]:.2f}x (product grid)")
    print(f"ratio compiled (1 thread) / per-pose Python loop: {r1 / loop:,.0f}x; "
          f"compiled (1 thread) / generic numpy path: {r1 / generic:.1f}x")
    n = 100_000
    z, b, g = poses(design, n)
    k_fast = stiffness_index(design, z, b, g, w, on_invalid="nan")
    k_gen = generic_kappa(design, z, b, g, w)
    ok = np.isfinite(k_gen) & np.isfinite(k_fast)
    print(f"numba threading layer in use: {numba.threading_layer()}")
    print(f"largest relative difference compiled / generic: {np.max(np.abs(k_fast[ok] / k_gen[ok] - 1)):.1e}")


if __name__ == "__main__":
    import sys

    import bench_gallery  # scripts/ is on the path when this file is run
    import bench_loads
    import bench_path
    part = sys.argv[1:]
    if not part:
        main()
    if part in ([], ["gallery"]):          # `scripts/bench gallery`: the gallery machines only
        if part:
            print(f"machine: {machine()}")
        bench_gallery.run()
    if part in ([], ["loads"]):            # `scripts/bench loads`: the machine under load only
        if part:
            print(f"machine: {machine()}")
        bench_loads.run()
    if part in ([], ["path"]):             # `scripts/bench path`: the machine at work only
        if part:
            print(f"machine: {machine()}")
        bench_path.run()
