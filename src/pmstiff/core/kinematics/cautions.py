"""Warnings on an assembly's input and output: task and actuator values that look like a unit slip (degrees
for radians, mm for m) and configurations that put joints past their URDF limits, which assembly does not
enforce (docs/format.md section 1)."""

from __future__ import annotations

import warnings

import numpy as np

from ... import units
from ...errors import PmStiffWarning
from . import model as model_mod


def limited_joints(model) -> list[tuple[str, int, float, float, bool]]:
    """(name, q index, lower, upper, revolute) of the one-coordinate joints with URDF limits.

    A zero range (lower = upper, what a ``<limit>`` without bounds reads as) counts as no limit.
    """
    out = []
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.nq != 1:
            continue
        a, b = float(lo[jm.idx_q]), float(hi[jm.idx_q])
        if np.isfinite(a) and np.isfinite(b) and b > a:
            out.append((model.names[j], jm.idx_q, a, b, not model_mod.slides(jm)))
    return out


def warn_units(mech, task, actuators=None) -> None:
    """One PmStiffWarning per task coordinate (or actuator) whose values look like a unit slip: an angle of
    more than a full turn (degrees for radians) or a length over 100 machine sizes and 100 m (mm for m)."""
    if actuators is not None:
        _warn_actuator_units(mech, actuators)
    if not isinstance(task, dict):
        return
    for c, v in task.items():
        try:
            a = np.abs(np.asarray(v, float))
        except (TypeError, ValueError):
            continue                                    # the assembly names what is not a number
        a = a[np.isfinite(a)]
        if not a.size:
            continue
        big = float(a.max())
        si = units.system() == "si"                     # the command line reads its own units already
        if c in ("rx", "ry", "rz") and units.past_a_turn(big):
            warnings.warn(f"{mech.name}: task {c} = {units.angle(big)} is more than a full turn"
                          + ("; task angles are in radians (a value in degrees?)" if si else ""),
                          PmStiffWarning, stacklevel=3)
        elif c in ("x", "y", "z") and units.far_beyond(big, mech.length_scale):
            warnings.warn(f"{mech.name}: task {c} = {units.length(big)} is over 100 times the machine's size "
                          f"({units.length(mech.length_scale, 3)})"
                          + ("; task lengths are in m (a value in mm?)" if si else ""), PmStiffWarning,
                          stacklevel=3)


def _warn_actuator_units(mech, actuators) -> None:
    try:
        A = np.abs(np.asarray(actuators, float)).reshape(-1, len(mech.actuators))
    except (TypeError, ValueError):
        return                                          # the assembly names what is not right
    si = units.system() == "si"
    turns, slides = [], []
    for k, name in enumerate(mech.actuators):
        a = A[:, k][np.isfinite(A[:, k])]
        big = float(a.max()) if a.size else 0.0
        sliding = model_mod.slides(mech.model.joints[mech.model.getJointId(name)])
        if not sliding and units.past_a_turn(big):
            turns.append(f"{name} = {units.angle(big)}")
        elif sliding and units.far_beyond(big, mech.length_scale):
            slides.append(f"{name} = {units.length(big)}")
    if turns:
        warnings.warn(f"{mech.name}: actuator {', '.join(turns)}: more than a full turn"
                      + ("; actuator values of turning joints are in radians (a value in degrees?)" if si else ""),
                      PmStiffWarning, stacklevel=4)
    if slides:
        warnings.warn(f"{mech.name}: actuator {', '.join(slides)}: over 100 times the machine's size "
                      f"({units.length(mech.length_scale, 3)})"
                      + ("; actuator values of sliding joints are in m (a value in mm?)" if si else ""),
                      PmStiffWarning, stacklevel=4)


def warn_limits(mech, Q) -> None:
    """One PmStiffWarning when assembled configurations put joints past their URDF limits.

    Assembly does not enforce limits (docs/format.md section 1); a revolute joint counts as
    within them when some turn of its angle (± 2π·k) is. NaN rows (not assembled) are skipped.
    """
    Q = np.atleast_2d(np.asarray(Q, float))
    rows = np.flatnonzero(np.isfinite(Q).all(1))
    if not rows.size:
        return
    past = np.zeros(len(Q), bool)
    worst = None
    for name, i, a, b, revolute in limited_joints(mech.model):
        v = Q[rows, i]
        tol = 1e-9 * max(1.0, b - a)
        if revolute:                      # the turn of v nearest above a, then is it below b?
            v = a + np.mod(v - a, 2 * np.pi)
            out = v > b + tol
            beyond = np.where(out, np.minimum(v - b, a + 2 * np.pi - v), 0.0)
        else:
            out = (v < a - tol) | (v > b + tol)
            beyond = np.where(out, np.maximum(a - v, v - b), 0.0)
        if out.any():
            past[rows[out]] = True
            k = int(np.argmax(beyond / (b - a)))
            share = float(beyond[k] / (b - a))
            if worst is None or share > worst[0]:
                cli = units.system() == "cli"              # the command line's own units
                unit, f = ("deg", 180 / np.pi) if revolute and cli else ("rad", 1.0) if revolute else \
                    ("mm", 1e3) if cli else ("m", 1.0)
                worst = (share, f"joint {name} at {f * float(Q[rows[k], i]):.6g} {unit}, outside its limits "
                                f"[{f * a:.6g}, {f * b:.6g}] {unit}", int(rows[k]))
    if worst is None:
        return
    where = (f"configuration {worst[2]} of {len(Q)} ({int(past.sum())} past a limit)" if len(Q) > 1
             else "the configuration")
    warnings.warn(f"{mech.name}: {where} puts a joint past its URDF limits, {worst[1]}; assembly does "
                  "not enforce joint limits (docs/format.md section 1): expected a pose within the "
                  "joints' strokes, or limits that cover it", PmStiffWarning, stacklevel=3)
