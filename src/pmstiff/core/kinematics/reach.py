"""Which limb keeps a task pose out of reach: the loops closed one at a time.

Where the loops do not close at a task pose, the residual the solver is left with is spread over the
limbs by the least squares, so its largest row need not be the limb that is short. The pose is tried
again (from the same start, by the same continuation) with the tree alone, the chain that carries the
task frame, and then with each closure alone: a limb that cannot close its own loop at the pose, the
others left open, is out of reach whatever they do. That is what the solver finds from the start
configuration: one that stalls on the way (a pose hundreds of machine sizes off) names the chain too, so
the words say "from the start configuration".
"""

from __future__ import annotations

import numpy as np

from ...errors import ConvergenceError
from . import assembly


def explained(mech, exc: ConvergenceError, q0, task: dict) -> ConvergenceError:
    """``exc`` (the assembly at ``task`` did not converge from ``q0``, None: home) with the limbs that do
    not reach the pose on their own named (:func:`out_of_reach`); the phrase also in its ``limb``."""
    limb = out_of_reach(mech, mech.home if q0 is None else np.asarray(q0, float), task)
    err = ConvergenceError(f"{exc}; {limb}" if limb else str(exc))
    err.limb = limb
    return err


def out_of_reach(mech, q: np.ndarray, task: dict) -> str:
    """The limbs that do not reach ``task`` (SI) from ``q`` on their own, in words; "" where each does."""
    names = list(task)
    goal = np.array([float(task[k]) for k in names])
    values = mech.task_values(q)
    start = np.array([values[k] for k in names])
    angles = np.array([k not in ("x", "y", "z") for k in names])
    free = np.ones(mech.model.nv, bool)

    def closes(closures) -> bool:
        def attempt(x):
            return lambda q_from: assembly.solve(mech, q_from, free, dict(zip(names, x)), "", closures)
        try:
            assembly.attempts(mech, q, start, goal, angles, attempt, "", "raise", np.inf)   # any branch
        except ConvergenceError:
            return False
        return True

    if not closes(()):
        frame = mech.task.frame
        return (f"the chain that carries the task frame {frame!r} (joints {_joints(mech, None, frame)}) does "
                "not reach it from the start configuration even with every closure left open")
    short = [c for k, c in enumerate(mech.closures) if not closes((k,))]
    if short:
        return "; ".join(f"the limb of joints {_joints(mech, c.frame1, c.frame2)} does not close its loop "
                         f"[{c.frame1}, {c.frame2}] there from the start configuration even with the other loops "
                         "left open" for c in short)
    return "each limb reaches it with the other loops left open, not all together" if len(mech.closures) > 1 else ""


def _joints(mech, frame1: str | None, frame2: str) -> str:
    """The joints of a closure's limb, base first: those that move ``frame1`` or ``frame2`` and not the task
    frame (``frame1`` None: the task frame's own chain, every joint that moves ``frame2``)."""
    model = mech.model

    def chain(frame: str) -> list[int]:
        return [int(j) for j in model.supports[model.frames[model.getFrameId(frame)].parentJoint] if j > 0]

    if frame1 is None:
        own = chain(frame2)
    else:
        platform = set(chain(mech.task.frame))
        own = sorted({j for j in chain(frame1) + chain(frame2) if j not in platform})
    return ", ".join(model.names[j] for j in own) if own else "none"
