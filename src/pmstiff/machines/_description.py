"""Shared writer of gallery descriptions: a URDF tree built at its home pose, and the YAML sidecar.

A gallery generator places every joint frame in the base frame at the machine's home pose
(:meth:`Tree.joint`), so the origins written into the URDF are the home placements read in
each parent's frame, and the closure frames meet at home by construction. Actuated joints keep
a physical zero (a prismatic actuator's value is its length, a motor's its angle); passive
joints are written so that their home value is 0, which keeps the three revolutes of a
spherical joint far from their gimbal singularity at home.

Text is deterministic: floats are written with ``repr`` (exact round trip), in one order.
This module knows the description format (docs/format.md), not the engine.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field

import numpy as np
import yaml

from ..errors import DesignError

STEEL_DENSITY = 7850.0                 # kg/m³, assumed for every gallery member and platform plate
_LIMIT_REVOLUTE = math.pi              # rad: passive joints; assembly ignores limits (docs/format.md §1)
COLOURS = {"steel": "0.70 0.72 0.75 1", "piston": "0.90 0.90 0.92 1", "joint": "0.85 0.33 0.10 1",
           "base": "0.30 0.30 0.32 1", "platform": "0.20 0.45 0.80 1"}
X, Y, Z = np.eye(3)


# -- small rotation helpers ---------------------------------------------------------------------
def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_xyz(rx: float, ry: float, rz: float) -> np.ndarray:
    """R = Rx(rx)·Ry(ry)·Rz(rz), intrinsic (the task convention ``rotation_order: xyz``)."""
    return rot_x(rx) @ rot_y(ry) @ rot_z(rz)


def frame_z(z_axis, x_hint) -> np.ndarray:
    """Rotation whose z column is ``z_axis`` and whose x column is ``x_hint`` made normal to it."""
    z = np.asarray(z_axis, float) / np.linalg.norm(z_axis)
    x = np.asarray(x_hint, float) - np.dot(x_hint, z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of R = Rz(yaw)·Ry(pitch)·Rx(roll)."""
    s = -R[2, 0]
    if abs(s) > 1 - 1e-12:                       # pitch ±90°: roll and yaw share one angle
        return 0.0, math.copysign(math.pi / 2, s), math.atan2(-R[0, 1], R[1, 1])
    return (math.atan2(R[2, 1], R[2, 2]), math.asin(s), math.atan2(R[1, 0], R[0, 0]))


def _axis_rotation(axis, angle: float) -> np.ndarray:
    a = np.asarray(axis, float)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


# -- text ----------------------------------------------------------------------------------------
def number(x: float) -> str:
    """``x`` as URDF text, every digit kept."""
    return repr(float(x) + 0.0)                   # + 0.0 turns -0.0 into 0.0


def numbers(xs) -> str:
    """Numbers as one space-separated URDF attribute."""
    return " ".join(number(x) for x in xs)


def yaml_number(x: float) -> str:
    """A float PyYAML reads back as a float (YAML 1.1 needs a dot: '1e-05' is a string)."""
    text = number(x)
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    return text


def micron(x: float) -> float:
    """Visual sizes and offsets, rounded to 1 µm: shapes need no more."""
    return round(float(x), 6)


