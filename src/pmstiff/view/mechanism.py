"""3-D view of any described machine, elastically deformed: ``pmstiff view --machine FILE.yaml``.

The scene comes from :func:`pmstiff.core.loads.deformed.deformed_mechanism` (every drawn point at
X + scale·u(X), u the first-order displacement field of :meth:`pmstiff.Mechanism.solve`):

- joints as small spheres at the joint origins, rigid links as tubes between consecutive joint
  (and frame) points of each body, flexible members as their deflected Timoshenko centre lines,
  the platform as the hull of its points, the base as the hull of the base joints;
- the undeformed mechanism as a ghost, the deformed one solid, the force and moment at o as
  arrows drawn over the scene, a legend naming the machine, the pose (mm, deg) and the scale;
- on request (``member_wrenches``, ``pmstiff view --member-wrenches``), each member's force and
  moment at its drawn ``to`` end: the wrench it carries, from the same solution.

The paper machine's view (:mod:`pmstiff.view.paper`) is this one with its own heading. It uses
:mod:`pmstiff.view.session` (``Viewer``, the server on 127.0.0.1, atomic pages),
:mod:`pmstiff.view.scene` (tubes, arrows, camera, legend) and :mod:`pmstiff.view.stills` (Chromium).
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np

from ..core.loads.deformed import DeformedMechanism, auto_scale, deformed_mechanism
from ..core.spatial.screws import check_wrench
from ..errors import InputError, PmStiffWarning
from .scene import draw_arrow, draw_legend, set_background, set_camera, translation_matrix, tube_geometry
from .session import start_viewer
from .stills import browser, render_png

__all__ = ["show", "scene", "title", "still", "draw_state", "draw_base", "stretch_note", "COLOURS"]

COLOURS = dict(platform=0xE07B22, member=0xC8102E, link=0x505860, joint=0xF0A030, base=0x8090A0,
               force=0xB22222, moment=0x1F4EB4, member_force=0x2E8B57, member_moment=0x8A2BE2)
_GHOST_COLOUR = {False: 0x73737F, True: 0x3373CC}          # ghost: grey; its platform: blue
_ANGLES = ("rx", "ry", "rz")


#: A drawn turn (rad, scale × a body's rotation) past which parts are drawn over 40 % longer and the
#: picture no longer shows the deformed shape: a PmStiffWarning. The automatic scale turns the
#: gallery's bodies by 0.01–0.15 rad, the 2UPR–2PRU's default 2000 at Table 2 case 3 by 0.7 rad.
LARGE_TURN = 1.0


def stretch_note(turn: float, scale: float, heading: str) -> str | None:
    """The legend's line on the drawn stretch (None under 0.05 rad); past :data:`LARGE_TURN` also a
    PmStiffWarning, so that a caller (``pmstiff view --scale``) hears of it outside the page."""
    if not turn > 0.05:                   # X + scale·u stretches a turned body by √(1 + turn²)
        return None
    longer = np.sqrt(1 + turn**2) - 1
    if turn > LARGE_TURN:
        drawn = f"up to {longer:.0%} longer" if longer < 1 else f"up to {1 + longer:.3g} times as long"
        warnings.warn(f"{heading}: at scale {scale:g} the largest drawn turn is {turn:.2g} rad, so parts are drawn "
                      f"{drawn} (a first-order field magnified); expected a smaller scale, "
                      f"under {LARGE_TURN / turn * scale:.3g} for turns under {LARGE_TURN:g} rad",
                      PmStiffWarning, stacklevel=6)     # the caller of show() or animate()
    return f"largest drawn turn {turn:.2g} rad: parts drawn up to {longer:.0%} longer (first order)"


def title(mech, q) -> str:
    """``"<machine>: z = 600 mm, ry = 10°, …"`` from the task coordinates (else the actuators)."""
    if mech.task is not None:
        values = mech.task_values(q)
        parts = [f"{k} = {_plain(np.degrees(v) if k in _ANGLES else 1e3 * v)}" + ("°" if k in _ANGLES else " mm")
                 for k, v in values.items()]
    else:
        model = mech.model
        parts = []
        for name, v in zip(mech.actuators, mech.actuator_values(q)):
            prismatic = model.joints[model.getJointId(name)].shortname().startswith("JointModelP")
            parts.append(f"{name} = {_plain(1e3 * v)} mm" if prismatic else f"{name} = {_plain(np.degrees(v))}°")
    return f"{mech.name}: " + ", ".join(parts)


def _plain(x: float) -> str:
    """A CLI number (mm | deg): 6 significant digits, assembly round-off (< 1e-6) shown as 0."""
    return f"{round(float(x), 6) + 0.0:.6g}"


def scene(mech, q, wrench, scale: float | None = None, n: int = 30) -> tuple[DeformedMechanism, np.ndarray]:
    """(the drawn geometry, the wrench ``(6,)``) of ``q`` under ``wrench``, ``scale=None``: automatic
    (:func:`pmstiff.core.loads.deformed.auto_scale`, the largest motion drawn at about 10 % of the machine).

    Raises:
        InputError: bad wrench or scale, a magnified geometry that is not finite.
        SingularPoseError: from :meth:`pmstiff.Mechanism.solve`.
    """
    w = np.asarray(check_wrench(wrench), float)
    if not np.abs(w).max() > 0:
        raise InputError("wrench is zero: expected a non-zero load to draw the deformed mechanism")
    sol = mech.solve(q, w)
    if scale is None:
        scale = auto_scale(mech, q, w, solution=sol)
    return deformed_mechanism(mech, q, w, scale, n, solution=sol), w


def _merged(parts):
    """One TriangularMeshGeometry of several tubes' (vertices, faces)."""
    import meshcat.geometry as mg  # deferred: meshcat
    verts, faces, base = [], [], 0
    for g in parts:
        verts.append(np.asarray(g.vertices, float))
        faces.append(np.asarray(g.faces, np.int64) + base)
        base += len(g.vertices)
    return mg.TriangularMeshGeometry(np.vstack(verts), np.vstack(faces))


