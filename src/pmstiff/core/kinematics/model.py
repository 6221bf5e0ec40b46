"""The Pinocchio model of a description: joint rebuilding, topology, frame Jacobians per pose.

URDF knows no spherical or universal joint. A sidecar's ``joint_name``/``joint_type`` (Gepetto's
convention) turns URDF joints into ``SPHERICAL`` (quaternion, nq 4, nv 3), ``FIXED`` or a
universal joint ``UJOINT_ab`` (Pinocchio's JointModelUniversal: about the joint frame's axis a,
then the moved axis b). FIXED is done in the URDF text; the others make the joint a
``continuous`` placeholder first, so that it exists whatever its URDF type, and then replace
its joint model while every joint and frame keeps its index.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

from ...errors import InputError
from ..description.mass_spec import check_urdf_inertials
from ..description.urdf_check import parse_xml

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def urdf_joints(urdf_text: str, source: str) -> dict[str, str]:
    """``{joint name: URDF type}`` of every joint in the URDF text.

    Raises:
        InputError: not parseable XML.
    """
    return {j.get("name"): j.get("type") for j in parse_xml(urdf_text, source).iter("joint")}


def build_model(urdf_text: str, joint_types: tuple[tuple[str, str], ...], source: str) -> pin.Model:
    """The Pinocchio model of the URDF tree with the rebuilt joints.

    The URDF is checked first (:func:`check_axes`, :func:`pmstiff.core.description.mass_spec.check_urdf_inertials`):
    Pinocchio's parser would log a malformed ``<inertial>`` and drop it, and take a zero axis.

    Raises:
        InputError: the URDF does not parse, has a floating/planar joint, a joint axis that is zero
            or not three numbers, a malformed or unphysical ``<inertial>``, or a rebuilt joint is missing.
    """
    kinds = urdf_joints(urdf_text, source)
    for name, kind in kinds.items():
        if kind in ("floating", "planar"):
            raise InputError(f"{source}: joint {name!r} of type {kind!r}; expected revolute, continuous, "
                             "prismatic or fixed (docs/format.md section 1)")
    root = parse_xml(urdf_text, source)
    replace = {}
    if joint_types:
        by_name = {j.get("name"): j for j in root.iter("joint")}
        for name, kind in joint_types:
            j = by_name[name]
            if kind == "FIXED":
                j.set("type", "fixed")
                continue
            j.set("type", "continuous")
            for tag in ("axis", "limit"):
                for e in j.findall(tag):
                    j.remove(e)
            if kind == "SPHERICAL":
                replace[name] = pin.JointModelSpherical()
            else:
                a, b = ("XY" if kind == "CARDAN" else kind.split("_")[1])
                replace[name] = pin.JointModelUniversal(np.array(_AXES[a]), np.array(_AXES[b]))
        urdf_text = ET.tostring(root, encoding="unicode")
    check_axes(root, source)
    check_urdf_inertials(root, source)
    try:
        model = pin.buildModelFromXML(urdf_text)
    except (RuntimeError, ValueError) as exc:
        raise InputError(f"{source}: Pinocchio cannot read the URDF ({exc})") from None
    return _replace_joints(model, replace) if replace else model


def check_axes(root, source: str) -> None:
    """Every revolute, continuous and prismatic joint's ``<axis xyz>`` of a parsed URDF: three finite
    numbers, not all zero (URDF's default, without ``<axis>``, is 1 0 0).

    Raises:
        InputError: naming ``source``, the joint and the axis.
    """
    for j in root.iter("joint"):
        kind = j.get("type")
        axis = j.find("axis")
        if kind not in ("revolute", "continuous", "prismatic") or axis is None:
            continue
        text = axis.get("xyz")
        try:
            values = np.array([float(v) for v in (text or "").split()])
        except ValueError:
            values = None
        if values is None or values.shape != (3,) or not np.isfinite(values).all() or not np.abs(values).max() > 0:
            raise InputError(f"{source}: joint {j.get('name')!r} ({kind}) has <axis xyz={text!r}>; expected the "
                             "direction of its axis in the joint frame: three finite numbers, not all zero")


def _replace_joints(model: pin.Model, replace: dict) -> pin.Model:
    new = pin.Model()
    new.name = model.name
    for j in range(1, model.njoints):
        name = model.names[j]
        jm = model.joints[j]
        if name in replace:
            r = replace[name]
            jid = new.addJoint(model.parents[j], r, model.jointPlacements[j], name)
        else:
            iq, nq, iv, nv = jm.idx_q, jm.nq, jm.idx_v, jm.nv
            jid = new.addJoint(model.parents[j], jm, model.jointPlacements[j], name,
                               model.effortLimit[iv:iv + nv], model.velocityLimit[iv:iv + nv],
                               model.lowerPositionLimit[iq:iq + nq], model.upperPositionLimit[iq:iq + nq])
        assert jid == j
        new.appendBodyToJoint(jid, model.inertias[j], pin.SE3.Identity())
    for f in list(model.frames)[1:]:
        new.addFrame(pin.Frame(f.name, f.parentJoint, f.parentFrame, f.placement, f.type, f.inertia), False)
    return new


def frame_id(model: pin.Model, name: str) -> int:
    """Frame index of ``name`` (a plain int: Boost.Python refuses numpy ints)."""
    return int(model.getFrameId(name))


def chain_of(model: pin.Model, joint: int) -> tuple[int, ...]:
    """Movable joints from the root to ``joint`` (included), root first."""
    return tuple(int(j) for j in model.supports[joint] if j > 0)


def subtree(model: pin.Model, joint: int) -> frozenset[int]:
    """``joint`` and every joint below it."""
    return frozenset(int(j) for j in model.subtrees[joint])


def frames_below(model: pin.Model, fid: int) -> frozenset[int]:
    """``fid`` and every frame hung below it in the frame tree (``parentFrame``), across joints.

    Pinocchio merges the links of fixed joints into one body, but each frame keeps its URDF
    parent: this is the URDF subtree of the link or joint ``fid``.
    """
    children: dict[int, list[int]] = {}
    for k, f in enumerate(model.frames):
        if k:
            children.setdefault(int(f.parentFrame), []).append(k)
    out, todo = set(), [fid]
    while todo:
        k = todo.pop()
        out.add(k)
        todo.extend(children.get(k, ()))
    return frozenset(out)


def carried_by_member(model: pin.Model, from_id: int, to_id: int, tol: float) -> tuple[frozenset, frozenset]:
    """What a member's deflection at frame ``to_id`` moves (docs/format.md 3.1).

    A member carries the URDF subtree of its ``to`` frame, and besides, on a single body, the
    frames at the point ``to`` and what hangs from joints located there. When ``from`` and ``to``
    lie on different bodies that is the whole body of ``to`` and everything below it.

    Returns:
        (joints, frames): the joints whose bodies (and frames) it carries, and the frames on the
        body of ``to`` that it carries besides.
    """
    f_to = model.frames[to_id]
    j_from, j_to = int(model.frames[from_id].parentJoint), int(f_to.parentJoint)
    if j_from != j_to:
        return subtree(model, j_to), frozenset()
    p = f_to.placement.translation
    below = frames_below(model, to_id)
    joint_frame = {int(f.parentJoint): k for k, f in enumerate(model.frames) if f.type == pin.FrameType.JOINT}
    joints = set()
    for j in range(1, model.njoints):
        if model.parents[j] == j_to and (joint_frame.get(j) in below or
                                         np.linalg.norm(model.jointPlacements[j].translation - p) <= tol):
            joints |= subtree(model, j)
    frames = frozenset(k for k, f in enumerate(model.frames) if int(f.parentJoint) == j_to and
                       (k in below or np.linalg.norm(f.placement.translation - p) <= tol))
    return frozenset(joints), frames


def is_carried(model: pin.Model, carried: tuple[frozenset, frozenset], fid: int) -> bool:
    """Whether the frame ``fid`` moves with a deflection that carries ``carried``."""
    joints, frames = carried
    return int(model.frames[fid].parentJoint) in joints or fid in frames


def length_scale(model: pin.Model) -> float:
    """A size of the machine (m): the largest joint or frame offset in the tree, 1 when none."""
    sizes = [np.linalg.norm(model.jointPlacements[j].translation) for j in range(1, model.njoints)]
    sizes += [np.linalg.norm(f.placement.translation) for f in model.frames]
    big = max(sizes, default=0.0)
    return float(big) if big > 0 else 1.0


def slides(joint) -> bool:
    """Whether a Pinocchio joint model is prismatic (PX, PY, PZ, PrismaticUnaligned)."""
    return joint.shortname().startswith("JointModelP")


def velocity_scale(model: pin.Model, length: float) -> np.ndarray:
    """``(nv,)`` scale of each velocity coordinate: ``length`` for prismatic axes, 1 for rotations.

    A prismatic coordinate times this has the unit of a rotation (m / m), so SVD tolerances
    on ``J·diag(scale)`` with linear rows divided by ``length`` do not depend on units.
    """
    out = np.ones(model.nv)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if slides(jm):
            out[jm.idx_v:jm.idx_v + jm.nv] = length
    return out


def joint_values(model: pin.Model, name: str, value: float) -> tuple[int, np.ndarray]:
    """``(idx_q, q entries)`` that set a one-DoF joint to ``value`` (rad | m).

    Raises:
        InputError: the joint has more than one degree of freedom.
    """
    jm = model.joints[model.getJointId(name)]
    if jm.nv != 1:
        raise InputError(f"joint {name!r} has {jm.nv} degrees of freedom; expected a revolute, "
                         "continuous or prismatic joint for an actuator or a `home` value")
    if jm.nq == 2:                                            # continuous: (cos, sin)
        return jm.idx_q, np.array([np.cos(value), np.sin(value)])
    return jm.idx_q, np.array([value])


def joint_value(model: pin.Model, name: str, q: np.ndarray) -> float:
    """The value (rad | m) of a one-DoF joint in ``q``."""
    jm = model.joints[model.getJointId(name)]
    if jm.nq == 2:
        return float(np.arctan2(q[jm.idx_q + 1], q[jm.idx_q]))
    return float(q[jm.idx_q])
