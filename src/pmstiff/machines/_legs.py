"""Limb pieces shared by the gallery generators: a UPS/UPR leg's U + P, a spherical joint written
as three revolutes, batch rotations for the closed-form inverse kinematics."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ._description import Tree, X, Y, Z, frame_z

#: A prismatic actuator's URDF range, as fractions of its home length (assumed; assembly ignores it).
STROKE = (0.4, 1.8)


def u_p_leg(tree: Tree, leg: str, b, s, x_hint, radius: float, actuated: bool = True) -> np.ndarray:
    """A U joint at ``b`` (base), a prismatic joint along b→s, a tip frame at ``s`` (home, base frame).

    Links: ``<leg>_cross`` (between the U's revolutes), ``<leg>_lower`` (cylinder, origin at the U
    centre, z along the leg), ``<leg>_upper`` (piston, origin at the tip) and the frame ``<leg>_tip``.
    The U's first axis is ``x_hint`` made normal to the home leg, the second the normal to both.

    Returns:
        (3, 3) the leg frame at home (z along the leg).
    """
    b, s = np.asarray(b, float), np.asarray(s, float)
    length = float(np.linalg.norm(s - b))
    F = frame_z(s - b, x_hint)
    sleeve = 0.55 * length
    tree.joint(f"{leg}_u1", "revolute", tree.base, f"{leg}_cross", F, b, axis=X,
               visuals=[Tree.sphere(1.3 * radius, material="joint")])
    tree.joint(f"{leg}_u2", "revolute", f"{leg}_cross", f"{leg}_lower", F, b, axis=Y,
               visuals=[Tree.cylinder(radius, sleeve, (0.0, 0.0, sleeve / 2))])
    tree.joint(f"{leg}_p", "prismatic", f"{leg}_lower", f"{leg}_upper", F, b, axis=Z, home=length,
               limit=(STROKE[0] * length, STROKE[1] * length),
               visuals=[Tree.cylinder(0.6 * radius, sleeve, (0.0, 0.0, -sleeve / 2), material="piston")])
    tree.fixed(f"{leg}_tip_joint", f"{leg}_upper", f"{leg}_tip", F, s,
               visuals=[Tree.sphere(1.2 * radius, material="joint")])
    return F


def spherical(tree: Tree, prefix: str, parent: str, R, centre, visuals=()) -> str:
    """A spherical joint at ``centre`` as revolutes about x, y, z of the frame R (home 0);
    ``visuals`` go on the link after the third revolute.

    Returns:
        the name of the link after the third revolute.
    """
    links = (f"{prefix}_s1_link", f"{prefix}_s2_link", f"{prefix}_s3_link")
    previous = parent
    for k, (axis, link) in enumerate(zip((X, Y, Z), links), start=1):
        tree.joint(f"{prefix}_s{k}", "revolute", previous, link, R, centre, axis=axis,
                   visuals=visuals if k == 3 else ())
        previous = link
    return links[-1]


# -- batch rotations (closed-form inverse kinematics) ------------------------------------------
def _stack(shape, rows):
    out = np.empty(shape + (3, 3))
    for i, row in enumerate(rows):
        for j, entry in enumerate(row):
            out[..., i, j] = entry
    return out


def rx(a) -> np.ndarray:
    """(..., 3, 3) rotations about x by ``a`` (rad)."""
    a = np.asarray(a, float)
    c, s = np.cos(a), np.sin(a)
    o, i = np.zeros_like(a), np.ones_like(a)
    return _stack(a.shape, ((i, o, o), (o, c, -s), (o, s, c)))


def ry(a) -> np.ndarray:
    """(..., 3, 3) rotations about y by ``a`` (rad)."""
    a = np.asarray(a, float)
    c, s = np.cos(a), np.sin(a)
    o, i = np.zeros_like(a), np.ones_like(a)
    return _stack(a.shape, ((c, o, s), (o, i, o), (-s, o, c)))


def rz(a) -> np.ndarray:
    """(..., 3, 3) rotations about z by ``a`` (rad)."""
    a = np.asarray(a, float)
    c, s = np.cos(a), np.sin(a)
    o, i = np.zeros_like(a), np.ones_like(a)
    return _stack(a.shape, ((c, -s, o), (s, c, o), (o, o, i)))


def task_arrays(pose, names) -> list[np.ndarray]:
    """The task coordinates ``names`` of a pose mapping, broadcast to one shape.

    Raises:
        InputError: a coordinate is missing, unknown, not a number or not finite.
    """
    if not hasattr(pose, "keys"):
        raise InputError(f"pose = {pose!r}: expected a mapping of task coordinates {list(names)}")
    unknown = sorted(set(pose) - set(names))
    missing = [n for n in names if n not in pose]
    if unknown or missing:
        raise InputError(f"pose keys {sorted(pose)}: expected exactly {list(names)}"
                         + (f"; unknown {unknown}" if unknown else "") + (f"; missing {missing}" if missing else ""))
    try:
        values = np.broadcast_arrays(*(np.asarray(pose[n], dtype=float) for n in names))
    except (TypeError, ValueError) as exc:
        raise InputError(f"pose = {pose!r}: expected numbers or broadcastable arrays ({exc})") from None
    for n, v in zip(names, values):
        if not np.isfinite(v).all():
            raise InputError(f"pose {n} = {v[~np.isfinite(v)].flat[0]!r}: expected a finite number")
    return values


def radial_legs_pose(platform_radius: float, z, rx_, ry_) -> tuple[np.ndarray, np.ndarray]:
    """Platform pose of a 3-RPS / 3-PRS whose legs move in the radial planes at 0°, 120°, 240°.

    Each leg's revolute axis is tangent to the base circle, so its S centre s_i = o + R·r·u_i stays in
    the vertical plane through the z axis at angle φ_i: t_i·s_i = 0 (t_i the tangent). With
    R = Rx(rx)·Ry(ry)·Rz(rz) the sum of the three conditions is R[1, 0] = R[0, 1], which gives
    tan rz = −sin rx·sin ry / (cos rx + cos ry); two of them then give x and y (linear).

    Returns:
        R ``(..., 3, 3)``, o ``(..., 3)`` (m).
    """
    z, a, b = np.broadcast_arrays(*(np.asarray(v, float) for v in (z, rx_, ry_)))
    c = np.arctan2(-np.sin(a) * np.sin(b), np.cos(a) + np.cos(b))
    R = rx(a) @ ry(b) @ rz(c)
    phi = 2 * np.pi / 3 * np.arange(3)
    u = np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], -1)
    t = np.stack([-np.sin(phi), np.cos(phi), np.zeros(3)], -1)
    rhs = -platform_radius * np.einsum("kj,...ji,ki->...k", t, R, u)       # t_i·o for i = 0, 1, 2
    y = rhs[..., 0]                                                         # t_0 = (0, 1, 0)
    x = (np.cos(phi[1]) * y - rhs[..., 1]) / np.sin(phi[1])
    return R, np.stack([x, y, z], -1)


def three_legs(base_radius: float, platform_radius: float, start: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(3, 3) base-side and (3, 3) platform-side joint points of three legs at ``start`` + 120°·i
    (rad) on circles of the two radii, each in its own frame (m)."""
    phi = start + 2 * np.pi / 3 * np.arange(3)
    u = np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], -1)
    return base_radius * u, platform_radius * u


def leg_lengths(R, o, base, top) -> np.ndarray:
    """|b_i s_i| (m), ``(..., n)``: platform points ``top`` (platform frame) at pose (R, o) against the
    base points ``base`` (base frame)."""
    s = o[..., None, :] + np.einsum("...ij,kj->...ki", R, top)
    return np.linalg.norm(s - base, axis=-1)
