"""Drawing helpers for the meshcat scenes of :mod:`pmstiff.view.mechanism`, :mod:`pmstiff.view.modes`
and :mod:`pmstiff.view.paper`: arrows, tubes, text sprites, the camera fit and its pixel projection,
the URDF visuals (the helix animation)."""

from __future__ import annotations

import contextlib
import io

import numpy as np


def translation_matrix(p) -> np.ndarray:
    """``(4, 4)`` homogeneous translation by ``p`` (m)."""
    T = np.eye(4)
    T[:3, 3] = p
    return T


def draw_arrow(node, mg, start, vector, length: float, radius: float, colour: int, heads: int = 1,
           on_top: bool = False) -> None:
    """Cylinder + cone(s) from ``start`` (m) along ``vector``, ``length`` m long (2 heads: moment).

    ``on_top``: drawn over the scene (no depth test, rendered last), so that no body hides it."""
    y = np.asarray(vector, float) / np.linalg.norm(vector)         # meshcat cylinders run along y
    x = np.cross(y, [0.0, 0.0, 1.0] if abs(y[2]) < 0.9 else [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    T = translation_matrix(start)
    T[:3, :3] = np.column_stack([x, y, np.cross(x, y)])
    node.set_transform(T)
    head = min(6 * radius, 0.4 * length)
    # three.js draws transparent objects after opaque ones, in renderOrder: with no depth test
    # an arrow drawn last shows through the platform and the links.
    mat = (mg.MeshPhongMaterial(color=colour, transparent=True, opacity=1.0, depthTest=False)
           if on_top else mg.MeshPhongMaterial(color=colour))
    parts = [("shaft", mg.Cylinder(length - head, radius), (length - head) / 2)]
    parts += [(f"head{k}", mg.Cylinder(head, radiusTop=0.0, radiusBottom=2.2 * radius),
               length - head / 2 - 0.7 * k * head) for k in range(heads)]
    for name, geometry, y in parts:
        node[name].set_object(geometry, mat)
        node[name].set_transform(translation_matrix([0, y, 0]))
        if on_top:
            node[name].set_property("renderOrder", 10)


def tube_geometry(mg, points: np.ndarray, radius: float, sides: int = 10):
    """A triangle-mesh tube of ``radius`` (m) around a polyline ``(n, 3)`` (WebGL lines are 1 px)."""
    t = np.gradient(points, axis=0)
    t /= np.linalg.norm(t, axis=-1, keepdims=True)
    nrm = np.cross(t, [0.0, 0.0, 1.0] if abs(t[0, 2]) < 0.9 else [1.0, 0.0, 0.0])
    nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
    a = np.linspace(0, 2 * np.pi, sides, endpoint=False)[None, :, None]
    ring = np.cos(a) * nrm[:, None] + np.sin(a) * np.cross(t, nrm)[:, None]
    i, j = np.meshgrid(np.arange(len(points) - 1), np.arange(sides), indexing="ij")
    p0, p1 = i * sides + j, i * sides + (j + 1) % sides
    quads = np.stack([p0, p0 + sides, p1 + sides, p1], -1).reshape(-1, 4)
    return mg.TriangularMeshGeometry((points[:, None] + radius * ring).reshape(-1, 3),
                                     np.concatenate([quads[:, :3], quads[:, [0, 2, 3]]]))


def _sprite(mg, text: str, font_px: int = 48):
    """A camera-facing text sprite: the viewer's ``_text`` canvas texture (256×256 px)."""

    class Text(mg.Texture):
        def lower(self, object_data):
            return {"uuid": self.uuid, "type": "_text", "text": text, "font_size": font_px,
                    "font_face": "sans-serif"}

    class Sprite(mg.Object):
        _type = "Sprite"

        def lower(self):
            data = super().lower()
            del data["geometries"], data["object"]["geometry"]     # a sprite has its own quad
            return data

    mat = mg.GenericMaterial(map=Text(), transparent=True, depthTest=False, depthWrite=False)
    mat._type = "SpriteMaterial"   # meshcat has no sprite material: its class name goes through _type
    return Sprite(mg.Box([1, 1, 1]), mat)


def draw_legend(vis, mg, lines: list[str], view: dict) -> None:
    """Text sprites at the top left of the camera's view, drawn over the scene. The canvas
    text shrinks to fit 256 px, so sprites as wide as their lines share a glyph height h (m)."""
    h = 0.045 * view["half_h"]
    for k, text in enumerate(lines):
        width = 0.62 * len(text) * h
        T = translation_matrix(view["target"] + view["up"] * (0.93 * view["half_h"] - 1.7 * h * k)
                         - view["right"] * (0.97 * view["half_w"] - width / 2))
        T[:3, :3] *= width
        vis[f"pmstiff/legend/{k}"].set_object(_sprite(mg, text))
        vis[f"pmstiff/legend/{k}"].set_transform(T)


def visual_points(viz) -> np.ndarray:
    """Corners of each visual's local bounding box in O-xyz (m), ``(8·N, 3)``."""
    out = []
    for g, M in zip(viz.visual_model.geometryObjects, viz.visual_data.oMg):
        geom = g.geometry
        half = (geom.halfSide if hasattr(geom, "halfSide") else
                np.array([geom.radius, geom.radius, getattr(geom, "halfLength", geom.radius)]))
        out.append((np.array(np.meshgrid(*[[-1.0, 1.0]] * 3)).reshape(3, -1).T * half) @ M.rotation.T
                   + M.translation)
    return np.vstack(out)


def set_camera(vis, points: np.ndarray, direction=(1.0, -1.25, 0.55), fov_deg: float = 40.0,
            aspect: float = 4 / 3, margin: float = 1.1, offset: tuple[float, float] = (0.0, 0.0)) -> dict:
    """Aim the default camera at the centre of the points' box from ``direction``, all in view.

    ``offset``: where the box's centre appears, as fractions (right, down) of the half view
    (e.g. (0.15, 0.12) leaves the top left to a legend); the camera backs off to keep all in view.
    """
    centre = (points.min(0) + points.max(0)) / 2
    back = np.asarray(direction, float) / np.linalg.norm(direction)         # target → camera
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up, rel, tv = np.cross(back, right), points - centre, np.tan(np.radians(fov_deg) / 2)
    dist = margin * (1 + max(offset)) * max(np.max(rel @ back + np.abs(rel @ up) / tv),
                                            np.max(rel @ back + np.abs(rel @ right) / (tv * aspect)))
    target = centre - offset[0] * dist * tv * aspect * right + offset[1] * dist * tv * up
    # The orbit controls look at the world origin whatever /Cameras/default's pose: move the
    # scene (grid, axes) so that the target is there. The camera sits in …/rotated, Rx(π/2)
    # (three.js is y-up): world (X, Y, Z) is (X, Z, −Y) there.
    for node in (vis, vis["/Grid"], vis["/Axes"]):
        node.set_transform(translation_matrix(-target))
    camera, offset = vis["/Cameras/default/rotated/<object>"], dist * back
    camera.set_property("position", [offset[0], offset[2], -offset[1]])
    camera.set_property("fov", fov_deg)
    return dict(target=target, right=right, up=up, back=back, dist=dist, fov_deg=fov_deg,
                aspect=aspect, half_h=dist * tv, half_w=dist * tv * aspect)


def project(camera: dict, points, window: tuple[int, int] = (800, 600)) -> np.ndarray:
    """Pixel coordinates (column, row) of points (m) in a still of ``window`` px, ``(..., 2)``."""
    rel = np.asarray(points, float) - camera["target"]
    depth = camera["dist"] - rel @ camera["back"]
    tv = np.tan(np.radians(camera["fov_deg"]) / 2)
    x, y = rel @ camera["right"] / (depth * tv * camera["aspect"]), rel @ camera["up"] / (depth * tv)
    return np.stack([(x + 1) / 2 * window[0], (1 - y) / 2 * window[1]], -1)


def draw_robot(vis, manip, q):
    """Pinocchio's MeshcatVisualizer of ``manip``'s visuals at ``q`` under ``pinocchio/``, on a
    white-to-grey background without the grid."""
    from pinocchio.visualize import MeshcatVisualizer  # deferred: pinocchio
    with contextlib.redirect_stdout(io.StringIO()):
        viz = MeshcatVisualizer(manip.model, manip.visual_model, manip.visual_model)
        viz.initViewer(viewer=vis)
        viz.loadViewerModel()
    viz.display(q)
    set_background(vis)
    return viz


def set_background(vis) -> None:
    """A white-to-grey background without the grid."""
    vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
    vis["/Background"].set_property("bottom_color", [0.80, 0.85, 0.90])
    vis["/Grid"].set_property("visible", False)