@dataclass
class Tree:
    """A URDF tree written joint by joint, each joint frame given in the base frame at home.

    ``home`` collects every movable joint's home value; ``placements`` the home pose (R, p) of
    every link in the base frame.
    """

    robot: str
    comment: str
    base: str = "base"
    parts: list = field(default_factory=list)
    home: dict = field(default_factory=dict)
    placements: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.placements[self.base] = (np.eye(3), np.zeros(3))
        self.parts.append(self._link_text(self.base, []))
        self._base_index = 0

    # visuals: (geometry text, material, xyz in the link frame, R in the link frame)
    @staticmethod
    def cylinder(radius: float, length: float, xyz=(0.0, 0.0, 0.0), R=None, material="steel"):
        return (f'<cylinder radius="{number(micron(radius))}" length="{number(micron(length))}"/>', material, xyz, R)

    @staticmethod
    def sphere(radius: float, xyz=(0.0, 0.0, 0.0), material="joint"):
        return (f'<sphere radius="{number(micron(radius))}"/>', material, xyz, None)

    @staticmethod
    def box(size, xyz=(0.0, 0.0, 0.0), R=None, material="base"):
        return (f'<box size="{numbers(micron(s) for s in size)}"/>', material, xyz, R)

    @staticmethod
    def rod(start, end, radius: float, material="steel"):
        """A cylinder visual from ``start`` to ``end`` (link frame, m)."""
        start, end = np.asarray(start, float), np.asarray(end, float)
        length = float(np.linalg.norm(end - start))
        R = frame_z(end - start, X if abs((end - start)[0]) < 0.9 * length else Y)
        return Tree.cylinder(radius, length, (start + end) / 2, R, material)

    def base_visuals(self, visuals) -> None:
        self.parts[self._base_index] = self._link_text(self.base, visuals)

    def _link_text(self, name: str, visuals) -> str:
        # The platform's plate is its mass (steel, assumed); the links that carry members have none
        # of their own: the members' material density is their mass (docs/format.md 3.7, counted once).
        plates = [v for v in visuals if v[1] == "platform"]
        text = f'  <link name="{name}">\n' + (plate_inertial(plates) if plates else "")
        for k, (geometry, material, xyz, R) in enumerate(visuals):
            angles = (0.0, 0.0, 0.0) if R is None else rpy(R)
            text += (f'    <visual name="{name}_v{k}">\n'
                     f'      <origin xyz="{numbers(micron(c) for c in xyz)}" rpy="{numbers(micron(a) for a in angles)}"/>\n'
                     f'      <geometry>{geometry}</geometry>\n      <material name="{material}"/>\n'
                     f'    </visual>\n')
        return text + "  </link>\n"

    def joint(self, name: str, kind: str, parent: str, child: str, R, p, axis=None, home: float = 0.0,
              limit=None, visuals=()) -> None:
        """Add ``child`` below ``parent`` through joint ``name``.

        Args:
            R, p: the joint frame in the base frame at home, before the joint's own motion
                (rotation (3, 3), point (3,) m).
            axis: the joint axis in the joint frame (revolute, prismatic).
            home: the joint's home value (rad | m); the child's home pose is the joint frame
                moved by it.
            limit: (lower, upper); default ±π for revolute joints, required for prismatic ones.
            visuals: the child link's visuals, in the child's frame.
        """
        if parent not in self.placements:
            raise DesignError(f"joint {name!r}: parent link {parent!r} is not in the tree yet")
        if child in self.placements:
            raise DesignError(f"joint {name!r}: link {child!r} already exists")
        Rp, pp = self.placements[parent]
        R, p = np.asarray(R, float), np.asarray(p, float)
        R_local, p_local = Rp.T @ R, Rp.T @ (p - pp)
        text = (f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n'
                f'    <child link="{child}"/>\n    <origin xyz="{numbers(p_local)}" rpy="{numbers(rpy(R_local))}"/>\n')
        Rc, pc = R, p
        if kind != "fixed":
            a = np.asarray(axis, float)
            text += f'    <axis xyz="{numbers(a)}"/>\n'
            if limit is None:
                if kind == "prismatic":
                    raise DesignError(f"joint {name!r}: a prismatic joint needs limits")
                limit = (-_LIMIT_REVOLUTE, _LIMIT_REVOLUTE)
            text += (f'    <limit lower="{number(limit[0])}" upper="{number(limit[1])}" effort="10000.0" '
                     f'velocity="1.0"/>\n')
            self.home[name] = float(home)
            if kind == "prismatic":
                pc = p + R @ a * home
            else:
                Rc = R @ _axis_rotation(a, home)
        self.parts.append(text + "  </joint>\n")
        self.parts.append(self._link_text(child, visuals))
        self.placements[child] = (Rc, pc)

    def fixed(self, name: str, parent: str, child: str, R, p, visuals=()) -> None:
        """A frame ``child`` fixed to ``parent`` at (R, p) in the base frame at home."""
        self.joint(name, "fixed", parent, child, R, p, visuals=visuals)

    def text(self) -> str:
        materials = "".join(f'  <material name="{n}"><color rgba="{c}"/></material>\n' for n, c in COLOURS.items())
        comment = self.comment.replace("--", "- -")
        return (f'<?xml version="1.0"?>\n<!-- {comment} -->\n<robot name="{self.robot}">\n'
                + materials + "".join(self.parts) + "</robot>\n")


