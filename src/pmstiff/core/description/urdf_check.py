"""The URDF checked in Python before Pinocchio reads it.

Pinocchio parses a URDF with urdfdom, which writes its complaints to the C++ standard error before the
parser gives up (``Error: Failed to build tree: parent link [x] of joint [y] not found ... at line 262 in
model.cpp``) or, for a ``<visual>``, goes on without it. So what urdfdom refuses or drops is refused here
first, as one :class:`~pmstiff.errors.InputError` naming the file, the element and what was expected:
XML that is not well formed, a root that is not ``<robot name>``, links and joints without a name or
named twice, a joint type urdfdom does not know, a parent or child link that is not defined, a link with
two parent joints, not exactly one root link, a revolute or prismatic joint without ``<limit>``, the
numbers of ``<origin>``, ``<limit>``, ``<dynamics>``, ``<safety_controller>``, ``<calibration>`` and
``<mimic>``, and a visual or collision geometry urdfdom cannot read. Joint axes and ``<inertial>`` are
checked where the model is built (:func:`pmstiff.core.kinematics.model.check_axes`,
:func:`pmstiff.core.description.mass_spec.check_urdf_inertials`).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET

from ...errors import InputError

__all__ = ["check_urdf", "parse_xml"]

JOINT_KINDS = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: per joint child element: (numbers it must have, numbers it may have); urdfdom refuses the joint otherwise
_JOINT_NUMBERS = {"limit": (("effort", "velocity"), ("lower", "upper")),
                  "safety_controller": (("k_velocity",), ("soft_lower_limit", "soft_upper_limit", "k_position")),
                  "calibration": ((), ("rising", "falling")),
                  "dynamics": ((), ("damping", "friction")),
                  "mimic": ((), ("multiplier", "offset"))}
#: geometry element: (its attributes, how many numbers each holds)
_GEOMETRY = {"box": {"size": 3}, "cylinder": {"radius": 1, "length": 1}, "sphere": {"radius": 1},
             "mesh": {"filename": 0}}
#: a vector attribute with a tab or a line break in it, which urdfdom does not take for a separator
_SPLIT_VECTOR = re.compile(r"""\b(xyz|rpy|rgba|size|scale)\s*=\s*["']([^"']*[\t\r\n][^"']*)["']""")
# what urdfdom's C++ reads as a double: ASCII digits, nothing after the number
_NUMBER = re.compile(r" *[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", re.ASCII)


def parse_xml(urdf_text: str, source: str):
    """The URDF's XML root as urdfdom reads it: a default namespace dropped from the tags, prefixes used
    undeclared (xacro's leftovers) declared.

    Raises:
        InputError: not XML, or a vector attribute with a tab or line break (the XML parser would read a
            space there; urdfdom does not).
    """
    broken = _SPLIT_VECTOR.search(urdf_text)               # the XML parser turns these into spaces; urdfdom does not
    if broken:
        raise InputError(f"{source}: {broken.group(1)} = {broken.group(2)!r}: a tab or line break inside the numbers; "
                         "expected them separated by spaces")
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as exc:
        root = _prefixes_declared(urdf_text) if "unbound prefix" in str(exc) else None
        if root is None:
            raise InputError(f"{source}: not a valid URDF (XML error: {exc})") from None
    if root.tag.startswith("{"):                          # a default namespace (xmlns="..."), which urdfdom ignores
        for element in root.iter():
            if isinstance(element.tag, str):
                element.tag = element.tag.split("}", 1)[-1]
    return root


def check_urdf(urdf_text: str, source: str) -> None:
    """Refuse a URDF text that Pinocchio's parser would refuse or read only in part (the module docstring).

    Raises:
        InputError: naming ``source``, the element and what was expected.
    """
    root = parse_xml(urdf_text, source)
    if root.tag != "robot":
        raise InputError(f"{source}: the root element is <{root.tag}>; expected <robot name=\"...\"> (a URDF)")
    if not root.get("name"):
        raise InputError(f"{source}: <robot> has no name; expected <robot name=\"...\">")
    if root.get("version") not in (None, "1.0", "1.1"):
        raise InputError(f"{source}: <robot version={root.get('version')!r}>; expected version 1.0 or 1.1 (or none)")
    seen = set()
    for material in root.findall("material"):
        name = material.get("name")
        if name is None:                                  # urdfdom takes name="" (example-robot-data does)
            raise InputError(f"{source}: a <material> without a name; expected <material name=\"...\">")
        if name in seen:
            raise InputError(f"{source}: material {name!r} is defined twice; expected each material name once")
        seen.add(name)
        _color(material, f"{source}: material {name!r}")
    links = _named(root, "link", source)
    if not links:
        raise InputError(f"{source}: no <link>; expected the links of the machine's tree")
    for name, link in links.items():
        for kind in ("visual", "collision"):
            for element in link.findall(kind):
                _shape(element, f"{source}: link {name!r} <{kind}>")
    parent_of: dict[str, str] = {}
    for name, joint in _named(root, "joint", source).items():
        where = f"{source}: joint {name!r}"
        kind = joint.get("type")
        if kind not in JOINT_KINDS:
            got = "no type" if kind is None else f"type {kind!r}"
            raise InputError(f"{where} has {got}; expected one of {', '.join(JOINT_KINDS)}")
        _origin(joint, where)
        ends = []
        for end in ("parent", "child"):
            element = joint.find(end)
            link = None if element is None else element.get("link")
            if not link:
                raise InputError(f"{where}: no <{end} link=\"...\">; expected the {end} link of the joint")
            if link not in links:
                raise InputError(f"{where}: {end} link {link!r} is not a <link> of the URDF; expected one of "
                                 f"{_some(links)}")
            ends.append(link)
        child = ends[1]
        if child in parent_of:
            raise InputError(f"{where}: link {child!r} is already the child of joint {parent_of[child]!r}; expected "
                             "a tree, one parent joint per link (loops close in the YAML's closed_loop)")
        parent_of[child] = name
        if kind in ("revolute", "prismatic") and joint.find("limit") is None:
            raise InputError(f"{where} ({kind}) has no <limit>; expected <limit lower=... upper=... effort=... "
                             "velocity=...> (effort and velocity may be 0)")
        for tag, (needed, optional) in _JOINT_NUMBERS.items():
            element = joint.find(tag)
            if element is not None:
                _numbers(element, needed, optional, f"{where} <{tag}>")
        dynamics = joint.find("dynamics")
        if dynamics is not None and dynamics.get("damping") is None and dynamics.get("friction") is None:
            raise InputError(f"{where} <dynamics> has neither damping nor friction; expected one of them, or no "
                             "<dynamics>")
        mimic = joint.find("mimic")
        if mimic is not None and not mimic.get("joint"):
            raise InputError(f"{where} <mimic> names no joint; expected <mimic joint=\"...\">")
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        found = f"links {_some(roots)} have no parent joint" if roots else "every link has a parent joint (a loop)"
        raise InputError(f"{source}: {found}; expected one root link, a tree (loops close in the YAML's "
                         "closed_loop)")


