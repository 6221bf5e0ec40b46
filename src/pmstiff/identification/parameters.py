"""Elastic parameters chosen by name from a description, and the description with new values.

A parameter is one positive value that the fit estimates. It is one described value or a group of
them that share one value ("all six legs share one actuator stiffness"). Elementary names:

- ``actuator:JOINT`` — the stiffness of a compliant actuator (``elastic.actuators``), N/m | N·m/rad;
- ``joint:JOINT:AXIS`` — one axis of a joint's bearing stiffness (``elastic.joints``, given as six
  numbers), AXIS one of x, y, z (N/m), rx, ry, rz (N·m/rad);
- ``joint:JOINT`` — a factor (start 1) on the joint's whole bearing stiffness (any 6×6);
- ``member:NAME:E`` / ``member:NAME:G`` — a member's Young's / shear modulus (Pa);
- ``material:NAME:E`` / ``material:NAME:G`` — a named material's modulus, for every member made of it.

Changing E leaves G as described (and the reverse); ν keeps setting the shear coefficients only
(docs/format.md 3.3). New values are written into the sidecar's YAML text, so the fitted machine is
the same kind of file the user wrote (:func:`fitted_yaml`).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
import yaml

from ..core.description.sidecar import load_yaml
from ..errors import InputError

__all__ = ["Parameter", "Item", "parse_parameters", "fitted_yaml", "with_values", "AXES"]

AXES = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class Item:
    """One described value a parameter sets: ``kind`` actuator | joint_axis | joint | member_E | member_G,
    ``target`` the actuator, joint or member name, ``axis`` (joint_axis: 0–5), ``start`` its described value."""

    kind: str
    target: str
    axis: int
    start: float
    name: str


@dataclass(frozen=True)
class Parameter:
    """A fitted value: ``label``, the ``items`` it sets (one value for all), its ``start`` (the described
    value; a group's geometric mean) and ``unit``."""

    label: str
    items: tuple[Item, ...]
    start: float
    unit: str


def _unit(kind: str, mech, target: str) -> str:
    if kind in ("member_E", "member_G"):
        return "Pa"
    if kind == "joint":
        return "factor"
    if kind == "joint_axis":
        return ""                                           # set by the axis
    jid = int(mech.model.getJointId(target))
    return "N/m" if "P" in mech.model.joints[jid].shortname().replace("Planar", "") else "N·m/rad"


def _items(name, mech) -> list[Item]:
    """The described values one elementary name sets. Raises: InputError (unknown or not described)."""
    if not isinstance(name, str):
        raise InputError(f"parameter {name!r}: expected a name such as 'actuator:leg1_p', 'joint:J:rx', "
                         "'member:leg1:E' or 'material:steel:E'")
    parts = name.split(":")
    kind = parts[0]
    d = mech.description
    if kind == "actuator" and len(parts) == 2:
        k = dict(d.actuator_stiffness)
        if parts[1] not in k:
            raise InputError(f"parameter {name!r}: {parts[1]!r} is not a compliant actuator of {mech.name}; "
                             f"expected one of {sorted(k)} (elastic.actuators: give a start value there)")
        return [Item("actuator", parts[1], -1, float(k[parts[1]]), name)]
    if kind == "joint" and len(parts) in (2, 3):
        joints = {jc.joint: np.array(jc.stiffness) for jc in d.joint_compliances}
        if parts[1] not in joints:
            raise InputError(f"parameter {name!r}: {parts[1]!r} has no bearing stiffness in {mech.name}; "
                             f"expected one of {sorted(joints)} (elastic.joints)")
        K = joints[parts[1]]
        if len(parts) == 2:
            return [Item("joint", parts[1], -1, 1.0, name)]
        if parts[2] not in AXES:
            raise InputError(f"parameter {name!r}: axis {parts[2]!r}; expected one of {list(AXES)}")
        i = AXES.index(parts[2])
        off = K.copy()
        np.fill_diagonal(off, 0.0)
        if np.count_nonzero(off):
            raise InputError(f"parameter {name!r}: the joint's stiffness is a coupled 6x6 matrix; expected six "
                             f"axis values to fit one axis (or fit 'joint:{parts[1]}', a factor on the matrix)")
        if not math.isfinite(K[i, i]):
            raise InputError(f"parameter {name!r}: axis {parts[2]} is rigid (.inf); expected a finite start "
                             "value in elastic.joints to identify it")
        return [Item("joint_axis", parts[1], i, float(K[i, i]), name)]
    if kind in ("member", "material") and len(parts) == 3 and parts[2] in ("E", "G"):
        if kind == "member":
            members = [m for m in mech.members if m.name == parts[1]]
            known = sorted(m.name for m in mech.members)
        else:
            members = [m for m in mech.members if m.material.name == parts[1]]
            known = sorted({m.material.name for m in mech.members} - {"inline"})
        if not members or (kind == "material" and parts[1] == "inline"):
            raise InputError(f"parameter {name!r}: no {kind} {parts[1]!r} in {mech.name}; expected one of {known}")
        return [Item(f"member_{parts[2]}", m.name, -1, float(getattr(m.material, parts[2])), name) for m in members]
    raise InputError(f"parameter {name!r}: expected 'actuator:JOINT', 'joint:JOINT:AXIS', 'joint:JOINT', "
                     "'member:NAME:E|G' or 'material:NAME:E|G'")


def parse_parameters(mech, parameters) -> tuple[Parameter, ...]:
    """The fitted parameters of ``parameters``: a list whose entries are names (one value each) or lists of
    names (a group sharing one value), or a mapping ``{label: name | [names]}``.

    Raises:
        InputError: an unknown or undescribed name, an empty list, a value named twice, a group mixing units.
    """
    if isinstance(parameters, dict):
        entries = list(parameters.items())
    elif isinstance(parameters, (list, tuple)):
        bad = [p for p in parameters if not isinstance(p, str) and not (isinstance(p, (list, tuple)) and p
                                                                         and all(isinstance(n, str) for n in p))]
        if bad:
            raise InputError(f"parameters: entry {bad[0]!r:.60}; expected a name such as 'actuator:leg1_p' or a "
                             "list of names sharing one value")
        entries = [(p if isinstance(p, str) else "+".join(p), p) for p in parameters]
    else:
        raise InputError(f"parameters = {parameters!r:.80}: expected a list of names (or lists of names sharing one "
                         "value) or a mapping {label: names}")
    if not entries:
        raise InputError("parameters = []: expected at least one parameter name")
    out, seen = [], {}
    for label, spec in entries:
        names = [spec] if isinstance(spec, str) else list(spec) if isinstance(spec, (list, tuple)) else None
        if names is None or not all(isinstance(n, str) for n in names):
            raise InputError(f"parameter group {label!r}: {spec!r:.60}; expected a name or a list of names")
        if not names:
            raise InputError(f"parameter group {label!r} is empty; expected names")
        items = [it for n in names for it in _items(n, mech)]
        for it in items:
            key = (it.kind, it.target, it.axis)
            if key in seen:
                raise InputError(f"parameter {it.name!r} sets {it.target!r} ({it.kind}) already set by "
                                 f"{seen[key]!r}; expected each described value in one parameter")
            seen[key] = it.name
        units = {(it.kind.startswith("member"), "factor" if it.kind == "joint" else
                  (AXES[it.axis].startswith("r") if it.kind == "joint_axis" else it.kind)) for it in items}
        if len(units) > 1:
            raise InputError(f"parameter group {label!r} mixes kinds of values ({sorted(i.name for i in items)}); "
                             "expected values of one kind and unit to share one value")
        starts = {it.start for it in items}
        start = starts.pop() if len(starts) == 1 else float(np.exp(np.mean([np.log(it.start) for it in items])))
        it0 = items[0]
        unit = ("N/m" if it0.axis < 3 else "N·m/rad") if it0.kind == "joint_axis" else _unit(it0.kind, mech, it0.target)
        out.append(Parameter(str(label), tuple(items), start, unit))
    return tuple(out)


def fitted_yaml(mech, params: tuple[Parameter, ...], values) -> str:
    """The sidecar's YAML text with each parameter's items set to its value (SI), comments not kept.

    A ``material:NAME:…`` parameter sets the named material; members whose material is a shared name get
    their own copy of it when only they change (``member:…``).
    """
    data = copy.deepcopy(load_yaml(mech.description.yaml_text, mech.description.source))
    el = data.setdefault("elastic", {}) if "elastic" in data or "flexible_links" not in data else data.get("elastic")
    materials = (el or {}).get("materials") or {}
    member_specs = {}
    for spec in (el or {}).get("members", []) or []:
        member_specs[spec.get("name")] = spec
    for name, spec in (data.get("flexible_links") or {}).items():
        member_specs[str(name)] = spec
    by_name = {m.name: m for m in mech.members}
    for p, v in zip(params, values):
        for it in p.items:
            if it.kind == "actuator":
                el["actuators"][it.target] = float(v)
            elif it.kind == "joint_axis":
                stiffness = el["joints"][it.target]["stiffness"]
                if isinstance(stiffness[it.axis], list):            # a diagonal 6x6 written as a matrix
                    stiffness[it.axis][it.axis] = float(v)
                else:
                    stiffness[it.axis] = float(v)
            elif it.kind == "joint":
                K = el["joints"][it.target]["stiffness"]
                # float(): YAML 1.1 leaves 1.0e9 a string, which the parser reads as that number.
                scale = lambda x: float(x) if math.isinf(float(x)) else float(x) * float(v)
                el["joints"][it.target]["stiffness"] = [[scale(x) for x in r] if isinstance(r, list) else scale(r)
                                                        for r in K]
            elif it.name.startswith("material:") and isinstance(member_specs[it.target]["material"], str):
                entry = materials[member_specs[it.target]["material"]]       # the named material itself
                entry.setdefault("G", by_name[it.target].material.G)
                entry[it.kind[-1]] = float(v)
            else:
                spec = member_specs[it.target]
                mat = by_name[it.target].material
                current = spec["material"]
                if isinstance(current, str):
                    current = dict(materials[current])
                current = {k: val for k, val in current.items()}
                current.setdefault("G", mat.G)              # E alone changes: G stays as described
                current.setdefault("nu", mat.nu)            # ν keeps setting the shear coefficients
                current[it.kind[-1]] = float(v)
                spec["material"] = current
    text = yaml.safe_dump(data, sort_keys=False, width=120, default_flow_style=None)
    return f"# {mech.description.source}, elastic values fitted by pmstiff.identify (docs/identify.md)\n" + text


def with_values(mech, parameters, values):
    """``mech`` with the described values of ``parameters`` (names as :func:`parse_parameters`) set to ``values``
    (SI), built from the edited YAML text: a "true" machine for a study, or a what-if.

    Raises:
        InputError: as :func:`parse_parameters`, a count of values that does not match, or values that are not
            finite and positive.
    """
    from ..core.mechanism import Mechanism  # deferred: pinocchio
    params = parse_parameters(mech, parameters)
    try:
        v = np.array(values, float).ravel()
    except (TypeError, ValueError):
        v = np.zeros(0)
    if v.shape != (len(params),) or not (np.isfinite(v) & (v > 0)).all():
        raise InputError(f"values = {values!r:.80}: expected {len(params)} finite positive numbers (SI), one per "
                         "parameter")
    return Mechanism.from_texts(mech.description.urdf_text, fitted_yaml(mech, params, v),
                                source=f"{mech.description.source} (with values)")
