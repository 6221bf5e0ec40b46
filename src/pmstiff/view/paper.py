"""3-D view of a deformed pose in meshcat: ``pmstiff view``, stills for the report.

The scene: the undeformed mechanism as a ghost (Pinocchio's MeshcatVisualizer) and the
elastically deformed one, magnified to first order by one ``scale``
(:func:`pmstiff.machines.upr_pru.beam_shape.deformed_shape`): the platform moved by D_M, each
limb's joints moved by the passive motions of the stiffness solution, its link drawn as its
deflected Timoshenko beam from the moved B_i to the moved A_i, so limbs and joints meet the
platform. Arrows (drawn over the scene) show the external force and moment at o, optionally
the limbs' shares at A_i; a legend and the page title name the machine and the pose.
:class:`~pmstiff.view.server.Server` runs meshcat's bridge on 127.0.0.1 only. A saved page
(``vis.static_html()``) needs no server; headless Chromium turns it into a PNG (:func:`still`).
"""

from __future__ import annotations

import contextlib
import io
import tempfile
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..machines.upr_pru.beam_shape import deformed_shape, wrench_at
from ..machines.upr_pru.beam_shape import limb_wrenches as shares
from ..machines.upr_pru.design import Design
from ..machines.upr_pru.kinematics import LIMBS, helix_poses
from ..machines.upr_pru.stiffness import deformation, evaluate
from .scene import (
    box_mesh,
    draw_arrow,
    draw_legend,
    draw_robot,
    project,
    set_camera,
    translation_matrix,
    tube_geometry,
    visual_points,
)
from .server import Server
from .session import Viewer, start_viewer
from .stills import BrowserNotFoundError, browser, render_png

__all__ = ["Server", "Viewer", "show", "title", "animate_helix", "still", "render_png", "browser", "project",
           "BrowserNotFoundError"]

_LINKS = ("upr1_B_0", "upr1_piston_0", "upr2_B_0", "upr2_piston_0", "pru3_B_0", "pru4_B_0")   # the beams
_COLOURS = dict(platform=0xE07B22, line=0xC8102E, force=0xB22222, moment=0x1F4EB4,
                limb_force=0x2E8B57, limb_moment=0x8A2BE2)


def show(manip, pose, wrench, scale: float = 2000.0, html: str | Path | None = None,
         limb_wrenches: bool = False, open_browser: bool = False) -> Viewer:
    """Draw a pose and the elastically deformed mechanism under ``wrench`` in meshcat.

    Ghost: the undeformed mechanism. Solid: the deformed one, magnified ``scale`` times to
    first order (:func:`~pmstiff.machines.upr_pru.beam_shape.deformed_shape`): the platform
    moved by D_M, each limb's passive joints moved by their share of it and its link drawn as
    its deflected beam, so limbs and joints meet the deformed platform.

    Args:
        manip: a :class:`~pmstiff.machines.upr_pru.model.Manipulator` (or a :class:`~pmstiff.machines.upr_pru.design.Design`).
        pose: (z, beta, gamma) in m, rad, rad.
        wrench: W_M = (Fx, Fy, Fz, Mx, My, Mz) at o, base axes (N, N·m), not zero.
        scale: magnification of every displacement (dimensionless, >= 0).
        html: write the self-contained page there and stop the server.
        limb_wrenches: also draw each limb's share of the load at A_i.
        open_browser: open ``url`` in the default browser.

    Returns:
        the :class:`Viewer`: live (close it, or use ``with``) unless ``html`` is given.

    Raises:
        InputError: bad pose, wrench or scale (also a scale so large that the drawing is not
        finite; nothing is written then). UnreachablePoseError, SingularPoseError: see
        :func:`pmstiff.machines.upr_pru.stiffness.evaluate`. PmStiffError: the server did not start.
    """
    from ..machines.upr_pru.model import Manipulator  # deferred: pinocchio
    manip = Manipulator(manip) if isinstance(manip, Design) else manip
    try:
        z, beta, gamma = (float(v) for v in pose)
    except (TypeError, ValueError):
        raise InputError(f"pose = {pose!r}: expected (z, beta, gamma) in m, rad, rad") from None
    from ..core.deformed import check_scale  # deferred: pinocchio
    scale = check_scale(scale)
    w = np.asarray(wrench, float)
    D = deformation(manip, z, beta, gamma, w)
    stiff = evaluate(manip, z, beta, gamma)
    shape = deformed_shape(manip, z, beta, gamma, D, stiff.W_L, stiff.C_L, scale)   # before any server
    return start_viewer(lambda vis, mg: _scene(vis, mg, manip, (z, beta, gamma), w, D, stiff, shape,
                                         limb_wrenches), html, open_browser)


def title(manip, pose) -> str:
    """The scene's title: the machine, its design and the pose in mm and deg."""
    z, beta, gamma = pose
    return (f"2UPR–2PRU ({manip.design.name}): z = {1e3 * z:.6g} mm, β = {np.degrees(beta):.6g}°, "
            f"γ = {np.degrees(gamma):.6g}°")


