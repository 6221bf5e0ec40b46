#!/usr/bin/env python
"""Regenerate the gallery's pictures (docs/gallery/<machine>.png) and, when the engine computes
stiffness, its κ maps (docs/gallery/<machine>_kappa.png).

Pictures: each machine's URDF visuals at its home configuration, drawn by Pinocchio's meshcat
visualizer (server on 127.0.0.1, stopped at the end) and rendered by headless Chromium
(pmstiff.view.stills.render_png). κ maps: κ = 1/(Wᵀ·C_M·W) for W a 1 kN force along −z at the platform
frame's origin, over two task coordinates, the others at home.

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


def kappa_map(name: str, png: Path) -> Path:
    """κ over two task coordinates about home (the others at home); unreachable or singular: blank."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pmstiff.errors import PmStiffError

    m, mod = gallery.build(name), gallery.machine(name)
    home = mod.home_task(mod.Params())
    a, b, ha, hb = MAPS[name]
    va, vb = home[a] + np.linspace(-ha, ha, GRID), home[b] + np.linspace(-hb, hb, GRID)
    kappa = np.full((GRID, GRID), np.nan)
    q0 = m.home
    for i, x in enumerate(va):
        q = q0
        for j, y in enumerate(vb):
            try:
                q = m.assemble(task={**home, a: float(x), b: float(y)}, q0=q)
                kappa[j, i] = m.stiffness_index(q, WRENCH)
            except PmStiffError:
                q = q0
    angle = {k: k.startswith("r") for k in (a, b)}
    sx, sy = (np.degrees if angle[a] else (lambda v: 1e3 * v)), (np.degrees if angle[b] else (lambda v: 1e3 * v))
    fig, ax = plt.subplots(figsize=(5.2, 4.2), dpi=110)
    lo, hi = np.nanmin(kappa), np.nanmax(kappa)
    norm = matplotlib.colors.LogNorm(lo, hi) if hi > 5 * lo else None       # a peaked map stays readable
    mesh = ax.pcolormesh(sx(va), sy(vb), kappa, shading="nearest", cmap="viridis", norm=norm)
    fig.colorbar(mesh, ax=ax, label="κ (J⁻¹), 1 kN along −z")
    ax.set_xlabel(f"{a} ({'deg' if angle[a] else 'mm'})")
    ax.set_ylabel(f"{b} ({'deg' if angle[b] else 'mm'})")
    fixed = ", ".join(f"{k} = {np.degrees(v):.4g}°" if k.startswith("r") else f"{k} = {1e3 * v:.4g} mm"
                      for k, v in home.items() if k not in (a, b))
    ax.set_title(f"{name}: κ map, {fixed}", fontsize=9)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png)
    plt.close(fig)
    return png


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/gallery")
    ap.add_argument("--only", nargs="*", choices=gallery.names())
    ap.add_argument("--no-maps", action="store_true")
    ap.add_argument("--no-pictures", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out)
    maps = not args.no_maps and importlib.util.find_spec("pmstiff.core.stiffness") is not None
    if not args.no_maps and not maps:
        print("κ maps skipped: the engine's stiffness (pmstiff.core.stiffness) is not available", file=sys.stderr)
    for name in args.only or gallery.names():
        if not args.no_pictures:
            print(picture(name, out / f"{name}.png"))
        if maps:
            print(kappa_map(name, out / f"{name}_kappa.png"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
