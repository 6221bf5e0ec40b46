"""A natural mode of any described machine, animated in meshcat: ``pmstiff view --mode K``.

The mode's motion (:func:`pmstiff.core.modes.natural.mode_motion`: joints, members' and compliant joints'
deflections of its mass-normalised shape) is a first-order displacement field u(X), as a deflection
under a load is (:mod:`pmstiff.core.loads.deformed`). Every drawn point swings as X + s(t)·u(X) with
s(t) = scale·sin(2πt/T), one cycle drawn in ``frames`` key frames and played slowed to ``period``
seconds. meshcat animates poses, not vertices, so each drawn piece is a rigid object whose pose
keeps it on the field:

- a joint is a sphere at X + s·u(X);
- a rigid link or a piece of a member's deflected centre line is a tube of unit length along its
  x axis, placed at its first end, turned towards its second and stretched to their distance;
- the platform's points move by δ + δθ × (X − o): the map I + s·[δθ]× is a turn by atan(s·|δθ|)
  about δθ with a stretch √(1 + s²·|δθ|²) across it, a pose and a scale of a node.

The still of the page (not playing) shows the mode at its peak, s = scale.
"""

from __future__ import annotations

import re

import numpy as np

from ..core.loads.deformed import auto_scale, check_scale, deformed_mechanism
from ..core.modes.natural import mode_motion
from ..errors import InputError
from .mechanism import COLOURS, draw_base, draw_state, stretch_note, title
from .scene import draw_legend, set_background, set_camera, translation_matrix, tube_geometry
from .session import Viewer, start_viewer

__all__ = ["animate", "peak_matrix", "segment_matrix", "normal_to", "set_pose"]

STATIONS = 9              # points per member's centre line (8 tube pieces)


def segment_matrix(a, b, ref) -> np.ndarray:
    """``(4, 4)`` pose·scale of a unit tube along x so that it runs from ``a`` to ``b`` (m); its y
    axis is ``ref`` made normal to the segment (``ref`` fixed per piece: no flip between frames)."""
    d = np.asarray(b, float) - np.asarray(a, float)
    L = float(np.linalg.norm(d))
    e = d / L
    n = np.asarray(ref, float) - (ref @ e) * e
    n /= np.linalg.norm(n)
    T = translation_matrix(a)
    T[:3, :3] = np.column_stack([e * L, n, np.cross(e, n)])
    return T


def normal_to(d) -> np.ndarray:
    """A unit vector normal to ``d``."""
    d = np.asarray(d, float)
    t = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 * np.linalg.norm(d) else [1.0, 0.0, 0.0])
    return t / np.linalg.norm(t)


def peak_matrix(o, D, s: float) -> tuple[np.ndarray, np.ndarray]:
    """(parent ``(4, 4)``, child ``(4, 4)``): the two nodes whose product maps a platform point
    ``o + v`` to ``o + s·δ + (I + s·[δθ]×)·v`` (``D`` = (δ, δθ) at o), the parent a pose and a
    scale (c, c, 1), c = √(1 + s²·|δθ|²), in axes whose z is δθ."""
    D = np.asarray(D, float)
    w = np.linalg.norm(D[3:])
    e = D[3:] / w if w > 0 else np.array([0.0, 0.0, 1.0])
    n = normal_to(e)
    Q = np.column_stack([n, np.cross(e, n), e])
    a = s * w
    ang = np.arctan(a)
    K = np.cross(np.eye(3), e)                                  # [e]×
    R = np.eye(3) + np.sin(ang) * K + (1 - np.cos(ang)) * K @ K
    parent = translation_matrix(np.asarray(o, float) + s * D[:3])
    parent[:3, :3] = R @ Q @ np.diag([np.hypot(1.0, a), np.hypot(1.0, a), 1.0])
    child = np.eye(4)
    child[:3, :3] = Q.T
    return parent, child


