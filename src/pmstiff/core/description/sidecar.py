"""The machine description: a URDF and its YAML sidecar (docs/format.md), parsed and checked.

:func:`parse` turns the YAML text into a frozen :class:`Description`; :func:`check_names`
checks every frame and joint it names against the URDF model's names. Every error names the
file, the key and what was expected. No Pinocchio here: the model is built in
:mod:`pmstiff.core.kinematics.model`.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ...errors import InputError
from .elastic_spec import JointCompliance, Member, parse_elastic
from .elastic_spec import number as _number
from .mass_spec import Payload, parse_payload
from .urdf_check import check_urdf

__all__ = ["Closure", "Task", "Tool", "Member", "JointCompliance", "Description", "parse", "check_names", "load_yaml",
           "digest"]

JOINT_TYPES = ("SPHERICAL", "FIXED", "CARDAN", "UJOINT_XY", "UJOINT_XZ", "UJOINT_YX", "UJOINT_YZ",
               "UJOINT_ZX", "UJOINT_ZY")
TASK_COORDINATES = ("x", "y", "z", "rx", "ry", "rz")
_TOP_KEYS = ("urdf", "name", "closed_loop", "type", "name_mot", "actuated", "joint_name", "joint_type",
             "platform", "task", "home", "elastic", "flexible_links", "design", "payload", "tool")


@dataclass(frozen=True)
class Closure:
    """Two frames that coincide when the loops are closed: ``6d`` welds them, ``3d`` joins origins."""

    frame1: str
    frame2: str
    kind: str


@dataclass(frozen=True)
class Task:
    """The platform coordinates the actuators control (format.md 2.3)."""

    frame: str
    coordinates: tuple[str, ...]
    rotation_order: str


@dataclass(frozen=True)
class Tool:
    """The tool point (format.md 2.4): a URDF ``frame`` on the platform, or an ``offset`` (m) with an
    orientation ``rpy`` (rad, R = Rz·Ry·Rx as in URDF) from the platform frame."""

    frame: str | None = None
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Description:
    """Everything a YAML sidecar says, validated (names not yet checked against the URDF)."""

    name: str
    source: str
    urdf_text: str
    urdf_source: str
    closures: tuple[Closure, ...]
    actuators: tuple[str, ...]
    joint_types: tuple[tuple[str, str], ...]
    platform: str | None
    task: Task | None
    home: tuple[tuple[str, float], ...]
    members: tuple[Member, ...]
    joint_compliances: tuple[JointCompliance, ...]
    actuator_stiffness: tuple[tuple[str, float], ...]
    has_elastic: bool
    payload: Payload | None = None
    tool: Tool | None = None
    metadata: dict = field(default_factory=dict, compare=False, hash=False)
    yaml_text: str = field(default="", compare=False, hash=False, repr=False)

    def digest(self) -> str:
        """12 hex digits naming both files of the description (:func:`digest`)."""
        return digest(self.urdf_text, self.yaml_text)


def digest(urdf_text: str, yaml_text: str) -> str:
    """12 hex digits of the SHA-256 of a description's two texts, URDF then YAML sidecar."""
    h = hashlib.sha256()
    for text in (urdf_text, yaml_text):
        data = text.encode("utf-8")
        h.update(len(data).to_bytes(8, "little") + data)         # the length keeps the split unambiguous
    return h.hexdigest()[:12]


def load_yaml(yaml_text: str, source: str) -> dict:
    """The YAML mapping of a sidecar.

    Raises:
        InputError: not YAML, or not a mapping.
    """
    try:
        data = yaml.safe_load(yaml_text)
    except yaml.YAMLError as exc:
        raise InputError(f"{source}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise InputError(f"{source}: got a {type(data).__name__}; expected a YAML mapping of keys "
                         "(closed_loop, name_mot, platform, ...; docs/format.md)")
    return data


