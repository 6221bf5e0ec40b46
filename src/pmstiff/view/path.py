"""The machine along a tool path, animated in meshcat: ``pmstiff view --machine ... --path path.csv``.

One key frame per path point: the machine at that point's nominal configuration, deformed under that
point's wrench (at the tool, carried to o) with every drawn point at X + scale·u(X)
(:func:`pmstiff.core.loads.deformed.deformed_mechanism`, as ``pmstiff view --machine`` draws one pose). meshcat
animates poses, so each rigid link, piece of a member's centre line and edge of the platform's hull is a
unit tube placed and stretched between its two drawn ends each frame (:func:`pmstiff.view.modes.segment_matrix`),
each joint a sphere moved to its drawn point. Two polylines stay on the page: the nominal tool trace
(``position`` of :class:`pmstiff.core.machining.path.PathError`) and the loaded one magnified like the machine,
position + scale·translation (the linear ``path_error``).
"""

from __future__ import annotations

import numpy as np

from ..core.loads.deformed import auto_scale, check_scale, deformed_mechanism
from ..core.spatial.screws import shift_wrench
from ..errors import InputError
from .mechanism import COLOURS, draw_base
from .modes import normal_to, segment_matrix, set_pose
from .scene import draw_legend, set_background, set_camera, translation_matrix, tube_geometry
from .session import Viewer, start_viewer

__all__ = ["animate_path"]

STATIONS = 9              # points per member's centre line (8 tube pieces)
TRACE_COLOURS = dict(nominal=0x2060C0, loaded=0xC02020)


def animate_path(mech, path, wrenches=None, scale: float | None = None, html=None, open_browser: bool = False,
                 fps: float = 8.0, play: bool = True, direction=None) -> Viewer:
    """Animate ``mech`` along ``path`` under ``wrenches`` at the tool, deformation magnified by ``scale``.

    Args:
        mech: a :class:`pmstiff.Mechanism` with elastic data (its YAML ``tool``, else o, is the tool).
        path, wrenches: as :meth:`pmstiff.Mechanism.path_error` (m, rad; N, N·m at the tool, base axes).
        scale: the magnification; ``None``: automatic (:func:`pmstiff.core.loads.deformed.auto_scale` at the point
            of the largest tool error).
        html: write the self-contained page (animation included) and stop the server.
        fps: path points per second of the animation. play: start playing (False: the first point).
        direction: ``(3,)`` camera direction, target → camera (base axes).

    Returns:
        the :class:`pmstiff.view.session.Viewer`; ``info`` holds ``error`` (the
        :class:`pmstiff.core.machining.path.PathError`), ``scale``, ``nominal`` and ``loaded`` ``(N, 3)`` (the traces, m),
        ``camera``, ``legend``.

    Raises:
        InputError: as :meth:`pmstiff.Mechanism.path_error`; bad ``scale`` or ``fps``; a path of one point.
        UnreachablePoseError: a path point out of reach.
    """
    if not (isinstance(fps, (int, float)) and not isinstance(fps, bool) and np.isfinite(fps) and fps > 0):
        raise InputError(f"fps = {fps!r}: expected path points per second > 0")
    e = mech.path_error(path, wrenches)
    n = len(e.q)
    if n < 2:
        raise InputError(f"path of {n} point: expected at least 2 points to animate")
    origins = np.array([mech.placement(q, mech.platform_frame).translation for q in e.q])
    w_o = shift_wrench(e.wrench, -(e.position - origins))
    worst = int(np.argmax(np.linalg.norm(e.translation, axis=1)))
    scale = auto_scale(mech, e.q[worst], w_o[worst]) if scale is None else check_scale(scale)
    shapes = [deformed_mechanism(mech, q, w, scale, STATIONS) for q, w in zip(e.q, w_o)]
    nominal, loaded = e.position, e.position + scale * e.translation
    return start_viewer(lambda vis, mg: _draw(vis, mg, mech, e, shapes, scale, nominal, loaded, fps, play,
                                              direction), html, open_browser)