def animate(mech, q, mode: int, scale: float | None = None, html=None, open_browser: bool = False,
            frames: int = 24, period: float = 2.0, play: bool = True, direction=None) -> Viewer:
    """Animate natural mode ``mode`` (1: the lowest) of ``mech`` at ``q`` in meshcat.

    Args:
        mech: a :class:`pmstiff.Mechanism` with elastic and mass data.
        q: ``(nq,)`` an assembled configuration.
        mode: which mode, 1-based, ascending frequency.
        scale: the peak magnification of the mass-normalised shape (√kg); ``None``: automatic
            (:func:`pmstiff.core.loads.deformed.auto_scale`: the largest motion about 10 % of the machine).
        html: write the self-contained page (animation included) and stop the server.
        frames: key frames per cycle (>= 4). period: the drawn cycle (s; the real one is 1/f).
        play: start playing (False: the page shows the peak, for stills).
        direction: ``(3,)`` camera direction, target → camera (base axes).

    Returns:
        the :class:`pmstiff.view.session.Viewer` (live unless ``html``); ``info`` holds ``frequency``
        (Hz), ``shape`` (the :class:`~pmstiff.core.loads.deformed.DeformedMechanism` at the peak),
        ``unit`` (at scale 1), ``s`` (each frame's magnification), ``modes``.

    Raises:
        InputError: ``mode`` not a whole number >= 1, more modes than have mass, bad ``scale``,
            ``frames`` or ``period``. SingularPoseError: from :meth:`pmstiff.Mechanism.modes`.
    """
    if isinstance(mode, bool) or not isinstance(mode, (int, np.integer)) or mode < 1:
        raise InputError(f"mode = {mode!r}: expected a whole number >= 1 (1: the lowest natural mode)")
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 4:
        raise InputError(f"frames = {frames!r}: expected a whole number >= 4 of key frames per cycle")
    if not (isinstance(period, (int, float)) and np.isfinite(period) and period > 0):
        raise InputError(f"period = {period!r}: expected a drawn cycle time > 0 (s)")
    q = mech.check_q(q)
    try:
        modes = mech.modes(q, int(mode))
    except InputError as exc:
        if str(exc).startswith("count = "):                  # name the argument the user gave
            text = re.sub(r"expected count <= (\d+)", r"expected a mode from 1 to \1", str(exc).split(": ", 1)[1])
            raise InputError(f"mode = {mode}: {text}") from None
        raise
    sol = mode_motion(mech, q, modes, int(mode) - 1)
    # auto_scale measures the field of the given solution once its "wrench" has max |component| 1.
    scale = auto_scale(mech, q, np.eye(6)[0], solution=sol) if scale is None else check_scale(scale)
    unit = deformed_mechanism(mech, q, None, 1.0, STATIONS, solution=sol)
    peak = deformed_mechanism(mech, q, None, scale, STATIONS, solution=sol)     # refuses a non-finite drawing
    f = float(modes.frequencies[mode - 1])
    heading = title(mech, q)
    s = scale * np.sin(2 * np.pi * np.arange(frames + 1) / frames)
    return start_viewer(lambda vis, mg: _draw(vis, mg, unit, peak, s, heading, mode, f, modes, frames / period,
                                              play, direction), html, open_browser)


def _pieces(unit):
    """(name, (a0, b0), (ua, ub), kind) of every tube piece: rigid links and members' centre lines."""
    out = []
    for k, (seg0, seg1) in enumerate(zip(unit.links0, unit.links1)):
        out.append((f"links/{k}", seg0, seg1 - seg0, "link"))
    for name in unit.members:
        P0, P1 = unit.members0[name], unit.members1[name]
        for k in range(len(P0) - 1):
            out.append((f"members/{name}/{k}", P0[k:k + 2], (P1 - P0)[k:k + 2], "member"))
    return out