def parse(yaml_text: str, source: str = "<yaml>", urdf_text: str | None = None,
          base_dir: str | Path | None = None, urdf_source: str | None = None) -> Description:
    """Parse a sidecar. Without ``urdf_text``, the file named by its ``urdf`` key is read.

    Args:
        yaml_text: the sidecar.
        source: its name in error messages (the file path).
        urdf_text: the URDF, or ``None`` to read ``base_dir / <urdf key>``.
        base_dir: where relative paths of the sidecar start (default: the current directory).
        urdf_source: the URDF's name in messages.

    Raises:
        InputError: any malformed key (the message names ``source`` and the key), or a malformed URDF
            (:func:`pmstiff.core.description.urdf_check.check_urdf`).
    """
    data = load_yaml(yaml_text, source)
    unknown = sorted(k for k in data if k not in _TOP_KEYS and not str(k).startswith("x-"))
    if unknown:
        raise InputError(f"{source}: unknown key(s) {unknown}; expected keys among {list(_TOP_KEYS)} "
                         "(or `x-...` for notes)")
    where = lambda key: f"{source}: key {key}"
    if urdf_text is None:
        if "urdf" not in data:
            raise InputError(f"{source}: no URDF given and no key urdf; expected the URDF path "
                             "(relative to the YAML) or Mechanism.load(yaml, urdf=...)")
        path = Path(base_dir or ".") / _string(data["urdf"], where("urdf"))
        try:
            urdf_text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise InputError(f"{where('urdf')}: cannot read {str(path)!r} ({exc.strerror}); expected "
                             "a URDF file path relative to the YAML file") from None
        except UnicodeDecodeError as exc:
            raise InputError(f"{where('urdf')}: cannot read {str(path)!r}: not UTF-8 text (byte "
                             f"0x{exc.object[exc.start]:02x} at position {exc.start}); expected a URDF (XML text)") \
                from None
        urdf_source = str(path)
    closures = _closures(data, where)
    if ("name_mot" in data) == ("actuated" in data):
        raise InputError(f"{source}: expected exactly one of the keys `name_mot` or `actuated` "
                         "(the actuated joints, in order)")
    act_key = "name_mot" if "name_mot" in data else "actuated"
    actuators = tuple(_names(data[act_key], where(act_key)))
    if len(set(actuators)) != len(actuators):
        raise InputError(f"{where(act_key)}: {list(actuators)} names a joint twice; expected distinct joints")
    names = _names(data.get("joint_name", []), where("joint_name"))
    types = _names(data.get("joint_type", []), where("joint_type"))
    if len(names) != len(types):
        raise InputError(f"{source}: `joint_name` has {len(names)} entries and `joint_type` {len(types)}; "
                         "expected lists of equal length")
    for k, t in enumerate(types):
        if t.upper() not in JOINT_TYPES:
            raise InputError(f"{where(f'joint_type[{k}]')}: got {t!r}; expected one of {list(JOINT_TYPES)}")
    platform = data.get("platform")
    if platform is not None:
        platform = _string(platform, where("platform"))
    task = _task(data.get("task"), platform, where)
    home = _home(data.get("home", {}), where)
    elastic = data.get("elastic")
    members, joints, act_k = parse_elastic(elastic, data.get("flexible_links"), source)
    meta = {k: v for k, v in data.items() if k == "design" or str(k).startswith("x-")}
    check_urdf(urdf_text, urdf_source or "<urdf>")            # before Pinocchio's parser prints its own errors
    return Description(
        name=str(data.get("name", "")), source=source, urdf_text=urdf_text,
        urdf_source=urdf_source or "<urdf>", closures=closures, actuators=actuators,
        joint_types=tuple((n, t.upper()) for n, t in zip(names, types)), platform=platform, task=task,
        home=home, members=members, joint_compliances=joints, actuator_stiffness=act_k,
        has_elastic=elastic is not None or data.get("flexible_links") is not None,
        payload=parse_payload(data.get("payload"), source), tool=_tool(data.get("tool"), platform, where),
        metadata=meta, yaml_text=yaml_text)