def _prefixes_declared(urdf_text: str):
    """The XML root with the namespace prefixes it uses undeclared (xacro's leftovers, which urdfdom
    ignores) declared, or None where that does not make it XML."""
    used = set(re.findall(r"</?([A-Za-z_][\w.-]*):[A-Za-z_]", urdf_text))
    used |= set(re.findall(r"\s([A-Za-z_][\w.-]*):[A-Za-z_][\w.-]*\s*=", urdf_text))
    declared = " ".join(f'xmlns:{p}="urn:undeclared:{p}"' for p in sorted(used - {"xml", "xmlns"}))
    try:
        return ET.fromstring(re.sub(r"<robot\b", f"<robot {declared}", urdf_text, count=1))
    except ET.ParseError:
        return None


def _named(root, tag: str, source: str) -> dict:
    """``{name: element}`` of the ``<tag>`` children of ``<robot>``; InputError on a missing or repeated name."""
    out = {}
    for k, element in enumerate(root.findall(tag)):
        name = element.get("name")
        if not name:
            raise InputError(f"{source}: <{tag}> number {k + 1} has no name; expected <{tag} name=\"...\">")
        if name in out:
            raise InputError(f"{source}: {tag} {name!r} is defined twice; expected each {tag} name once")
        out[name] = element
    return out


def _origin(element, where: str) -> None:
    origin = element.find("origin")
    for key in ("xyz", "rpy"):
        text = None if origin is None else origin.get(key)
        if text is not None:
            _vector(text, 3, f"{where} <origin {key}>")


def _vector(text: str, count: int, where: str) -> None:
    parts = [p for p in text.split(" ") if p]            # urdfdom splits on spaces only (a tab is not one)
    if len(parts) != count or not all(_is_number(p) for p in parts):
        wanted = "a finite number" if count == 1 else f"{count} finite numbers separated by spaces"
        raise InputError(f"{where}: got {text!r}; expected {wanted}")


def _is_number(text: str) -> bool:
    return bool(_NUMBER.fullmatch(text)) and math.isfinite(float(text))


def _numbers(element, needed, optional, where: str) -> None:
    for key in needed:
        if element.get(key) is None:
            raise InputError(f"{where}: no {key}; expected {key}=\"...\" (a number)")
    for key in (*needed, *optional):
        text = element.get(key)
        if text is not None and not _is_number(text):
            raise InputError(f"{where}: {key} = {text!r}; expected a finite number")


def _shape(element, where: str) -> None:
    """A ``<visual>`` or ``<collision>``: its origin, one geometry urdfdom reads, a visual material's name."""
    _origin(element, where)
    geometry = element.find("geometry")
    shape = None if geometry is None or not len(geometry) else geometry[0]
    if shape is None or shape.tag not in _GEOMETRY:
        got = "no <geometry>" if geometry is None else "an empty <geometry>" if shape is None else f"<{shape.tag}>"
        raise InputError(f"{where}: {got}; expected a <geometry> of one of {', '.join(_GEOMETRY)}")
    for key, count in _GEOMETRY[shape.tag].items():
        text = shape.get(key)
        if not text:
            raise InputError(f"{where} <{shape.tag}>: no {key}; expected {key}=\"...\"")
        if count:
            _vector(text, count, f"{where} <{shape.tag} {key}>")
    if shape.tag == "mesh" and shape.get("scale") is not None:
        _vector(shape.get("scale"), 3, f"{where} <mesh scale>")
    material = element.find("material")
    if element.tag == "visual" and material is not None and material.get("name") is None:
        raise InputError(f"{where} <material> has no name; expected <material name=\"...\">")


def _color(material, where: str) -> None:
    """A top-level material's ``<color rgba>``: four finite numbers (urdfdom logs and drops it otherwise; in a
    ``<visual>`` it takes any)."""
    color = material.find("color")
    if color is not None:
        _vector(color.get("rgba", ""), 4, f"{where} <color rgba>")


def _some(names) -> str:
    names = sorted(names)
    return ", ".join(repr(n) for n in names[:8]) + (", ..." if len(names) > 8 else "")
