"""Figures (matplotlib, headless Agg backend). Paper units on every axis, labelled."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def helix_actuators(t, q, path: str | Path, error_mm=None) -> Path:
    """Paper Fig. 2a: actuator values q_i(t) along the helix (q in m, plotted in mm).

    With ``error_mm`` (the FK tool-tip error per sample) a second panel shows it (Fig. 2c).
    """
    plt = _pyplot()
    rows = 2 if error_mm is not None else 1
    fig, axes = plt.subplots(rows, 1, figsize=(7, 3.2 * rows), squeeze=False)
    ax = axes[0, 0]
    for i, label in enumerate(("q1 (UPR stroke)", "q2 (UPR stroke)",
                               "q3 (PRU slider)", "q4 (PRU slider)")):
        ax.plot(t, 1000 * np.asarray(q)[:, i], label=label)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("actuator value (mm)")
    ax.set_title("Helical trajectory: actuator values (paper Fig. 2a)")
    ax.legend(fontsize=8, ncol=2)
    ax.grid(alpha=0.3)
    if error_mm is not None:
        ax = axes[1, 0]
        ax.semilogy(t, np.maximum(np.asarray(error_mm), 1e-18))
        ax.set_xlabel("t (s)")
        ax.set_ylabel("tool-tip error (mm)")
        ax.set_title("Forward kinematics of q(t) against the helix (paper Fig. 2c)")
        ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