def check_names(desc: Description, frames: set[str], joints: set[str], urdf_joints: set[str]) -> None:
    """Every frame and joint the sidecar names exists in the (rebuilt) model.

    Args:
        frames: frame names of the model; joints: its movable joint names; urdf_joints: every
            joint name of the URDF (``joint_name`` may name fixed ones).

    Raises:
        InputError: naming the file, the key and the unknown name.
    """
    src = desc.source

    def frame(name: str, key: str) -> None:
        if name not in frames:
            raise InputError(f"{src}: key {key}: frame {name!r} is not in the URDF {desc.urdf_source}; "
                             f"expected a link or joint name ({_some(frames)})")

    def joint(name: str, key: str) -> None:
        if name not in joints:
            raise InputError(f"{src}: key {key}: joint {name!r} is not a movable joint of the URDF "
                             f"{desc.urdf_source}; expected one of {sorted(joints)}")

    for k, n in enumerate(desc.joint_types):
        if n[0] not in urdf_joints:
            raise InputError(f"{src}: key joint_name[{k}]: joint {n[0]!r} is not in the URDF "
                             f"{desc.urdf_source}; expected one of {sorted(urdf_joints)}")
    for k, c in enumerate(desc.closures):
        frame(c.frame1, f"closed_loop[{k}][0]")
        frame(c.frame2, f"closed_loop[{k}][1]")
    for k, a in enumerate(desc.actuators):
        joint(a, f"name_mot[{k}]")
    if desc.platform is not None:
        frame(desc.platform, "platform")
    if desc.task is not None:
        frame(desc.task.frame, "task.frame")
    for name, _ in desc.home:
        joint(name, f"home.{name}")
    if desc.tool is not None and desc.tool.frame is not None:
        frame(desc.tool.frame, "tool.frame")
    if desc.payload is not None:
        if desc.payload.frame is None and desc.platform is None:
            raise InputError(f"{src}: key payload.frame: missing and no `platform`; expected a frame name")
        frame(desc.payload.frame or desc.platform, "payload.frame")
    for k, m in enumerate(desc.members):
        frame(m.from_frame, f"elastic.members[{k}].from ({m.name})")
        frame(m.to_frame, f"elastic.members[{k}].to ({m.name})")
    for jc in desc.joint_compliances:
        joint(jc.joint, f"elastic.joints.{jc.joint}")
    for name, _ in desc.actuator_stiffness:
        joint(name, f"elastic.actuators.{name}")
        if name not in desc.actuators:
            raise InputError(f"{src}: key elastic.actuators.{name}: joint {name!r} is not actuated; "
                             f"expected one of name_mot {list(desc.actuators)}")


# -- pieces ---------------------------------------------------------------------------------
def _some(names: set[str]) -> str:
    names = sorted(names)
    return ", ".join(names[:12]) + (", ..." if len(names) > 12 else "")


def _string(value, where: str) -> str:
    if not isinstance(value, str) or not value:
        raise InputError(f"{where}: got {value!r}; expected a name (a non-empty string)")
    return value


def _names(value, where: str) -> list[str]:
    if not isinstance(value, (list, tuple)):
        raise InputError(f"{where}: got {value!r}; expected a list of names")
    return [_string(v, f"{where}[{k}]") for k, v in enumerate(value)]


def _closures(data: dict, where) -> tuple[Closure, ...]:
    pairs = data.get("closed_loop")
    if pairs is None:
        raise InputError(f"{where('closed_loop')}: missing; expected a list of frame-name pairs "
                         "(an empty list for a serial machine)")
    if not isinstance(pairs, list):
        raise InputError(f"{where('closed_loop')}: got {pairs!r}; expected a list of frame-name pairs")
    kinds = data.get("type", ["6d"] * len(pairs))
    if not isinstance(kinds, list) or len(kinds) != len(pairs):
        raise InputError(f"{where('type')}: got {kinds!r}; expected a list of {len(pairs)} entries "
                         "'6d' or '3d', one per closed_loop pair")
    out = []
    for k, (pair, kind) in enumerate(zip(pairs, kinds)):
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            raise InputError(f"{where(f'closed_loop[{k}]')}: got {pair!r}; expected a pair [frame_a, frame_b]")
        a, b = (_string(n, where(f"closed_loop[{k}]")) for n in pair)
        if not isinstance(kind, str) or kind.lower() not in ("6d", "3d"):
            raise InputError(f"{where(f'type[{k}]')}: got {kind!r}; expected '6d' or '3d' (any case)")
        out.append(Closure(a, b, kind.lower()))
    return tuple(out)


