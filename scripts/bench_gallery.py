"""End-to-end poses/s (assembly + κ) of every gallery machine on a 64 × 64 grid around home.

Per machine, in one run: the compiled pass (``assemble(task={name: array})`` then ``stiffness_index``
on the batch: continuation waves, each wave's Gauss–Newton and the stiffness in numba kernels) on 1
and 2 threads, the numpy path it is tested against (the same calls with the kernels off:
``compiled_closure.numpy_reference``), the per-pose loop of pmstiff before batching (``assemble``
from home then ``stiffness_index``, one pose at a time, Pinocchio's kinematics; timed on one row of
the grid, 64 poses: its rate does not depend on the pose count) and, for the 2UPR–2PRU, its
hand-written compiled kernel (closed-form assembly and κ, one thread). Then a 161 × 161
``pmstiff map --machine`` of a user's 6-UPS (the gallery's files written to a folder), wall clock
of the whole command from a warm cache, start-up included.

One-thread figures are the best of a few repeats after a warm-up, in CPU time of this process
(other processes sharing the core weigh less on it than on wall time); the 2-thread figure is wall
time (CPU time adds both threads), its runs alternating with 1-thread wall-time runs for the
speed-up, and the bench prints what the hypervisor took meanwhile. numpy's BLAS is pinned to one
thread by ``scripts/bench``. The table at the end is the README's.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from pmstiff import Mechanism, gallery
from pmstiff.core.kinematics.compiled_closure import numpy_reference

N_SIDE = 64
SPAN_M, SPAN_RAD = 0.02, np.radians(10.0)       # grid half-ranges around home: lengths, angles
W = np.array([20.0, -50.0, -1000.0, 10.0, 5.0, -3.0])


def grid_task(mech) -> tuple[dict, tuple[str, str]]:
    """The grid over the machine's first two task coordinates, the others at home (SI)."""
    home = mech.task_values(mech.home)
    a, b = list(mech.task_coordinates)[:2]
    span = [SPAN_M if c in ("x", "y", "z") else SPAN_RAD for c in (a, b)]
    A, B = np.meshgrid(home[a] + span[0] * np.linspace(-1, 1, N_SIDE),
                       home[b] + span[1] * np.linspace(-1, 1, N_SIDE), indexing="ij")
    return dict(home, **{a: A.ravel(), b: B.ravel()}), (a, b)


def _best(fn, repeat: int, clock=time.process_time) -> tuple[float, object]:
    """(best seconds, result) after a warm-up (compiles, caches)."""
    out, best = fn(), np.inf
    for _ in range(repeat):
        t = clock()
        out = fn()
        best = min(best, clock() - t)
    return best, out


def _threads(fn, counts, repeat: int) -> list[float]:
    """Best wall seconds of ``fn`` on each thread count, the counts alternating in every round."""
    best = [np.inf] * len(counts)
    for r in range(repeat + 1):                          # round 0: warm-up
        for i, n in enumerate(counts):
            numba.set_num_threads(n)
            t = time.perf_counter()
            fn()
            if r:
                best[i] = min(best[i], time.perf_counter() - t)
    numba.set_num_threads(1)
    return best


def batched(mech, task):
    Q = mech.assemble(task=task, on_invalid="nan")
    ok = np.isfinite(Q).all(1)
    kappa = np.full(len(Q), np.nan)
    kappa[ok] = mech.stiffness_index(Q[ok], W, on_invalid="nan")
    return kappa


def per_pose(mech, task, idx):
    out = []
    for k in idx:
        q = mech.assemble(task={c: float(np.broadcast_to(v, (N_SIDE**2,))[k]) for c, v in task.items()})
        out.append(mech.stiffness_index(q, W))
    return np.array(out)


def kernel_2upr_2pru(task):
    from pmstiff.machines.upr_pru.design import Design
    from pmstiff.machines.upr_pru.stiffness import stiffness_index
    design = Design()
    z, b, g = (np.broadcast_to(task[c], (N_SIDE**2,)).copy() for c in ("z", "ry", "rx"))
    return lambda: stiffness_index(design, z, b, g, W, on_invalid="nan")