def draw_state(node, mg, dm: DeformedMechanism, ghost: bool) -> None:
    """Draw the undeformed (``ghost``: translucent) or the deformed mechanism of ``dm`` under ``node``."""
    size = dm.size
    r_link, r_member, r_joint = 0.006 * size, 0.009 * size, 0.016 * size
    c = dm.origin

    def mat(key, ghost=ghost):
        if not ghost:
            return mg.MeshPhongMaterial(color=COLOURS[key])
        return mg.MeshPhongMaterial(color=_GHOST_COLOUR[key == "platform"], transparent=True,
                                    opacity=0.22 if key == "platform" else 0.25)

    links = dm.links0 if ghost else dm.links1
    if len(links):
        node["links"].set_object(_merged([tube_geometry(mg, seg - c, r_link, 8) for seg in links]), mat("link"))
        node["links"].set_transform(translation_matrix(c))
    for name in dm.members:
        line = (dm.members0 if ghost else dm.members1)[name]    # vertices relative to the tip (float32)
        node[f"members/{name}"].set_object(tube_geometry(mg, line - line[-1], r_member), mat("member"))
        node[f"members/{name}"].set_transform(translation_matrix(line[-1]))
    joints = dm.joints0 if ghost else dm.joints1
    drawn = []
    for p in joints:
        if any(np.linalg.norm(p - d) <= 1e-3 * r_joint for d in drawn):
            continue                                 # U and S joints: one sphere per point
        drawn.append(p)
        node[f"joints/{len(drawn)}"].set_object(mg.Sphere(r_joint), mat("joint"))
        node[f"joints/{len(drawn)}"].set_transform(translation_matrix(p))
    if len(dm.platform_faces):
        P = dm.platform0 if ghost else dm.platform1
        o = dm.origin if ghost else dm.origin1
        node["platform"].set_object(mg.TriangularMeshGeometry(P - o, dm.platform_faces), mat("platform"))
        node["platform"].set_transform(translation_matrix(o))


