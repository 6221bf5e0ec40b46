"""Figures (matplotlib, headless Agg backend). Paper units on every axis, labelled."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..errors import InputError
from .outputs import MACHINE_MAP_EXTENSIONS


def agg_pyplot():
    import matplotlib  # deferred: matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # deferred: matplotlib
    return plt


def helix_actuators(t, q, path: str | Path, error_mm=None) -> Path:
    """Paper Fig. 2a: actuator values q_i(t) along the helix (q in m, plotted in mm).

    With ``error_mm`` (the FK tool-tip error per sample) a second panel shows it (Fig. 2c).
    """
    plt = agg_pyplot()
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


def _log_ticks(lo: float, hi: float) -> list[float]:
    """Colour-bar ticks for [lo, hi] on a log scale, one rule for every map: the 1-2-5 steps of
    each decade, or 1…9 when fewer than three of those fall inside."""
    decades = range(int(np.floor(np.log10(lo))), int(np.ceil(np.log10(hi))) + 1)
    for mantissas in ((1, 2, 5), (1, 1.5, 2, 3, 4, 5, 6, 7, 8, 9)):
        ticks = [m * 10.0**e for e in decades for m in mantissas if lo <= m * 10.0**e <= hi]
        if len(ticks) >= 3:
            return ticks
    return [lo, np.sqrt(lo * hi), hi]


def log_colour_bar(bar, lo: float, hi: float) -> None:
    """The ticks of a log-scale colour bar over [lo, hi], the same on every map: :func:`_log_ticks` as
    plain numbers, no minor ticks or labels (the log scale's own minor labels, "7.62685×10²", overlap
    the major ones over a small range)."""
    from matplotlib.ticker import FixedLocator, NullLocator  # deferred: matplotlib
    bar.ax.yaxis.set_major_locator(FixedLocator(_log_ticks(lo, hi)))
    bar.ax.yaxis.set_minor_locator(NullLocator())
    bar.ax.yaxis.set_major_formatter(lambda v, _: f"{v:g}")


def _pm(values) -> str:
    """Angles (deg) as ``±a°`` where they come in symmetric pairs."""
    values, out = sorted(values, key=abs), []
    while values:
        b = values.pop(0)
        twin = next((v for v in values if abs(v + b) < 1e-9 * max(1.0, abs(b))), None)
        if twin is not None and b != 0:
            values.remove(twin)
            out.append(f"±{abs(b):.2f}°")
        else:
            out.append(f"{b:+.2f}°")
    return ", ".join(out)


def kappa_map(grid, path: str | Path, title: str | None = None, values=None, label: str | None = None,
              note: str | None = None) -> Path:
    """Heat map of κ (J⁻¹) over β, γ (deg) with one rule for every map: a log colour scale
    (κ > 0 spans decades near the singular lines), 1-2-5 colour-bar ticks, β and γ ticks every
    10°. Poses out of reach are hatched grey and counted under the plot; the singular lines
    (a PRU link parallel to x) are dashed, the β axis running 1.5° past the grid so that a line on
    its border stays in view, and marked by ▼ and their value above the frame; singular lines
    outside the grid are not drawn but named under the plot.

    Args:
        grid: a :class:`~pmstiff.machines.upr_pru.workspace.OrientationGrid`.
        path: the PNG to write. title: the plot title (default: the height).
        values: ``(nb, ng)`` another quantity on the grid's poses instead of κ (NaN: singular),
            drawn on a linear colour scale, its bar named ``label``, ``note`` the first line under
            the plot (:func:`frequency_map`).

    Returns:
        ``path`` as a Path.
    """
    plt = agg_pyplot()
    import matplotlib.patches as mpatches  # deferred: matplotlib
    from matplotlib.colors import LogNorm, Normalize  # deferred: matplotlib
    from matplotlib.ticker import MultipleLocator  # deferred: matplotlib
    fig, ax = plt.subplots(figsize=(5.6, 4.8))
    step_b = grid.beta_deg[1] - grid.beta_deg[0] if grid.beta_deg.size > 1 else 1.0
    step_g = grid.gamma_deg[1] - grid.gamma_deg[0] if grid.gamma_deg.size > 1 else 1.0
    extent = (grid.beta_deg[0] - step_b / 2, grid.beta_deg[-1] + step_b / 2,
              grid.gamma_deg[0] - step_g / 2, grid.gamma_deg[-1] + step_g / 2)
    xlim = (extent[0] - 1.5, extent[1] + 1.5)          # a line on the grid's border stays in view
    unreachable = ~np.asarray(grid.reachable, bool)
    shown = grid.kappa if values is None else np.asarray(values, float)
    kappa = np.where(unreachable, np.nan, shown)
    finite = kappa[np.isfinite(kappa) & (kappa > 0)]
    im = None
    if finite.size:
        lo, hi = float(finite.min()), float(finite.max())
        if hi <= lo * (1 + 1e-9):                                   # a flat map still gets a bar
            lo, hi = lo / 1.05, hi * 1.05
        im = ax.imshow(np.ma.masked_invalid(kappa).T, origin="lower", extent=extent, aspect="auto",
                       cmap="viridis", zorder=1, interpolation="nearest",
                       norm=LogNorm(lo, hi) if values is None else Normalize(lo, hi))
        cb = fig.colorbar(im, ax=ax)
        cb.set_label("κ (J⁻¹), log scale" if values is None else label)
        if values is None:
            log_colour_bar(cb, lo, hi)
    # Out of reach: hatched grey cells, drawn over the map (they are NaN there anyway).
    cells = np.argwhere(unreachable)
    for i, j in cells:
        ax.add_patch(mpatches.Rectangle((grid.beta_deg[i] - step_b / 2, grid.gamma_deg[j] - step_g / 2),
                                        step_b, step_g, facecolor="0.8", edgecolor="0.3", hatch="////",
                                        lw=0.0, zorder=2))
    other_nan = ~np.isfinite(shown) & ~unreachable             # singular poses on the grid
    for i, j in np.argwhere(other_nan):
        ax.add_patch(mpatches.Rectangle((grid.beta_deg[i] - step_b / 2, grid.gamma_deg[j] - step_g / 2),
                                        step_b, step_g, facecolor="white", edgecolor="none", zorder=2))
    ax.axvspan(xlim[0], extent[0], color="0.97", zorder=0)         # outside the computed grid
    ax.axvspan(extent[1], xlim[1], color="0.97", zorder=0)
    sing = np.degrees(np.asarray(grid.singular_beta, float))
    inside = lambda b: extent[0] - 0.5 <= b <= extent[1] + 0.5       # on the grid or its border
    shown = [b for b in sing if inside(b)]
    outside = [b for b in sing if not inside(b)]
    for n, b in enumerate(shown):
        ax.axvline(b, color="magenta", ls="--", lw=1.2, zorder=3,
                   label=None if n else "singular: PRU link ∥ x")
        ax.annotate(f"{b:+.2f}°", (b, 1.0), xycoords=("data", "axes fraction"), xytext=(0, 9),
                    textcoords="offset points", ha="center", va="bottom", fontsize=7, color="magenta")
        ax.plot([b], [1.0], marker="v", color="magenta", ms=6, transform=ax.get_xaxis_transform(),
                clip_on=False, zorder=4)
    ax.set_xlim(*xlim)
    ax.set_ylim(extent[2], extent[3])
    ax.xaxis.set_major_locator(MultipleLocator(10))
    ax.yaxis.set_major_locator(MultipleLocator(10))
    ax.set_xlabel("β (deg)")
    ax.set_ylabel("γ (deg)")
    w = grid.wrench
    ax.set_title(title or f"κ at z = {1e3 * grid.z:g} mm", fontsize=9, pad=20)
    notes = [note if values is not None else
             f"W_M = [{', '.join(f'{v:g}' for v in w[:3])}] N, [{', '.join(f'{v:g}' for v in w[3:])}] N·m; "
             f"κ colour: log scale",
             f"grey hatch: {len(cells)} of {unreachable.size} grid poses out of reach"
             + (f"; {int(other_nan.sum())} singular (white)" if other_nan.any() else "")
             + ("; singular β outside the grid: " + _pm(outside) if outside else "")]
    ax.text(0.0, -0.14, "\n".join(notes), transform=ax.transAxes, fontsize=7, va="top")
    handles = ax.get_legend_handles_labels()[0] if shown else []
    if len(cells):                                  # no entry for what the map does not show
        handles.append(mpatches.Patch(facecolor="0.8", edgecolor="0.3", hatch="////", label="out of reach"))
    if handles:                                     # under the notes, off the data
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.27), ncol=len(handles),
                  fontsize=7, frameon=False, borderaxespad=0.0)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def frequency_map(grid, frequency, path: str | Path, title: str, note: str) -> Path:
    """The lowest natural frequency (Hz) ``(nb, ng)`` over the (β, γ) grid of ``grid`` (an
    :class:`~pmstiff.machines.upr_pru.workspace.OrientationGrid` for reach and singular lines), by
    the rules of :func:`kappa_map` on a linear colour scale; ``note``: the line under the plot."""
    return kappa_map(grid, path, title, values=frequency, label="lowest natural frequency (Hz)", note=note)


def task_kappa_map(machine: str, axes, a, b, kappa, centre_cli: dict, wrench, path: str | Path) -> Path:
    """κ over two task coordinates of any machine, the figure or the data by ``path``'s suffix.

    Args:
        axes: the two coordinate names; a, b: their values (SI: m or rad); kappa ``(na, nb)`` J⁻¹.
        centre_cli: every task coordinate at the map's centre (mm, deg). wrench: W_M (N, N·m).
        path: ``.png``/``.pdf``/``.svg`` (figure, log colour scale), ``.csv`` or ``.npz`` (data).

    Raises:
        InputError: another suffix.
    """
    path = Path(path)
    unit = {k: ("deg" if k.startswith("r") else "mm") for k in axes}
    to_cli = {k: (np.degrees if unit[k] == "deg" else (lambda v: 1e3 * np.asarray(v))) for k in axes}
    ca, cb = to_cli[axes[0]](a), to_cli[axes[1]](b)
    suffix = path.suffix.lower()
    if suffix not in MACHINE_MAP_EXTENSIONS:
        raise InputError(f"--out {str(path)!r}: expected {', '.join(MACHINE_MAP_EXTENSIONS)} for a machine map")
    with atomic_path(path) as tmp:
        if suffix == ".csv":
            A, B = np.meshgrid(ca, cb, indexing="ij")
            header = f"{axes[0]}_{unit[axes[0]]},{axes[1]}_{unit[axes[1]]},kappa_per_J"
            np.savetxt(tmp, np.column_stack([A.ravel(), B.ravel(), kappa.ravel()]), delimiter=",",
                       header=f"{machine}: kappa (nan: does not assemble or singular)\n{header}",
                       fmt=["%.10g", "%.10g", "%.17g"])
        elif suffix == ".npz":
            with open(tmp, "wb") as f:
                np.savez(f, **{f"{axes[0]}_{unit[axes[0]]}": ca, f"{axes[1]}_{unit[axes[1]]}": cb,
                               "kappa_per_J": kappa, "wrench_N_Nm": np.asarray(wrench)})
        else:
            plt = agg_pyplot()
            fig = task_map_figure(machine, axes, ca, cb, kappa, centre_cli, wrench)
            fig.savefig(tmp, format=suffix[1:])
            plt.close(fig)
    return path


def task_map_figure(machine: str, axes, ca, cb, kappa, centre_cli: dict, wrench):
    """The figure of :func:`task_kappa_map` (``ca``, ``cb``: the axes' values in mm | deg): κ on a log
    colour scale with the ticks of every map (:func:`log_colour_bar`). Close it with ``plt.close``."""
    import matplotlib  # deferred: matplotlib
    plt = agg_pyplot()
    unit = {k: ("deg" if k.startswith("r") else "mm") for k in axes}
    fig, ax = plt.subplots(figsize=(5.6, 4.4), dpi=110)
    finite = kappa[np.isfinite(kappa)]
    lo, hi = float(finite.min()), float(finite.max())
    norm = matplotlib.colors.LogNorm(lo, hi if hi > lo else lo * 1.001)
    mesh = ax.pcolormesh(ca, cb, kappa.T, shading="nearest", cmap="viridis", norm=norm)
    bar = fig.colorbar(mesh, ax=ax, label="κ (J⁻¹), log scale")
    log_colour_bar(bar, norm.vmin, norm.vmax)
    ax.set_facecolor("0.85")                      # NaN cells: grey (no assembly or singular)
    ax.set_xlabel(f"{axes[0]} ({unit[axes[0]]})")
    ax.set_ylabel(f"{axes[1]} ({unit[axes[1]]})")
    fixed = ", ".join(f"{k} = {v:.4g} {'deg' if k.startswith('r') else 'mm'}"
                      for k, v in centre_cli.items() if k not in axes)
    load = ", ".join(f"{v:g}" for v in np.asarray(wrench))
    ax.set_title(f"{machine}: κ" + (f", {fixed}" if fixed else "")
                 + f"\nW_M = ({load}) (N, N·m); grey: no assembly or singular", fontsize=8)
    fig.tight_layout()
    return fig


def load_deflection(title: str, load_label: str, curves: dict, path: str | Path) -> Path:
    """A load–deflection figure: ``curves`` ``{label: (load factors (n,), |δt| (n,) mm)}`` (a label
    starting with "linear" is drawn dashed), load factors on x as multiples of ``load_label``."""
    plt = agg_pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for label, (s, d) in curves.items():
        style = {"ls": "--", "color": "0.4"} if label.startswith("linear") else {"marker": "o", "ms": 3}
        ax.plot(np.asarray(d, float), np.asarray(s, float), label=label, **style)
    ax.set_xlabel("platform translation |δt| at o (mm)")
    ax.set_ylabel(f"load factor (× {load_label})")
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def measured_predicted(title: str, measured, before, after, path: str | Path) -> Path:
    """Measured against predicted target displacements, one panel per target: ``measured``, ``before`` (the
    described model) and ``after`` (the fitted one), each ``(N, T, 3)`` in mm, base axes; a point per record
    and component, on the diagonal when the model predicts the measurement."""
    m, b, a = (np.asarray(x, float) for x in (measured, before, after))
    T = m.shape[1]
    plt = agg_pyplot()
    fig, axes = plt.subplots(1, T, figsize=(3.4 * T + 0.6, 3.6), squeeze=False)
    lim = float(max(np.abs(m).max(), np.abs(b).max(), np.abs(a).max())) * 1.05 or 1.0
    for t, ax in enumerate(axes[0]):
        ax.plot([-lim, lim], [-lim, lim], color="0.6", lw=0.8)
        ax.scatter(m[:, t].ravel(), b[:, t].ravel(), s=10, facecolors="none", edgecolors="0.5", label="described")
        ax.scatter(m[:, t].ravel(), a[:, t].ravel(), s=8, color="C0", label="fitted")
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("measured (mm)")
        ax.set_title(f"target {t + 1}", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("predicted (mm)")
    axes[0][0].legend(fontsize=7, loc="upper left")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return Path(path)


def path_errors(title: str, curves: dict, path: str | Path) -> Path:
    """The tool's error along a path (``pmstiff path --plot``): ``curves`` ``{label: (N,) mm}`` against the
    point index, on a log axis (zeros drawn at the axis floor)."""
    plt = agg_pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    values = [np.abs(np.asarray(v, float)) for v in curves.values()]
    finite = np.concatenate([v[np.isfinite(v) & (v > 0)] for v in values] or [np.ones(1)])
    floor = float(finite.min()) / 10 if finite.size else 1e-12
    for label, v in zip(curves, values):
        ax.semilogy(np.arange(len(v)), np.maximum(v, floor), marker="o", ms=3, label=label)
    ax.set_xlabel("path point")
    ax.set_ylabel("tool error (mm)")
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return Path(path)
