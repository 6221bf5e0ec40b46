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


def kappa_map(grid, path: str | Path, title: str | None = None) -> Path:
    """Heat map of κ (J⁻¹) over β, γ (deg), unreachable poses hatched grey, the
    singular lines (a PRU link parallel to x) dashed. ``grid``: an OrientationGrid."""
    plt = _pyplot()
    import matplotlib.patches as mpatches
    fig, ax = plt.subplots(figsize=(5.6, 4.6))
    step_b = grid.beta_deg[1] - grid.beta_deg[0] if grid.beta_deg.size > 1 else 1.0
    step_g = grid.gamma_deg[1] - grid.gamma_deg[0] if grid.gamma_deg.size > 1 else 1.0
    extent = (grid.beta_deg[0] - step_b / 2, grid.beta_deg[-1] + step_b / 2,
              grid.gamma_deg[0] - step_g / 2, grid.gamma_deg[-1] + step_g / 2)
    ax.add_patch(mpatches.Rectangle((extent[0], extent[2]), extent[1] - extent[0], extent[3] - extent[2],
                                    facecolor="0.85", edgecolor="0.6", hatch="///", zorder=0))
    from matplotlib.colors import LogNorm
    finite = grid.kappa[np.isfinite(grid.kappa)]
    # A wide range (near the singular lines under some loads) reads better on a log scale.
    log = finite.size > 0 and finite.min() > 0 and finite.max() / finite.min() > 20
    im = ax.imshow(np.ma.masked_invalid(grid.kappa).T, origin="lower", extent=extent,
                   aspect="auto", cmap="viridis", zorder=1, interpolation="nearest",
                   norm=LogNorm(finite.min(), finite.max()) if log else None)
    cb = fig.colorbar(im, ax=ax)
    cb.set_label("κ (J⁻¹, log scale)" if log else "κ (J⁻¹)")
    shown = False
    for s in np.degrees(grid.singular_beta):
        if extent[0] - 5 <= s <= extent[1] + 5:
            ax.axvline(s, color="magenta", ls="--", lw=1.5, zorder=2,
                       label=None if shown else f"singular: PRU link ∥ x (β = ±{abs(s):.2f}°)")
            shown = True
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("β (deg)")
    ax.set_ylabel("γ (deg)")
    w = grid.wrench
    ax.set_title(title or f"κ at z = {1e3 * grid.z:g} mm", fontsize=10)
    ax.text(0.01, -0.16, f"W_M = [{', '.join(f'{v:g}' for v in w[:3])}] N, "
            f"[{', '.join(f'{v:g}' for v in w[3:])}] N·m;  grey hatch: out of reach",
            transform=ax.transAxes, fontsize=7)
    if shown:
        ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