def _pieces(dm) -> list:
    """(name, (a, b) drawn ends, kind) of every tube of a deformed shape (the same list for every point)."""
    out = [(f"links/{k}", seg, "link") for k, seg in enumerate(dm.links1)]
    for name in dm.members:
        P = dm.members1[name]
        out += [(f"members/{name}/{k}", P[k:k + 2], "member") for k in range(len(P) - 1)]
    edges = sorted({tuple(sorted((int(f[i]), int(f[(i + 1) % 3])))) for f in dm.platform_faces for i in range(3)})
    out += [(f"platform/{k}", dm.platform1[[a, b]], "platform") for k, (a, b) in enumerate(edges)]
    return out


def _trace(mg, points: np.ndarray, colour: int):
    return mg.Line(mg.PointsGeometry(np.asarray(points, np.float32).T), mg.LineBasicMaterial(color=colour,
                                                                                            linewidth=2))


def _draw(vis, mg, mech, e, shapes, scale, nominal, loaded, fps, play, direction) -> dict:
    import meshcat.animation as ma  # deferred: meshcat
    set_background(vis)
    first = shapes[0]
    size = first.size
    draw_base(vis, mg, first)
    node, anim = vis["pmstiff/path"], ma.Animation(default_framerate=fps)
    radius = dict(link=0.006 * size, member=0.009 * size, platform=0.008 * size)
    frames = [_pieces(dm) for dm in shapes]
    for j, (name, (a, b), kind) in enumerate(frames[0]):
        ref = normal_to(b - a)
        node[name].set_object(tube_geometry(mg, np.array([[0.0, 0, 0], [1.0, 0, 0]]), radius[kind], 8),
                              mg.MeshPhongMaterial(color=COLOURS[kind]))
        node[name].set_transform(segment_matrix(a, b, ref))
        for k, pieces in enumerate(frames):
            a_k, b_k = pieces[j][1]
            with anim.at_frame(vis, k) as frame:
                set_pose(frame["pmstiff/path"][name], segment_matrix(a_k, b_k, ref))
    r_joint = 0.016 * size
    for j, X in enumerate(first.joints1):
        path = f"joints/{j}"
        node[path].set_object(mg.Sphere(r_joint), mg.MeshPhongMaterial(color=COLOURS["joint"]))
        node[path].set_transform(translation_matrix(X))
        for k, dm in enumerate(shapes):
            with anim.at_frame(vis, k) as frame:
                frame["pmstiff/path"][path].set_transform(translation_matrix(dm.joints1[j]))
    vis["pmstiff/trace/nominal"].set_object(_trace(mg, nominal, TRACE_COLOURS["nominal"]))
    vis["pmstiff/trace/loaded"].set_object(_trace(mg, loaded, TRACE_COLOURS["loaded"]))
    vis.set_animation(anim, play=play, repetitions=1000)
    pts = np.vstack([np.vstack([dm.joints1, dm.frames1, dm.joints0]) for dm in shapes] + [nominal, loaded])
    view = set_camera(vis, pts, direction=(1.0, -1.25, 0.55) if direction is None else direction,
                      offset=(0.12, 0.2))
    err = np.linalg.norm(e.translation, axis=1)
    legend = [f"{mech.name}: along a path of {len(e.q)} points, {fps:g} points/s",
              f"deformation × {scale:g} (first order, linear path_error at the tool)",
              f"tool error {1e3 * err.min():.4g}–{1e3 * err.max():.4g} mm (largest at point {int(err.argmax())})",
              "blue: the nominal tool trace; red: the loaded one (× the same scale)"]
    draw_legend(vis, mg, legend, view)
    return dict(legend=legend, camera=view, scale=scale, error=e, nominal=nominal, loaded=loaded, shapes=shapes)