def draw_base(vis, mg, dm: DeformedMechanism) -> None:
    """The base as the translucent hull of its joints (``pmstiff/base``)."""
    if len(dm.base_faces):
        vis["pmstiff/base"].set_object(mg.TriangularMeshGeometry(dm.base0 - dm.origin, dm.base_faces),
                                       mg.MeshPhongMaterial(color=COLOURS["base"], transparent=True, opacity=0.5))
        vis["pmstiff/base"].set_transform(translation_matrix(dm.origin))


def _arrows(dm: DeformedMechanism, w, member_wrenches: bool):
    """(arrows ``[(key, start, vector, radius, colour, heads)]``, m per N, m per N·m): the load at
    the drawn o (pointing at it) and, if asked, each member's wrench at its drawn ``to`` end. One
    scale for every force and one for every moment: the largest gets 0.35 of the machine's size."""
    size, o1 = dm.size, dm.origin1
    carried = dm.member_wrenches if member_wrenches else {}
    forces = np.array([w[:3], *(v[:3] for v in carried.values())])
    moments = np.array([w[3:], *(v[3:] for v in carried.values())])
    per_N = 0.35 * size / max(np.linalg.norm(forces, axis=-1).max(), 1e-300)
    per_Nm = 0.35 * size / max(np.linalg.norm(moments, axis=-1).max(), 1e-300)
    r = 0.008 * size
    out = [("force", o1 - w[:3] * per_N, w[:3] * per_N, r, "force", 1),
           ("moment", o1, w[3:] * per_Nm, r, "moment", 2)]
    for name, wm in carried.items():
        tip = dm.members1[name][-1]
        out += [(f"members/{name}/force", tip, wm[:3] * per_N, 0.6 * r, "member_force", 1),
                (f"members/{name}/moment", tip, wm[3:] * per_Nm, 0.6 * r, "member_moment", 2)]
    return out, per_N, per_Nm


def _draw(vis, mg, dm: DeformedMechanism, w, heading: str, direction=None, member_wrenches: bool = False) -> dict:
    """Draw the ghost and the deformed mechanism, arrows, legend; returns the viewer's ``info``."""
    set_background(vis)
    size = dm.size
    for state in ("undeformed", "deformed"):
        draw_state(vis[f"pmstiff/{state}"], mg, dm, state == "undeformed")
    draw_base(vis, mg, dm)
    # Arrows over the scene; the framing ignores the scale.
    drawn, per_N, per_Nm = _arrows(dm, w, member_wrenches)
    arrows, tips = {}, [dm.joints0, dm.frames0, *dm.members0.values()]
    for key, start, vec, radius, colour, heads in drawn:
        if np.linalg.norm(vec) > 1e-6 * size:
            draw_arrow(vis[f"pmstiff/arrows/{key}"], mg, start, vec, np.linalg.norm(vec), radius,
                       COLOURS[colour], heads, on_top=True)
            arrows[key] = (start, start + vec)
            tips.append(np.array([start, start + vec]))
    view = set_camera(vis, np.vstack(tips), direction=(1.0, -1.25, 0.55) if direction is None else direction,
                      offset=(0.12, 0.2))                        # legend top left
    D, scaled = dm.D, w[:3].any() or member_wrenches
    legend = [heading, f"× {dm.scale:g}: displacements (joint motions, member and joint deflections), "
              "first order", "ghost: undeformed mechanism",
              f"|δ| = {1e3 * np.linalg.norm(D[:3]):.4g} mm, |δθ| = {np.linalg.norm(D[3:]):.4g} rad at o",
              f"dark red: F = ({', '.join(f'{v:g}' for v in w[:3])}) N",
              f"    arrow 1 m ≙ {1 / per_N:.4g} N" if scaled else "    F = 0: no arrow",
              f"blue: M = ({', '.join(f'{v:g}' for v in w[3:])}) N·m",
              f"    arrow 1 m ≙ {1 / per_Nm:.4g} N·m" if w[3:].any() or member_wrenches else "    M = 0: no arrow",
              "red: flexible members, deflected (Timoshenko); grey: rigid links; orange: platform"]
    if member_wrenches:
        legend.append("green / violet: force / moment each member carries, at its far (to) end")
    note = stretch_note(dm.scale * float(np.linalg.norm(dm.body_twist[:, 3:], axis=-1).max()), dm.scale, heading)
    if note:
        legend.append(note)
    draw_legend(vis, mg, legend, view)
    return dict(legend=legend, title=heading, camera=view, scale=dm.scale, D_M=D, shape=dm, arrows=arrows,
                force_m_per_N=per_N, moment_m_per_Nm=per_Nm)


