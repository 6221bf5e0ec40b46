#!/usr/bin/env python
"""Regenerate the gallery's pictures (docs/gallery/<machine>.png) and, when the engine computes
stiffness, its κ maps (docs/gallery/<machine>_kappa.png) and maps of its lowest natural frequency
(docs/gallery/<machine>_frequency.png).

Pictures: each machine's URDF visuals at its home configuration, drawn by Pinocchio's meshcat
visualizer (server on 127.0.0.1, stopped at the end) and rendered by headless Chromium
(pmstiff.view.stills.render_png). κ maps: κ = 1/(Wᵀ·C_M·W) for W a 1 kN force along −z at the platform
frame's origin, over two task coordinates, the others at home. Frequency maps: the lowest natural
frequency (``Mechanism.modes``, actuators locked, the generators' assumed masses: steel members, a steel
plate platform) on a coarse 9 × 9 grid of the same coordinates.

    PYTHONPATH=src python scripts/gallery_figures.py [--out docs/gallery] [--only NAME ...] [--no-maps]
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
import sys
import tempfile
from pathlib import Path

import numpy as np

from pmstiff.machines import gallery

#: camera direction (target → camera) per machine: the default one hides a leg behind another
VIEW = {"delta": (1.0, -1.4, 0.35), "exechon": (0.9, -1.5, 0.6)}
#: κ map axes: two task coordinates and their half ranges about home (m | rad), grid size
MAPS = {"2upr-2pru": ("ry", "rx", 0.6, 0.6), "6-ups": ("x", "y", 0.5, 0.5), "3-rps": ("rx", "ry", 0.5, 0.5),
        "3-prs": ("rx", "ry", 0.5, 0.5), "tricept": ("x", "y", 0.3, 0.3), "exechon": ("rx", "ry", 0.4, 0.4),
        "delta": ("x", "y", 0.4, 0.4)}
WRENCH = np.array([0.0, 0.0, -1000.0, 0.0, 0.0, 0.0])
GRID = 21
FREQUENCY_GRID = 9          # coarse: one eigen solve per pose


def picture(name: str, png: Path) -> Path:
    """Render machine ``name`` at home into ``png`` (meshcat + headless Chromium)."""
    import meshcat
    import pinocchio as pin
    from pinocchio.visualize import MeshcatVisualizer

    from pmstiff.view.paper import Server
    from pmstiff.view.scene import set_camera, visual_points
    from pmstiff.view.stills import render_png

    urdf_text, _ = gallery.files(name)
    m = gallery.build(name)
    visual = pin.buildGeomFromUrdfString(m.model, urdf_text, pin.GeometryType.VISUAL)
    server = Server()
    try:
        with contextlib.redirect_stdout(io.StringIO()):             # meshcat prints its URL
            vis = meshcat.Visualizer(zmq_url=server.zmq_url)
            viz = MeshcatVisualizer(m.model, visual, visual)
            viz.initViewer(viewer=vis)
            viz.loadViewerModel()
        viz.display(m.home)
        vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
        vis["/Background"].set_property("bottom_color", [0.80, 0.85, 0.90])
        vis["/Grid"].set_property("visible", False)
        set_camera(vis, visual_points(viz), direction=VIEW.get(name, (1.0, -1.25, 0.55)))
        page = vis.static_html().replace("</body>", "<style>.dg{display:none}</style></body>", 1)
        with tempfile.TemporaryDirectory(prefix="pmstiff-gallery-") as tmp:
            html = Path(tmp) / f"{name}.html"
            html.write_text(page, encoding="utf-8")
            return render_png(html, png)
    finally:
        server.close()


def _task_grid(name: str, value, n: int):
    """(home, a, b, va, vb, values ``(n, n)`` with rows along b) of ``value(m, q)`` over two task
    coordinates about home (the others at home); NaN where it does not assemble or ``value`` raises."""
    from pmstiff.errors import PmStiffError

    m, mod = gallery.build(name), gallery.machine(name)
    home = mod.home_task(mod.Params())
    a, b, ha, hb = MAPS[name]
    va, vb = home[a] + np.linspace(-ha, ha, n), home[b] + np.linspace(-hb, hb, n)
    values = np.full((n, n), np.nan)
    q0 = m.home
    for i, x in enumerate(va):
        q = q0
        for j, y in enumerate(vb):
            try:
                q = m.assemble(task={**home, a: float(x), b: float(y)}, q0=q)
                values[j, i] = value(m, q)
            except PmStiffError:
                q = q0
    return home, a, b, va, vb, values


def _draw_map(name: str, grid, png: Path, label: str, what: str) -> Path:
    """The figure of :func:`_task_grid`'s values (log colour scale when they span more than 5×)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    home, a, b, va, vb, values = grid
    angle = {k: k.startswith("r") for k in (a, b)}
    sx, sy = (np.degrees if angle[a] else (lambda v: 1e3 * v)), (np.degrees if angle[b] else (lambda v: 1e3 * v))
    fig, ax = plt.subplots(figsize=(5.2, 4.2), dpi=110)
    lo, hi = np.nanmin(values), np.nanmax(values)
    norm = matplotlib.colors.LogNorm(lo, hi) if hi > 5 * lo else None       # a peaked map stays readable
    mesh = ax.pcolormesh(sx(va), sy(vb), values, shading="nearest", cmap="viridis", norm=norm)
    fig.colorbar(mesh, ax=ax, label=label)
    ax.set_xlabel(f"{a} ({'deg' if angle[a] else 'mm'})")
    ax.set_ylabel(f"{b} ({'deg' if angle[b] else 'mm'})")
    fixed = ", ".join(f"{k} = {np.degrees(v):.4g}°" if k.startswith("r") else f"{k} = {1e3 * v:.4g} mm"
                      for k, v in home.items() if k not in (a, b))
    ax.set_title(f"{name}: {what}, {fixed}", fontsize=9)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png)
    plt.close(fig)
    return png


def kappa_map(name: str, png: Path) -> Path:
    """κ over two task coordinates about home (the others at home); unreachable or singular: blank."""
    grid = _task_grid(name, lambda m, q: m.stiffness_index(q, WRENCH), GRID)
    return _draw_map(name, grid, png, "κ (J⁻¹), 1 kN along −z", "κ map")


def frequency_map(name: str, png: Path) -> Path:
    """The lowest natural frequency (Hz, actuators locked, the generator's assumed masses) on a coarse
    grid of the κ map's two task coordinates; unreachable, singular or without a mode: blank. The
    light-member model (``elements=0``): the platform's lowest mode, the members' mass on their ends
    (their own modes, below the platform's on the 6-UPS: docs/loads.md section 7)."""
    grid = _task_grid(name, lambda m, q: m.modes(q, 1, elements=0).frequencies[0], FREQUENCY_GRID)
    return _draw_map(name, grid, png, "lowest natural frequency (Hz)", "lowest natural frequency")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/gallery")
    ap.add_argument("--only", nargs="*", choices=gallery.names())
    ap.add_argument("--no-maps", action="store_true")
    ap.add_argument("--no-pictures", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out)
    maps = not args.no_maps and importlib.util.find_spec("pmstiff.core.stiffness.cartesian") is not None
    if not args.no_maps and not maps:
        print("κ maps skipped: the engine's stiffness (pmstiff.core.stiffness.cartesian) is not available", file=sys.stderr)
    for name in args.only or gallery.names():
        if not args.no_pictures:
            print(picture(name, out / f"{name}.png"))
        if maps:
            print(kappa_map(name, out / f"{name}_kappa.png"))
            print(frequency_map(name, out / f"{name}_frequency.png"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
