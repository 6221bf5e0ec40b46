"""End-to-end poses/s (assembly + κ) of every gallery machine on a 64 × 64 grid around home.

Three paths on the same grid, in one run: the batched path (``assemble(task={name: array})``
then ``stiffness_index`` on the batch: continuation, compiled kinematics), the per-pose loop
of pmstiff before batching (``assemble(task={...})`` from home, then ``stiffness_index``, one
pose at a time, on Pinocchio's kinematics), and, for the 2UPR–2PRU, its hand-written compiled
kernel (closed-form assembly and κ, one thread). The per-pose loop is timed on one row of the
grid (64 poses): its rate does not depend on the pose count. Best of a few repeats after a
warm-up, in CPU time of this process; everything on one core (numpy's BLAS pinned by
``scripts/bench``, numba's pool set to one thread).
"""

from __future__ import annotations

import time

import numba
import numpy as np

from pmstiff import Mechanism, gallery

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


def _best(fn, repeat: int) -> tuple[float, object]:
    """(best seconds, result): the process's CPU time, so that other processes sharing the core
    (a busy machine) weigh less on the figure than on wall time; one thread runs, so CPU time
    is the time of one core."""
    out, best = fn(), np.inf                      # warm-up: compiles, caches
    for _ in range(repeat):
        t = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t)
    return best, out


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


def run() -> None:
    numba.set_num_threads(1)
    print(f"gallery machines, {N_SIDE} x {N_SIDE} grid around home (±{SPAN_M * 1e3:.0f} mm, "
          f"±{np.degrees(SPAN_RAD):.0f} deg on the first two task coordinates), one core, "
          f"assembly + kappa end to end:")
    for name in gallery.names():
        mech = gallery.build(name)
        task, axes = grid_task(mech)
        t_b, k_b = _best(lambda mech=mech, task=task: batched(mech, task), 3)
        old = Mechanism(mech.description)
        old.__dict__["tree_layout"] = None            # Pinocchio's kinematics, as before batching
        row = np.arange(N_SIDE) * N_SIDE + N_SIDE // 2
        t_l, k_l = _best(lambda old=old, task=task, row=row: per_pose(old, task, row), 1)
        rate_b, rate_l = N_SIDE**2 / t_b, len(row) / t_l
        agree = np.nanmax(np.abs(k_b[row] / k_l - 1))
        line = (f"  {name:10s} ({axes[0]}, {axes[1]}): batched {rate_b:9,.0f} poses/s, per-pose loop "
                f"{rate_l:6,.0f} poses/s, ratio {rate_b / rate_l:5.0f}x; kappa agrees to {agree:.1e}; "
                f"{int(np.isnan(k_b).sum())} NaN")
        if name == "2upr-2pru":
            run_k = kernel_2upr_2pru(task)
            t_k, k_k = _best(run_k, 5)
            line += (f"; hand-written kernel {N_SIDE**2 / t_k:,.0f} poses/s (generic / hand-written "
                     f"{t_k / t_b:.2g}, kappa agrees to {np.nanmax(np.abs(k_b / k_k - 1)):.1e})")
        print(line, flush=True)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