def show(mech, q, wrench, scale: float | None = None, html: str | Path | None = None,
         open_browser: bool = False, direction=None, heading: str | None = None,
         member_wrenches: bool = False):
    """Draw configuration ``q`` of ``mech`` and its deformation under ``wrench`` in meshcat.

    Args:
        mech: a :class:`pmstiff.Mechanism` with elastic data and a platform frame.
        q: ``(nq,)`` an assembled configuration (e.g. ``mech.assemble(task={...})``).
        wrench: ``(6,)`` W = (F; M) at the platform frame's origin, base axes (N, N·m), not zero.
        scale: magnification of every displacement (>= 0); ``None``: automatic.
        html: write the self-contained page there (complete or absent) and stop the server.
        open_browser: open the viewer's URL in the default browser.
        direction: ``(3,)`` camera direction, target → camera (base axes); default (1, −1.25, 0.55).
        heading: the legend's first line and the page title; default :func:`title`.
        member_wrenches: also draw each member's force and moment (N, N·m) at its drawn ``to`` end
            (``member_wrenches`` of :class:`pmstiff.core.loads.deformed.DeformedMechanism`), on the load's scales.

    Returns:
        the :class:`pmstiff.view.session.Viewer` (live unless ``html``: close it, or use ``with``);
        its ``info``: ``legend``, ``title``, ``camera``, ``scale``, ``D_M`` (6,), ``shape`` (the
        :class:`~pmstiff.core.loads.deformed.DeformedMechanism`), ``arrows`` ``{key: (start, end)}`` (m;
        keys ``force``, ``moment``, ``members/<name>/force|moment``), ``force_m_per_N``,
        ``moment_m_per_Nm``.

    Raises:
        InputError: bad q, wrench or scale, a magnified geometry that is not finite (checked
            before any server starts or file is written). SingularPoseError: from ``mech.solve``.
    """
    dm, w = scene(mech, q, wrench, scale)
    heading = title(mech, q) if heading is None else str(heading)
    return start_viewer(lambda vis, mg: _draw(vis, mg, dm, w, heading, direction, bool(member_wrenches)),
                        html, open_browser)


def still(mech, q, wrench, path: str | Path, scale: float | None = None,
          window: tuple[int, int] = (800, 600), direction=None, heading: str | None = None,
          member_wrenches: bool = False) -> Path:
    """PNG of :func:`show`'s scene (legend overlay, no control panel) by headless Chromium.

    For a gallery figure: ``m = gallery.build("delta"); still(m, m.home, [0, 0, -1000, 0, 0, 0],
    "docs/gallery/delta_deformed.png", direction=(1.0, -1.4, 0.35))``. ``scale=None``: automatic;
    ``direction``, ``heading``, ``member_wrenches``: as :func:`show`.

    Raises:
        BrowserNotFoundError: no Chromium. Others as :func:`show` and
        :func:`pmstiff.view.stills.render_png`.
    """
    browser()                                        # fail before building the scene
    with tempfile.TemporaryDirectory(prefix="pmstiff-view-") as tmp:
        with show(mech, q, wrench, scale, direction=direction, heading=heading,
                  member_wrenches=member_wrenches) as viewer:
            page = viewer.save(Path(tmp) / "view.html", controls=False)
        return render_png(page, path, window)