def _exit_distance(point, direction, oMb: np.ndarray, half) -> float:
    """Distance (m) from ``point`` inside the box (pose ``oMb``, half sides ``half``) along the
    unit ``direction`` to its surface (the slab method)."""
    c = oMb[:3, :3].T @ (np.asarray(point, float) - oMb[:3, 3])
    d = oMb[:3, :3].T @ np.asarray(direction, float)
    hit = [(np.sign(di) * hi - ci) / di for ci, di, hi in zip(c, d, np.asarray(half, float)) if abs(di) > 1e-12]
    return float(min(hit)) if hit else 0.0


def _scene(vis, mg, manip, pose, w, D, stiff, shape, limb_wrenches: bool) -> dict:
    import pinocchio as pin

    scale = shape.scale
    viz = draw_robot(vis, manip, manip.configuration(*pose))
    for g in manip.visual_model.geometryObjects:                 # the undeformed mechanism: ghost
        vis[f"pinocchio/visuals/{g.name}"].set_property(
            "color", [0.2, 0.45, 0.8, 0.25] if g.name == "platform_0" else [0.45, 0.45, 0.5, 0.25])
    with contextlib.redirect_stdout(io.StringIO()):
        viz.loadViewerModel(rootNodeName="deformed")              # the same visuals, moved below
    for gid, g in enumerate(manip.visual_model.geometryObjects):
        node, oMg = vis[f"deformed/visuals/{g.name}"], viz.visual_data.oMg[gid]
        if g.name in _LINKS or g.name == "platform_0":            # drawn as beams, as a mesh
            node.delete()
            continue
        t = scale * shape.body_twist[g.parentJoint]
        T = translation_matrix(shape.moved(oMg.translation, g.parentJoint))
        T[:3, :3] = pin.exp3(t[3:]) @ oMg.rotation               # joints are drawn at their centres
        node.set_transform(T)
    A, B, o = manip.link_endpoints(*pose)
    gid = manip.visual_model.getGeometryId("platform_0")
    box, oMg = manip.visual_model.geometryObjects[gid].geometry, viz.visual_data.oMg[gid].homogeneous
    o_moved = shape.platform[:3, :3] @ o + shape.platform[:3, 3]
    vis["pmstiff/platform"].set_object(box_mesh(mg, box.halfSide, oMg, shape.platform, o_moved),
                                       mg.MeshPhongMaterial(color=_COLOURS["platform"], opacity=0.8,
                                                            transparent=True))
    vis["pmstiff/platform"].set_transform(translation_matrix(o_moved))
    lines = shape.centre_lines
    for name, line in zip(LIMBS, lines):                          # vertices near the tip: float32
        node = vis[f"pmstiff/centre_lines/{name}"]
        node.set_object(tube_geometry(mg, line - line[-1], 0.4 * manip.design.d), mg.MeshPhongMaterial(color=_COLOURS["line"]))
        node.set_transform(translation_matrix(line[-1]))
    size = float(np.ptp(np.vstack([A, B, o[None]]), axis=0).max())
    limb_w = shares(stiff.W_L, stiff.C_L, D)
    f_A, m_A = wrench_at(limb_w, o, A)
    extra = limb_wrenches * 1                                   # limb arrows share the scales
    per_N = 0.35 * size / max(np.linalg.norm(np.vstack([w[None, :3], f_A[:4 * extra]]), axis=-1).max(), 1e-300)
    per_Nm = 0.35 * size / max(np.linalg.norm(np.vstack([w[None, 3:], m_A[:4 * extra]]), axis=-1).max(), 1e-300)
    r, tips = 0.008 * size, [visual_points(viz)]              # framing ignores the scale
    # The force points at o and ends where its line leaves the platform box (not inside it); the
    # arrows are drawn over the scene, so a load behind the platform stays visible.
    f_dir = w[:3] / max(np.linalg.norm(w[:3]), 1e-300)
    gap = _exit_distance(o, -f_dir, oMg, box.halfSide)
    arrows = [("arrows/force", o - w[:3] * per_N - gap * f_dir, w[:3] * per_N, r, "force", 1),
              ("arrows/moment", o, w[3:] * per_Nm, r, "moment", 2)]
    for k in range(4 * extra):
        arrows += [(f"limb_wrenches/{LIMBS[k]}/force", A[k], f_A[k] * per_N, 0.6 * r, "limb_force", 1),
                   (f"limb_wrenches/{LIMBS[k]}/moment", A[k], m_A[k] * per_Nm, 0.6 * r, "limb_moment", 2)]
    drawn = {}
    for path, start, vec, radius, colour, heads in arrows:
        if np.linalg.norm(vec) > 1e-6 * size:
            draw_arrow(vis[f"pmstiff/{path}"], mg, start, vec, np.linalg.norm(vec), radius, _COLOURS[colour], heads,
                   on_top=True)
            tips.append(np.array([start, start + vec]))
            drawn[path] = (start, start + vec)
    view = set_camera(vis, np.vstack(tips), offset=(0.14, 0.12))        # the legend at the top left
    heading = title(manip, pose)
    legend = [heading, f"× {scale:g}: deformation, limb deflection, joint motion (first order)",
              "ghost: undeformed mechanism",
              f"|δ| = {1e3 * np.linalg.norm(D[:3]):.4g} mm, |δθ| = {np.linalg.norm(D[3:]):.4g} rad",
              f"dark red: F = ({', '.join(f'{v:g}' for v in w[:3])}) N",
              f"    arrow 1 m ≙ {1 / per_N:.4g} N" if w[:3].any() else "    F = 0: no arrow",
              f"blue: M = ({', '.join(f'{v:g}' for v in w[3:])}) N·m",
              f"    arrow 1 m ≙ {1 / per_Nm:.4g} N·m" if w[3:].any() else "    M = 0: no arrow",
              "red: limb links, deflected beams (Timoshenko)"] + ["green / violet: limb force / moment at A_i"] * extra
    turn = scale * float(np.linalg.norm(shape.body_twist[:, 3:], axis=-1).max())
    if turn > 0.05:                       # X + scale·u stretches a turned body by √(1 + turn²)
        legend.append(f"largest drawn turn {turn:.2g} rad: parts drawn up to "
                      f"{np.sqrt(1 + turn**2) - 1:.0%} longer (first order)")
    draw_legend(vis, mg, legend, view)
    return dict(legend=legend, title=heading, camera=view, scale=scale, D_M=D, centre_lines=lines,
                platform=shape.platform, shape=shape, arrows=drawn, limb_wrenches=limb_w,
                force_m_per_N=per_N, moment_m_per_Nm=per_Nm)


