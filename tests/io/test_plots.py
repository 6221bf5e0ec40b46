"""Figures of :mod:`pmstiff.io.plots`: what the colour bar of a machine map shows."""

from __future__ import annotations

import numpy as np

from pmstiff.io import plots


def _labels(axis, which: str) -> list[str]:
    ticks = axis.get_minorticklabels() if which == "minor" else axis.get_majorticklabels()
    return [t.get_text() for t in ticks if t.get_visible() and t.get_text()]


def test_machine_map_colour_bar_has_no_minor_labels_over_a_small_range():
    """Issue 24, 5.4: over κ in [762.685, 770] the log scale labelled its minor ticks ("7.62685×10²")
    over the major ones; the bar now has the paper map's ticks: plain numbers, no minor ones."""
    plt = plots.agg_pyplot()
    a, b = np.linspace(-1, 1, 5), np.linspace(-2, 2, 7)
    kappa = np.linspace(762.685, 770.0, a.size * b.size).reshape(a.size, b.size)
    fig = plots.task_map_figure("test", ("rx", "ry"), a, b, kappa, {"z": 650.0, "rx": 0.0, "ry": 0.0},
                                np.array([0, 0, -1000.0, 0, 0, 0]))
    try:
        fig.canvas.draw()
        bar = fig.axes[1]                                           # the colour bar's axes
        assert bar.get_yscale() == "log"
        assert _labels(bar.yaxis, "minor") == []
        major = _labels(bar.yaxis, "major")
        assert major == [f"{v:g}" for v in plots._log_ticks(762.685, 770.0)] and len(major) >= 3
        assert not any("10" in t and "×" in t for t in major)
        lo, hi = bar.get_ylim()
        ticks = [float(t) for t in major]
        assert lo <= min(ticks) * (1 + 1e-12) and max(ticks) <= hi * (1 + 1e-12)     # every label on the bar
    finally:
        plt.close(fig)
