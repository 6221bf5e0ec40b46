"""Closed-loop kinematics of a :class:`~pmstiff.core.mechanism.Mechanism` beyond assembly.

Mobility (rank of the platform twist over closure-keeping motions) and the closed-loop frame
Jacobian; the topology checks made when a mechanism is built.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InputError, PmStiffError
from ..description import sidecar as desc_mod
from ..description.sidecar import TASK_COORDINATES
from . import assembly
from . import model as model_mod

MOBILITY_RTOL = 1e-9


@dataclass(frozen=True)
class Mobility:
    """Degrees of freedom of the platform: ``free`` with the actuators free, ``locked`` with them locked."""

    free: int
    locked: int


def mobility(mech, q=None) -> Mobility:
    """Platform degrees of freedom at ``q`` (default :attr:`home`), actuators free and locked.

    The rank of the platform frame's twist over the joint motions that keep every loop
    closed (SVD on length-scaled Jacobians, relative tolerance 1e-9).

    Raises:
        InputError: no ``platform`` frame, or malformed ``q``.
    """
    if mech.platform_frame is None:
        raise InputError(f"{mech.description.source}: no key platform; expected the platform frame")
    q = mech.home if q is None else mech.check_q(q)
    Je = mech.frame_batch(q[None], (mech.frame_id(mech.platform_frame),)).J[0, 0]
    out = []
    for locked in (False, True):
        keep = np.ones(mech.model.nv, bool)
        if locked:
            keep[mech.actuator_v] = False
        out.append(_rank(_scaled_twists(mech, Je, keep, _closed_motions(mech, q, keep))))
    return Mobility(free=out[0], locked=out[1])


def _closed_motions(mech, q, keep) -> np.ndarray:
    """An orthonormal basis ``(k, f)`` of the motions of the joint columns ``keep`` that keep every loop closed
    at ``q``, in scaled coordinates (velocity columns × ``v_scale``, length rows ÷ the machine's size)."""
    _, Jc, lin = assembly.closure_error(mech, q)
    return null_space(np.where(lin, 1 / mech.length_scale, 1.0)[:, None] * Jc[:, keep] * mech.v_scale[keep])


def _scaled_twists(mech, J, keep, N) -> np.ndarray:
    """A frame's twists ``(6, f)`` (linear rows ÷ the machine's size) over the scaled motions ``N``."""
    rows = np.array([1 / mech.length_scale] * 3 + [1.0] * 3)
    return rows[:, None] * J[:, keep] * mech.v_scale[keep] @ N


def task_defect(mech) -> str | None:
    """Words for task coordinates that do not fix the platform at :attr:`home` (None where they do, or where
    there is no task, platform or assembled home to tell): coordinates the loops hold fixed, or platform
    motions that no coordinate sees (the assembly would pick one pose of a family)."""
    if mech.task is None or mech.platform_frame is None:
        return None
    try:
        q = mech.home
    except PmStiffError:
        return None
    every = np.ones(mech.model.nv, bool)
    N = _closed_motions(mech, q, every)
    fb = mech.frame_batch(q[None], (mech.frame_id(mech.task.frame), mech.frame_id(mech.platform_frame)))
    rates = assembly.task_coordinates(fb.p[0, 0], fb.R[0, 0], fb.J[0, 0], mech.task.rotation_order)[1]
    names = list(mech.task.coordinates)
    rows = np.array([1 / mech.length_scale if c in ("x", "y", "z") else 1.0 for c in names])
    T = rows[:, None] * rates[[TASK_COORDINATES.index(c) for c in names]] * mech.v_scale @ N
    P = _scaled_twists(mech, fb.J[0, 1], every, N)
    held = [c for c, row in zip(names, T) if np.linalg.norm(row) <= MOBILITY_RTOL * max(1.0, np.abs(T).max())]
    rank = _rank(T)
    left = _rank(np.vstack([T, P])) - rank
    words = []
    if rank < len(names):
        words.append(f"the loops hold {', '.join(held) if held else 'a combination of them'} fixed")
    if left:
        words.append(f"they leave {left} of the platform's {_rank(P)} degrees of freedom unfixed (the assembly "
                     "picks one pose of a family)")
    if not words:
        return None
    return (f"{mech.description.source}: task coordinates {names} do not fix the platform at home: "
            f"{' and '.join(words)}; expected as many coordinates as the platform's degrees of freedom, each "
            "one the mechanism moves (docs/format.md 2.3)")


def closed_loop_jacobian(mech, q, frame: str | None = None) -> np.ndarray:
    """``(6, n_act)`` twist of ``frame`` (default: the platform) per unit actuator velocity.

    LOCAL_WORLD_ALIGNED: at the frame's origin, base axes, linear rows first. The passive
    joints follow the closures by least squares, q̇_free = −J_free⁺·J_act·q̇_act (exact for a
    machine that is not redundantly actuated).

    Raises:
        InputError: unknown frame, no platform, malformed ``q``.
    """
    q = mech.check_q(q)
    frame = frame or mech.platform_frame
    if frame is None:
        raise InputError(f"{mech.description.source}: no key platform and no frame given")
    Jc = assembly.closure_error(mech, q)[1]
    act = mech.actuator_v
    free = np.setdiff1d(np.arange(mech.model.nv), act)
    dq = np.zeros((mech.model.nv, len(act)))
    dq[act, np.arange(len(act))] = 1.0
    if Jc.shape[0]:
        dq[free] = -np.linalg.pinv(Jc[:, free], rcond=1e-10) @ Jc[:, act]
    return mech.frame_batch(q[None], (mech.frame_id(frame),)).J[0, 0] @ dq


def check_topology(mech) -> None:
    """Names exist, actuators are one-DoF joints, closures join two frames, members lie on one chain.

    Raises:
        InputError: naming the file and the key.
    """
    d, model = mech.description, mech.model
    names = {f.name for f in model.frames}
    movable = {model.names[j] for j in range(1, model.njoints)}
    d_urdf = set(model_mod.urdf_joints(d.urdf_text, d.urdf_source))
    for k, a in enumerate(mech.actuators):          # before the names: an actuator's spring names the joint
        j = model.getJointId(a)
        if j < model.njoints and model.joints[j].nv != 1:
            raise InputError(f"{d.source}: key name_mot[{k}]: joint {a!r} has {model.joints[j].nv} degrees of "
                             "freedom; expected a revolute or prismatic actuator")
    desc_mod.check_names(d, names, movable, d_urdf)
    for k, c in enumerate(mech.closures):
        if c.frame1 == c.frame2:
            raise InputError(f"{d.source}: key closed_loop[{k}]: [{c.frame1}, {c.frame2}] closes a "
                             "frame on itself; expected two different frames")
    for k, m in enumerate(mech.members):
        jf = model.frames[mech.frame_id(m.from_frame)].parentJoint
        jt = model.frames[mech.frame_id(m.to_frame)].parentJoint
        if jf not in model_mod.chain_of(model, jt) + (0,):
            raise InputError(
                f"{d.source}: member {m.name!r} (elastic.members[{k}] or flexible_links): frames "
                f"{m.from_frame!r} and {m.to_frame!r} are not on one chain; expected `from` on the base "
                f"side of `to` (its body the body of `to` or an ancestor)")
        _check_carried(mech, k, m)


def member_carries(mech, member) -> tuple[tuple[str, ...], tuple[str, ...], bool]:
    """What a member's deflection moves that bears load (docs/format.md 3.1).

    Returns:
        (joints, closure frames, platform): the highest joints whose bodies it carries, the
        closure frames it moves while their partner stays, and whether it moves the platform frame.
    """
    model = mech.model
    carried = model_mod.carried_by_member(model, mech.frame_id(member.from_frame),
                                          mech.frame_id(member.to_frame), 1e-9 * mech.length_scale)

    def moves(name):
        return model_mod.is_carried(model, carried, mech.frame_id(name))

    joints = tuple(model.names[j] for j in sorted(carried[0]) if model.parents[j] not in carried[0])
    frames = []
    for c in mech.closures:
        if moves(c.frame1) != moves(c.frame2):
            frames.append(c.frame1 if moves(c.frame1) else c.frame2)
    platform = mech.platform_frame is not None and moves(mech.platform_frame)
    return joints, tuple(frames), platform


def _check_carried(mech, k: int, m) -> None:
    """A member must not carry its own `from` frame, and must move the platform or a closure."""
    where = f"{mech.description.source}: member {m.name!r} (elastic.members[{k}] or flexible_links)"
    if m.from_frame == m.to_frame:
        raise InputError(f"{where}: `from` and `to` are the same frame {m.from_frame!r}: expected the member's two "
                         "ends, `from` on the base side and `to` on the side it carries")
    model = mech.model
    fa = mech.frame_id(m.from_frame)
    carried = model_mod.carried_by_member(model, fa, mech.frame_id(m.to_frame), 1e-9 * mech.length_scale)
    if model_mod.is_carried(model, carried, fa):
        raise InputError(f"{where}: its `from` frame {m.from_frame!r} hangs below its `to` frame "
                         f"{m.to_frame!r}, so the member would carry itself; expected `from` on the base "
                         "side (swap from and to)")
    _, frames, platform = member_carries(mech, m)
    if not frames and not platform:
        raise InputError(
            f"{where}: carries nothing that bears load (no joint, closure frame or platform frame moves "
            f"with {m.to_frame!r}), so its stiffness would have no effect; expected `to` to be a frame "
            "that the distal parts hang from: the child link of a joint, or a fixed frame whose URDF "
            "subtree holds the next joints (docs/format.md 3.1), or `from` on the base side of a joint")


def null_space(A: np.ndarray, rtol: float = MOBILITY_RTOL) -> np.ndarray:
    """An orthonormal basis ``(n, k)`` of the null space of a scaled matrix ``(m, n)`` (rank: the singular
    values above ``rtol`` × the largest)."""
    n = A.shape[1]
    if A.shape[0] == 0:
        return np.eye(n)
    _, s, Vt = np.linalg.svd(A, full_matrices=True)
    rank = int((s > rtol * s[0]).sum()) if len(s) and s[0] > 0 else 0
    return Vt[rank:].T


def _rank(B: np.ndarray, rtol: float = MOBILITY_RTOL) -> int:
    if B.size == 0:
        return 0
    s = np.linalg.svd(B, compute_uv=False)
    # B is in units of rotation per unit of scaled coordinate (O(1)): an absolute floor as well.
    return int((s > rtol * max(1.0, s[0])).sum())