def map_timing(side: int = 161) -> tuple[float, str]:
    """(wall seconds, its output) of ``pmstiff map --machine`` over side × side poses of a user's 6-UPS,
    from a warm cache (a first run warms it), start-up included."""
    with tempfile.TemporaryDirectory() as folder:
        gallery.write("6-ups", folder)
        half = (side - 1) // 2
        cmd = [sys.executable, "-m", "pmstiff", "map", "--machine", str(Path(folder) / "6-ups.yaml"),
               "--axes", "rx,ry", "--limit", f"{half * 0.1:g}", "--step", "0.1",
               "--wrench", "100,100,100,10,10,10", "--out", str(Path(folder) / "map.png")]
        env = dict(os.environ)
        env.pop("NUMBA_NUM_THREADS", None)
        best, text = np.inf, ""
        for _ in range(3):                               # the first warms numba's cache
            t = time.perf_counter()
            out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
            best, text = min(best, time.perf_counter() - t), out.stdout.splitlines()[0]
    return best, text


def run() -> None:
    from bench import _steal_between, cpu_ticks  # scripts/ is on the path when bench.py runs
    numba.set_num_threads(1)
    n_all = min(2, numba.config.NUMBA_NUM_THREADS)
    print(f"gallery machines, {N_SIDE} x {N_SIDE} grid around home (±{SPAN_M * 1e3:.0f} mm, "
          f"±{np.degrees(SPAN_RAD):.0f} deg on the first two task coordinates), assembly + kappa end to end; "
          f"1 thread: CPU time, {n_all} threads: wall time (the machine is shared: figures are noisy):")
    rows, n = [], N_SIDE**2
    for name in gallery.names():
        mech = gallery.build(name)
        ref = numpy_reference(mech)
        task, axes = grid_task(mech)
        before = cpu_ticks()
        t_c, k_c = _best(lambda mech=mech, task=task: batched(mech, task), 3)
        walls = _threads(lambda mech=mech, task=task: batched(mech, task), (1, n_all), 3)
        steal = _steal_between(before, cpu_ticks())
        t_n, k_n = _best(lambda ref=ref, task=task: batched(ref, task), 1)
        old = Mechanism(mech.description)
        old.linkage.__dict__["tree_layout"] = None    # Pinocchio's kinematics, as before batching
        old.linkage.__dict__["compiled_kinematics"] = None
        row = np.arange(N_SIDE) * N_SIDE + N_SIDE // 2
        t_l, k_l = _best(lambda old=old, task=task, row=row: per_pose(old, task, row), 1)
        agree = np.nanmax(np.abs(k_c / k_n - 1))
        rate_c, rate_n, rate_l = n / t_c, n / t_n, len(row) / t_l
        line = (f"  {name:10s} ({axes[0]}, {axes[1]}): compiled {rate_c:9,.0f} poses/s (1 thread), "
                f"{n / walls[1]:9,.0f} on {n_all} (x{walls[0] / walls[1]:.2f} over 1 thread's wall time{steal}); "
                f"numpy path {rate_n:7,.0f} (compiled x{rate_c / rate_n:.1f}), per-pose loop {rate_l:5,.0f}; "
                f"kappa agrees to {agree:.1e}; {int(np.isnan(k_c).sum())} NaN")
        ratio = ""
        if name == "2upr-2pru":
            t_k, k_k = _best(kernel_2upr_2pru(task), 5)
            ratio = f"{t_k / t_c:.3f}"
            line += (f"; hand-written kernel {n / t_k:,.0f} poses/s (generic / hand-written {ratio}, "
                     f"kappa agrees to {np.nanmax(np.abs(k_c / k_k - 1)):.1e})")
        print(line, flush=True)
        rows.append((name, rate_c, n / walls[1], walls[0] / walls[1], rate_n, rate_l, ratio))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    t_map, text = map_timing()
    print(f"pmstiff map --machine (a user's 6-UPS, 161 x 161 poses, warm cache, start-up included): "
          f"{t_map:.2f} s wall; {text}")
    print(f"\n| machine | compiled, 1 thread | {n_all} threads (speed-up) | numpy path | per-pose loop | "
          "generic / hand-written kernel |")
    print("|---|---|---|---|---|---|")
    for name, c1, c2, sp, nump, loop, ratio in rows:
        print(f"| {name} | {c1:,.0f} | {c2:,.0f} ({sp:.2f}×) | {nump:,.0f} | {loop:,.0f} | {ratio or '–'} |")
