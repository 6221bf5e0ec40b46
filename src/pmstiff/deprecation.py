"""0.4's calling convention, and the shims that keep 0.3's spellings working for one release.

The convention (STYLE.md): ``q`` first, then the load, then keyword-only options in one order
(``method``, ``on_invalid``, ``gravity``, ``elements``, ``at``). A call written for 0.3, with its options
by position, still runs and gets a ``DeprecationWarning`` that names the keyword spelling; 0.5 drops it.
So does an import by a 0.3 module path (:data:`MOVED`: ``pmstiff.core``'s flat modules went into
subpackages): the old path still imports and names the new one.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

#: The release that drops the 0.3 spellings.
REMOVED_IN = "0.5"


def deprecated(old: str, new: str, stacklevel: int = 3) -> None:
    """One ``DeprecationWarning``: ``old`` is deprecated since 0.4, use ``new``."""
    warnings.warn(f"{old} is deprecated since pmstiff 0.4 and goes in {REMOVED_IN}: use {new}", DeprecationWarning,
                  stacklevel=stacklevel)


def legacy(where: str, given: tuple, order: tuple, /, **current):
    """The option values of a method whose options became keyword-only: ``given`` the extra positional
    arguments of a 0.3-style call (``*_positional`` in the signature), ``order`` their names in 0.3's
    order, ``current`` the keyword values (in the order they are returned). With positional options a
    ``DeprecationWarning`` names the keywords. The shim runs inside the method, so that the method's own
    warnings keep pointing at the caller's line.

    Raises:
        TypeError: more positional options than 0.3 had.
    """
    if not given:
        return tuple(current.values())
    if len(given) > len(order):
        raise TypeError(f"{where}() takes at most {len(order)} options by position (0.3's {', '.join(order)}; "
                        f"{len(given)} given): pass them by keyword")
    names = order[:len(given)]
    current.update(zip(names, given))
    deprecated(f"{where}() with {', '.join(names)} by position",
               f"{where.rsplit('.', 1)[-1]}(..., {', '.join(f'{n}=...' for n in names)})", stacklevel=4)
    return tuple(current.values())


#: 0.3's module paths (under ``pmstiff.``) and where 0.4 put them (issue 25: ``pmstiff.core`` in subpackages).
MOVED = {
    "core.actuators": "core.elasticity.actuators",
    "core.api": "deprecation",
    "core.assembly": "core.kinematics.assembly",
    "core.batch_assembly": "core.kinematics.batch_assembly",
    "core.batchla": "core.stiffness.stacked",
    "core.bearings": "core.elasticity.bearings",
    "core.checks": "checks",
    "core.compensation": "core.machining.compensation",
    "core.conditioning": "core.stiffness.conditioning",
    "core.configuration": "core.kinematics.configuration",
    "core.deformed": "core.loads.deformed",
    "core.description": "core.description.sidecar",
    "core.elastic": "core.elasticity.elastic",
    "core.elastic_spec": "core.description.elastic_spec",
    "core.energy": "core.stiffness.energy",
    "core.energy_rows": "core.stiffness.energy_rows",
    "core.frames": "core.kinematics.frames",
    "core.inertia": "core.loads.inertia",
    "core.kinematics": "core.kinematics.mobility",
    "core.limbs": "core.stiffness.limbs",
    "core.linkage": "core.kinematics.linkage",
    "core.loads": "core.loads.entry",
    "core.mass_spec": "core.description.mass_spec",
    "core.member_modes": "core.modes.member_modes",
    "core.milling": "core.machining.milling",
    "core.mode_record": "core.modes.mode_record",
    "core.model": "core.kinematics.model",
    "core.modes": "core.modes.natural",
    "core.nonlinear": "core.loads.nonlinear",
    "core.path": "core.machining.path",
    "core.path_input": "core.machining.path_input",
    "core.placement": "core.machining.placement",
    "core.plausibility": "core.description.plausibility",
    "core.polygon_section": "core.elasticity.polygon_section",
    "core.refine": "core.loads.refine",
    "core.screws": "core.spatial.screws",
    "core.section": "core.elasticity.section",
    "core.selfweight": "core.loads.selfweight",
    "core.stiffness": "core.stiffness.cartesian",
    "core.tangent": "core.loads.tangent",
    "core.tool": "core.kinematics.tool",
    "core.tree": "core.kinematics.tree",
    "core.tree_inertia": "core.modes.tree_inertia",
    "core.virtual_tree": "core.loads.virtual_tree",
    "fea.frontend": "fea.deform",
    "fea.tools": "fea.opensees",
    "machines.upr_pru.compliance": "machines.upr_pru.beam_compliance",
    "machines.upr_pru.compliant": "machines.upr_pru.joint_compliance",
    "machines.upr_pru.realistic": "machines.upr_pru.catalogue",
}


def _caller_stacklevel() -> int:
    """The ``stacklevel`` of :func:`deprecated` called in a loader's ``exec_module`` (the caller of this)
    that points at the import statement. ``warnings`` does not count the import system's own frames."""
    level, frame = 2, sys._getframe(2)
    while frame is not None:
        name = frame.f_code.co_filename
        if not ("importlib" in name and "_bootstrap" in name):
            if name != __file__:
                return level + 1
            level += 1
        frame = frame.f_back
    return level


class _MovedModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports of a 0.3 module path: a stand-in module that forwards every attribute to the module's new
    home, after one ``DeprecationWarning`` naming it. Consulted last, so only for names that no longer
    exist."""

    def find_spec(self, fullname, path=None, target=None):
        old = fullname.removeprefix("pmstiff.")
        if fullname.startswith("pmstiff.") and old in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        return types.ModuleType(spec.name)

    def exec_module(self, module):
        new = "pmstiff." + MOVED[module.__name__.removeprefix("pmstiff.")]
        deprecated(f"the module {module.__name__}", new, stacklevel=_caller_stacklevel())
        target = importlib.import_module(new)
        module.__getattr__ = lambda name: getattr(target, name)
        module.__dir__ = lambda: dir(target)
        module.__doc__ = f"Moved to :mod:`{new}` in 0.4."


def moved_names(package: str, home: str):
    """A module ``__getattr__`` for a 0.4 package that took the name of a 0.3 module: names of that
    module's public API resolve to ``home`` (the module they now live in), with a ``DeprecationWarning``.
    """
    def __getattr__(name: str):
        if name.startswith("__") or importlib.util.find_spec(f"{package}.{name}") is not None:
            raise AttributeError(name)       # a submodule: the import system loads it
        target = importlib.import_module(home)
        if not hasattr(target, name):
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        deprecated(f"{package}.{name}", f"{home}.{name}")
        value = getattr(target, name)
        vars(sys.modules[package])[name] = value      # warned once: `from package import name` asks twice
        return value
    return __getattr__


def install() -> None:
    """Put the stand-ins for 0.3's module paths behind every other finder (once)."""
    if not any(isinstance(f, _MovedModules) for f in sys.meta_path):
        sys.meta_path.append(_MovedModules())