def animate_helix(html: str | Path | None = None, design=None, t=None, fps: float = 10.0,
                  open_browser: bool = False) -> Viewer:
    """The prototype following the helix of paper Eq. 5, as a meshcat animation.

    Args:
        html: write the self-contained page (animation included) and stop the server.
        design: a design with a tool offset h > 0; default ``Design.prototype()``.
        t: times (s), default 201 samples of [0, 20]; one frame each, played at ``fps``
            frames/s (10: real time for the default), looped.

    Raises:
        InputError: h = 0 or bad times. UnreachablePoseError: the helix leaves the workspace.
    """
    import meshcat.animation as ma
    import pinocchio as pin

    from ..machines.upr_pru.model import Manipulator  # deferred: pinocchio
    manip = Manipulator(Design.prototype() if design is None else design)
    t = np.linspace(0.0, 20.0, 201) if t is None else np.asarray(t, float).ravel()
    tool, z, beta, gamma = helix_poses(manip.design, t)
    qs = manip.configuration(z, beta, gamma).reshape(-1, manip.model.nq)

    def build(vis, mg) -> dict:
        viz, d = draw_robot(vis, manip, qs[0]), manip.design.d
        vis["pmstiff/helix"].set_object(tube_geometry(mg, tool, 0.15 * d), mg.MeshPhongMaterial(color=_COLOURS["line"]))
        vis["pmstiff/tool"].set_object(mg.Sphere(0.8 * d), mg.MeshPhongMaterial(color=_COLOURS["moment"]))
        anim, corners = ma.Animation(default_framerate=fps), [tool]
        for k, q in enumerate(qs):
            pin.forwardKinematics(manip.model, viz.data, q)
            pin.updateGeometryPlacements(manip.model, viz.data, viz.visual_model, viz.visual_data)
            with anim.at_frame(vis, k) as frame:
                for g, M in zip(viz.visual_model.geometryObjects, viz.visual_data.oMg):
                    frame[f"pinocchio/visuals/{g.name}"].set_transform(M.homogeneous)
                frame["pmstiff/tool"].set_transform(translation_matrix(tool[k]))
            if k in (0, len(qs) // 2, len(qs) - 1):
                corners.append(visual_points(viz))
        vis.set_animation(anim, play=True, repetitions=1000)
        heading = f"2UPR–2PRU ({manip.design.name}): helix of paper Eq. 5, t = {t[0]:g}…{t[-1]:g} s"
        legend = [heading, "red: tool-tip path, blue: tool tip o'"]
        view = set_camera(vis, np.vstack(corners))
        draw_legend(vis, mg, legend, view)
        return dict(legend=legend, title=heading, camera=view, t=t, tool=tool, frames=len(qs))

    return start_viewer(build, html, open_browser)


def still(manip, pose, wrench, scale: float = 2000.0, png_path: str | Path = "view.png",
          limb_wrenches: bool = False, window: tuple[int, int] = (800, 600)) -> Path:
    """PNG of :func:`show`'s scene (legend overlay, no control panel) by headless Chromium.

    Raises:
        BrowserNotFoundError: no Chromium. Others as :func:`show` and :func:`render_png`.
    """
    browser()                                        # fail before building the scene
    with tempfile.TemporaryDirectory(prefix="pmstiff-view-") as tmp:
        with show(manip, pose, wrench, scale, limb_wrenches=limb_wrenches) as viewer:
            page = viewer.save(Path(tmp) / "view.html", controls=False)
        return render_png(page, png_path, window)