def _task(spec, platform, where) -> Task | None:
    if spec is None:
        return None
    if not isinstance(spec, dict):
        raise InputError(f"{where('task')}: got {spec!r}; expected a mapping with `coordinates`")
    extra = sorted(set(spec) - {"frame", "coordinates", "rotation_order"})
    if extra:
        raise InputError(f"{where('task')}: unknown key(s) {extra}; expected frame, coordinates, rotation_order")
    frame = spec.get("frame", platform)
    if frame is None:
        raise InputError(f"{where('task.frame')}: missing and no `platform`; expected a frame name")
    coords = _names(spec.get("coordinates", []), where("task.coordinates"))
    if not coords or any(c not in TASK_COORDINATES for c in coords) or len(set(coords)) != len(coords):
        raise InputError(f"{where('task.coordinates')}: got {coords!r}; expected distinct names among "
                         f"{list(TASK_COORDINATES)}")
    order = spec.get("rotation_order", "xyz")
    if not isinstance(order, str) or sorted(order) != ["x", "y", "z"]:
        raise InputError(f"{where('task.rotation_order')}: got {order!r}; expected a permutation of 'xyz'")
    return Task(_string(frame, where("task.frame")), tuple(coords), order)


def _tool(spec, platform, where) -> Tool | None:
    if spec is None:
        return None
    if not isinstance(spec, dict):
        raise InputError(f"{where('tool')}: got {spec!r}; expected a mapping with `frame` (a URDF frame on the "
                         "platform) or `offset` ([x, y, z] in the platform frame, m, and optionally `rpy`)")
    extra = sorted(set(spec) - {"frame", "offset", "rpy"})
    if extra:
        raise InputError(f"{where('tool')}: unknown key(s) {extra}; expected frame, or offset and rpy")
    if ("frame" in spec) == ("offset" in spec):
        raise InputError(f"{where('tool')}: got keys {sorted(spec)}; expected exactly one of `frame` (a URDF "
                         "frame on the platform) or `offset` ([x, y, z] in the platform frame, m)")
    if platform is None:
        raise InputError(f"{where('tool')}: the tool sits on the platform, but there is no key platform; "
                         "expected `platform: FRAME` too")
    if "frame" in spec:
        if "rpy" in spec:
            raise InputError(f"{where('tool.rpy')}: given with `tool.frame`; the frame has its own orientation "
                             "(rpy goes with `offset`)")
        return Tool(frame=_string(spec["frame"], where("tool.frame")))
    return Tool(offset=_triple(spec["offset"], where("tool.offset"), "m"),
                rpy=_triple(spec.get("rpy", [0.0, 0.0, 0.0]), where("tool.rpy"), "rad"))


def _triple(value, where: str, unit: str) -> tuple[float, float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise InputError(f"{where}: got {value!r}; expected a list of three numbers [x, y, z] ({unit})")
    out = tuple(_number(v, f"{where}[{k}]") for k, v in enumerate(value))
    if not all(math.isfinite(x) for x in out):
        raise InputError(f"{where}: got {value!r}; expected three finite numbers ({unit})")
    return out


def _home(spec, where) -> tuple[tuple[str, float], ...]:
    if not isinstance(spec, dict):
        raise InputError(f"{where('home')}: got {spec!r}; expected a mapping joint name: value (rad | m)")
    return tuple((_string(k, where("home")), _number(v, where(f"home.{k}"))) for k, v in spec.items())