# -- parameters ----------------------------------------------------------------------------------
def check_params(params, positive=(), finite=()) -> None:
    """DesignError naming the first field that is not a finite number (positive where asked)."""
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        if f.name not in positive and f.name not in finite:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise DesignError(f"{type(params).__name__}.{f.name} = {value!r}: expected a finite number")
        if f.name in positive and value <= 0:
            raise DesignError(f"{type(params).__name__}.{f.name} = {value!r}: expected a positive number")


def check_optional_positive(params, name: str) -> None:
    """DesignError unless field ``name`` is None or a positive finite number."""
    value = getattr(params, name)
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise DesignError(f"{type(params).__name__}.{name} = {value!r}: expected None (rigid) or a positive "
                          "finite number")


def actuator_springs(actuators, stiffness) -> dict:
    """``elastic.actuators`` for one axial stiffness on every actuator (empty when None: rigid)."""
    return {} if stiffness is None else {"actuators": {a: float(stiffness) for a in actuators}}


def material(E: float, nu: float, density: float = STEEL_DENSITY) -> dict:
    return {"E": float(E), "nu": float(nu), "density": float(density)}


def plate_inertial(visuals, density: float = STEEL_DENSITY) -> str:
    """The URDF ``<inertial>`` of solid cylinders and boxes (visual tuples of :class:`Tree`), in their link."""
    mass, first, second = 0.0, np.zeros(3), np.zeros((3, 3))
    for geometry, _, xyz, R in visuals:
        nums = [float(x) for value in re.findall(r'"([^"]*)"', geometry) for x in value.split()]
        if geometry.startswith("<cylinder"):
            r, h = nums
            m = density * math.pi * r * r * h
            I_c = np.diag([m * (3 * r * r + h * h) / 12] * 2 + [m * r * r / 2])
        else:
            a, b, c = nums
            m = density * a * b * c
            I_c = m / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
        R = np.eye(3) if R is None else np.asarray(R, float)
        c_ = np.asarray(xyz, float)
        mass, first = mass + m, first + m * c_
        second = second + R @ I_c @ R.T + m * (c_ @ c_ * np.eye(3) - np.outer(c_, c_))
    com = first / mass
    I = second - mass * (com @ com * np.eye(3) - np.outer(com, com))      # about the COM
    return (f'    <inertial>\n      <origin xyz="{numbers(com)}" rpy="0.0 0.0 0.0"/>\n      <mass value="{number(mass)}"/>\n'
            f'      <inertia ixx="{number(I[0, 0])}" ixy="{number(I[0, 1])}" ixz="{number(I[0, 2])}" iyy="{number(I[1, 1])}" '
            f'iyz="{number(I[1, 2])}" izz="{number(I[2, 2])}"/>\n    </inertial>\n')


def solid(d: float) -> dict:
    return {"shape": "solid_circle", "d": float(d)}


def sidecar(header: str, name: str, urdf: str, closures, types, actuated, platform: str, task: dict, home: dict,
            elastic: dict, extra: dict | None = None) -> str:
    """The YAML sidecar text (docs/format.md §2), keys in the format's order; ``urdf`` is the URDF's
    file name beside the YAML (as :func:`pmstiff.machines.gallery.write` writes them)."""
    doc = {"name": name, "urdf": urdf, "closed_loop": [list(c) for c in closures], "type": list(types),
           "name_mot": list(actuated), "platform": platform, "task": task,
           "home": {k: float(v) + 0.0 for k, v in home.items()}, "elastic": elastic}
    if extra:
        doc.update(extra)
    body = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)
    return "".join(f"# {line}\n" for line in header.splitlines()) + body
