"""The machine under load, timed (issue "every answer converged or flagged"): on the gallery 6-UPS, one
core, the converged default ``equilibrium`` and ``tangent_stiffness`` at 100 kN along −z with a moment, and
a limit load (a vertical load far past what the legs hold, so the stepping finds where they buckle).
``scripts/bench loads`` runs this part alone. Each figure is the best of three after a warm-up."""

from __future__ import annotations

import time
import warnings

import numpy as np

from pmstiff import gallery


def _best(fn, repeat: int = 3):
    fn()
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def run() -> None:
    m = gallery.build("6-ups")
    q = m.home
    w = np.array([2e4, -1e4, -1e5, 2e3, 3e3, -1e3])
    t_eq, eq = _best(lambda: m.equilibrium(q, w))
    print(f"6-UPS equilibrium (default: converged), 100 kN and 3.7 kN·m: {t_eq:.2f} s "
          f"({eq.elements} springs per member, estimated error {eq.error:.1e}; target 2 s)")
    t_kt, _ = _best(lambda: m.tangent_stiffness(q, w))
    print(f"6-UPS tangent_stiffness (default), same load: {t_kt:.2f} s (target 0.5 s)")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t_lim, lim = _best(lambda: m.equilibrium(q, [0.0, 0.0, -1e9, 0.0, 0.0, 0.0]), repeat=1)
    print(f"6-UPS limit load (default), a 1e9 N vertical load: {t_lim:.2f} s (target 10 s): limit at "
          f"{lim.load_factor * 1e9:.4g} N with {lim.elements} springs per member, estimated error "
          f"{lim.error:.1%}" + (f"; warned: {caught[-1].message}" if caught else ""))


if __name__ == "__main__":
    run()
