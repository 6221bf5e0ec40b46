"""The paper machine's 3-D views: ``pmstiff view --z --beta --gamma``, stills for the report.

A deformed pose is any mechanism's view (:mod:`pmstiff.view.mechanism`) of the 2UPR–2PRU's
described mechanism (:attr:`pmstiff.machines.upr_pru.model.Manipulator.mechanism`, the design's own
URDF and closures), assembled at the pose (z, β, γ) from the closed-form inverse kinematics and drawn
with the paper's heading (:func:`title`): the undeformed mechanism as a ghost, the deformed one
magnified by one ``scale`` (limbs as their deflected Timoshenko beams, meeting the platform moved by
D_M), the load at o as arrows, optionally each limb's force and moment at A_i. What only this machine
shows is the helix of paper Eq. 5 (:func:`animate_helix`). :class:`~pmstiff.view.server.Server` runs
meshcat's bridge on 127.0.0.1 only; a saved page needs no server; headless Chromium turns it into a
PNG (:func:`still`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..deprecation import deprecated
from ..errors import InputError
from ..machines.upr_pru.design import Design
from ..machines.upr_pru.kinematics import helix_poses
from ..machines.upr_pru.task import task_of
from .scene import draw_legend, draw_robot, project, set_camera, translation_matrix, tube_geometry, visual_points
from .server import Server
from .session import Viewer, start_viewer
from .stills import BrowserNotFoundError, browser, render_png

__all__ = ["Server", "Viewer", "show", "title", "animate_helix", "still", "render_png", "browser", "project",
           "BrowserNotFoundError"]

_COLOURS = dict(line=0xC8102E, tool=0x1F4EB4)


def _at_pose(manip, pose, scale):
    """(mechanism, q, scale, heading) for the generic viewer at a pose (m, rad, rad): q from the
    closed-form assembly (UnreachablePoseError out of reach), closed by the mechanism's own.

    Raises:
        InputError: bad pose or scale. UnreachablePoseError: the pose is out of reach.
    """
    from ..core.loads.deformed import check_scale  # deferred: pinocchio
    from ..machines.upr_pru.model import Manipulator  # deferred: pinocchio
    if isinstance(manip, Design):
        deprecated("passing a Design to pmstiff.view.paper.show/still", "pmstiff.Manipulator(design)", stacklevel=4)
        manip = Manipulator(manip)
    try:
        z, beta, gamma = (float(v) for v in pose)
    except (TypeError, ValueError):
        raise InputError(f"pose = {pose!r}: expected (z, beta, gamma) in m, rad, rad") from None
    scale = check_scale(scale)
    mech = manip.mechanism
    q = mech.assemble(task=task_of(z, beta, gamma), q0=manip.configuration(z, beta, gamma))
    return mech, q, scale, title(manip, (z, beta, gamma))


def show(manip, pose, wrench, scale: float = 2000.0, html: str | Path | None = None,
         member_wrenches: bool = False, open_browser: bool = False, *, limb_wrenches: bool | None = None) -> Viewer:
    """Draw a pose and the elastically deformed mechanism under ``wrench`` in meshcat.

    :func:`pmstiff.view.mechanism.show` of the manipulator's mechanism at the pose, headed by
    :func:`title`. Ghost: the undeformed mechanism. Solid: the deformed one, magnified ``scale``
    times to first order (:func:`pmstiff.core.loads.deformed.deformed_mechanism`): the platform moved by
    D_M, each limb's joints by the passive motions of the solution and its link drawn as its
    deflected beam, so limbs and joints meet the deformed platform.

    Args:
        manip: a :class:`~pmstiff.machines.upr_pru.model.Manipulator` (a Design is deprecated).
        pose: (z, beta, gamma) in m, rad, rad.
        wrench: W_M = (Fx, Fy, Fz, Mx, My, Mz) at o, base axes (N, N·m), not zero.
        scale: magnification of every displacement (dimensionless, >= 0).
        html: write the self-contained page there and stop the server.
        member_wrenches: also draw each limb's force and moment at A_i (the load its link carries).
        open_browser: open ``url`` in the default browser.
        limb_wrenches: 0.3's name of ``member_wrenches`` (deprecated, until 0.5).

    Returns:
        the :class:`Viewer`: live (close it, or use ``with``) unless ``html`` is given; its ``info``
        as :func:`pmstiff.view.mechanism.show`'s.

    Raises:
        InputError: bad pose, wrench or scale (also a scale so large that the drawing is not
        finite; nothing is written then). UnreachablePoseError: the pose is out of reach.
        SingularPoseError: from :meth:`pmstiff.Mechanism.solve`. PmStiffError: the server did not start.
    """
    from . import mechanism  # deferred: pinocchio (the generic viewer's deformed shape)
    mech, q, scale, heading = _at_pose(manip, pose, scale)
    member_wrenches = _member_wrenches("show", member_wrenches, limb_wrenches)
    return mechanism.show(mech, q, wrench, scale, html, open_browser, heading=heading, member_wrenches=member_wrenches)


def title(manip, pose) -> str:
    """The scene's title: the machine, its design and the pose in mm and deg."""
    z, beta, gamma = pose
    return (f"2UPR–2PRU ({manip.design.name}): z = {1e3 * z:.6g} mm, β = {np.degrees(beta):.6g}°, "
            f"γ = {np.degrees(gamma):.6g}°")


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
    import meshcat.animation as ma  # deferred: meshcat
    import pinocchio as pin  # deferred: pinocchio

    from ..machines.upr_pru.model import Manipulator  # deferred: pinocchio
    manip = Manipulator(Design.prototype() if design is None else design)
    t = np.linspace(0.0, 20.0, 201) if t is None else np.asarray(t, float).ravel()
    tool, z, beta, gamma = helix_poses(manip.design, t)
    qs = manip.configuration(z, beta, gamma).reshape(-1, manip.model.nq)

    def build(vis, mg) -> dict:
        viz, d = draw_robot(vis, manip, qs[0]), manip.design.d
        vis["pmstiff/helix"].set_object(tube_geometry(mg, tool, 0.15 * d), mg.MeshPhongMaterial(color=_COLOURS["line"]))
        vis["pmstiff/tool"].set_object(mg.Sphere(0.8 * d), mg.MeshPhongMaterial(color=_COLOURS["tool"]))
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
          member_wrenches: bool = False, window: tuple[int, int] = (800, 600), *,
          limb_wrenches: bool | None = None) -> Path:
    """PNG of :func:`show`'s scene (legend overlay, no control panel) by headless Chromium.

    Raises:
        BrowserNotFoundError: no Chromium. Others as :func:`show` and :func:`render_png`.
    """
    browser()                                        # fail before building the scene
    from . import mechanism  # deferred: pinocchio (the generic viewer's deformed shape)
    mech, q, scale, heading = _at_pose(manip, pose, scale)
    member_wrenches = _member_wrenches("still", member_wrenches, limb_wrenches)
    return mechanism.still(mech, q, wrench, png_path, scale, window, heading=heading, member_wrenches=member_wrenches)


def _member_wrenches(where: str, member_wrenches: bool, limb_wrenches: bool | None) -> bool:
    """``member_wrenches``, or 0.3's ``limb_wrenches=`` with a DeprecationWarning."""
    if limb_wrenches is None:
        return member_wrenches
    deprecated(f"pmstiff.view.paper.{where}(..., limb_wrenches=)", f"{where}(..., member_wrenches=)", stacklevel=4)
    return limb_wrenches