def _draw(vis, mg, unit, peak, s, heading, mode, f, modes, fps, play, direction) -> dict:
    import meshcat.animation as ma  # deferred: meshcat
    set_background(vis)
    size = unit.size
    draw_state(vis["pmstiff/undeformed"], mg, unit, True)
    draw_base(vis, mg, unit)
    node, anim = vis["pmstiff/mode"], ma.Animation(default_framerate=fps)
    r_link, r_member, r_joint = 0.006 * size, 0.009 * size, 0.016 * size
    smax = float(np.abs(s).max())
    for name, (a0, b0), (ua, ub), kind in _pieces(unit):
        ref = normal_to(b0 - a0)
        r = r_member if kind == "member" else r_link
        node[name].set_object(tube_geometry(mg, np.array([[0.0, 0, 0], [1.0, 0, 0]]), r, 8),
                              mg.MeshPhongMaterial(color=COLOURS[kind]))
        node[name].set_transform(segment_matrix(a0 + smax * ua, b0 + smax * ub, ref))
        for k, sk in enumerate(s):
            T = segment_matrix(a0 + sk * ua, b0 + sk * ub, ref)
            with anim.at_frame(vis, k) as frame:
                set_pose(frame["pmstiff/mode"][name], T)
    drawn = []
    for X0, X1 in zip(unit.joints0, unit.joints1):
        if any(np.linalg.norm(X0 - d) <= 1e-3 * r_joint for d in drawn):
            continue                                 # U and S joints: one sphere per point
        drawn.append(X0)
        path = f"joints/{len(drawn)}"
        node[path].set_object(mg.Sphere(r_joint), mg.MeshPhongMaterial(color=COLOURS["joint"]))
        node[path].set_transform(translation_matrix(X0 + smax * (X1 - X0)))
        for k, sk in enumerate(s):
            with anim.at_frame(vis, k) as frame:
                frame["pmstiff/mode"][path].set_transform(translation_matrix(X0 + sk * (X1 - X0)))
    if len(unit.platform_faces):
        o = unit.origin
        node["platform/mesh"].set_object(mg.TriangularMeshGeometry(unit.platform0 - o, unit.platform_faces),
                                         mg.MeshPhongMaterial(color=COLOURS["platform"]))
        parent, child = peak_matrix(o, unit.D, smax)
        node["platform/mesh"].set_transform(child)
        node["platform"].set_transform(parent)
        for k, sk in enumerate(s):
            with anim.at_frame(vis, k) as frame:
                set_pose(frame["pmstiff/mode/platform"], peak_matrix(o, unit.D, sk)[0])
    vis.set_animation(anim, play=play, repetitions=1000)
    pts = [unit.joints0, unit.frames0, *unit.members0.values(), peak.joints1, peak.frames1,
           2 * unit.joints0 - peak.joints1, 2 * unit.frames0 - peak.frames1]
    view = set_camera(vis, np.vstack(pts), direction=(1.0, -1.25, 0.55) if direction is None else direction,
                      offset=(0.12, 0.2))
    D = smax * unit.D
    legend = [heading, f"mode {mode}: {f:.5g} Hz (period {1e3 / f:.4g} ms), "
              f"drawn slowed to {(len(s) - 1) / fps:g} s a cycle",
              f"× {smax:g}: the mass-normalised shape (joint motions, member and joint deflections), first order",
              f"at the peak |δ| = {1e3 * np.linalg.norm(D[:3]):.4g} mm, |δθ| = {np.linalg.norm(D[3:]):.4g} rad at o",
              "ghost: the machine at rest; red: flexible members; grey: rigid links; orange: platform"]
    note = stretch_note(smax * float(np.linalg.norm(unit.body_twist[:, 3:], axis=-1).max()), smax,
                        f"{heading}, mode {mode}")
    if note:
        legend.append(note)
    draw_legend(vis, mg, legend, view)
    return dict(legend=legend, title=f"{heading}, mode {mode}", camera=view, scale=smax, frequency=f, modes=modes,
                shape=peak, unit=unit, s=s, fps=fps)


def set_pose(frame, T: np.ndarray) -> None:
    """Key frame of a node's pose and scale from a ``(4, 4)`` rotation·scale matrix (columns' norms)."""
    S = np.linalg.norm(T[:3, :3], axis=0)
    R = np.eye(4)
    R[:3, :3] = T[:3, :3] / S
    R[:3, 3] = T[:3, 3]
    frame.set_transform(R)
    frame.set_property("scale", "vector3", [float(v) for v in S])
