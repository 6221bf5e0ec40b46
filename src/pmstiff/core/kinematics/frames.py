"""Frame quantities of a batch of configurations: Pinocchio per pose, numpy for the rest.

One ``computeJointJacobians`` per pose gives every joint's twist at the world origin
(``data.J``, world axes); a frame's LOCAL_WORLD_ALIGNED Jacobian (twist at the frame origin,
base axes) is that matrix moved to the origin, v_p = v_0 + ω × p, restricted to the joints
that support the frame. This costs one Pinocchio call per pose whatever the number of frames.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ...deprecation import deprecated
from ...errors import InputError
from ..spatial.screws import skew


@dataclass(frozen=True)
class FrameBatch:
    """Placements and Jacobians of chosen frames at ``N`` configurations.

    ``p`` ``(N, F, 3)`` origins (m), ``R`` ``(N, F, 3, 3)`` rotations, ``J`` ``(N, F, 6, nv)``
    LOCAL_WORLD_ALIGNED Jacobians (linear rows first), ``joint_p`` ``(N, K, 3)`` and
    ``joint_R`` ``(N, K, 3, 3)`` placements of chosen joints, ``J_world`` ``(N, 6, nv)`` every
    joint's twist at the world origin (Pinocchio's ``data.J``).
    """

    p: np.ndarray
    R: np.ndarray
    J: np.ndarray
    joint_p: np.ndarray
    joint_R: np.ndarray
    J_world: np.ndarray


@dataclass(frozen=True)
class FramePose:
    """Where a frame is: ``translation`` ``(3,)`` (m) and ``rotation`` ``(3, 3)`` in base axes, or ``(N, 3)``
    and ``(N, 3, 3)`` for a batch of configurations (the attribute names of ``pin.SE3``, which 0.3 returned:
    its methods still answer for one pose, with a ``DeprecationWarning``; :meth:`se3` is the ``pin.SE3``)."""

    translation: np.ndarray
    rotation: np.ndarray

    @property
    def homogeneous(self) -> np.ndarray:
        """``(4, 4)`` or ``(N, 4, 4)`` homogeneous matrices."""
        M = np.zeros(self.translation.shape[:-1] + (4, 4))
        M[..., :3, :3], M[..., :3, 3], M[..., 3, 3] = self.rotation, self.translation, 1.0
        return M

    def se3(self) -> pin.SE3:
        """The ``pin.SE3`` of one pose.

        Raises:
            InputError: a batch (one SE3 per pose: ``[FramePose(t, R).se3() for t, R in zip(...)]``).
        """
        if self.translation.ndim != 1:
            raise InputError(f"FramePose of {len(self.translation)} configurations: se3() is one pose's; "
                             "expected the pose of one configuration")
        return pin.SE3(np.array(self.rotation), np.array(self.translation))

    def __getattr__(self, name: str):
        if name.startswith("_") or not hasattr(pin.SE3, name):
            raise AttributeError(f"'FramePose' object has no attribute {name!r}")
        deprecated(f"placement(...).{name} (a pin.SE3 until 0.4)", f"placement(...).se3().{name}")
        return getattr(self.se3(), name)


def support_mask(model: pin.Model, frame_ids) -> np.ndarray:
    """``(F, nv)`` True on the velocity columns of the joints that move each frame."""
    mask = np.zeros((len(frame_ids), model.nv), bool)
    for k, fid in enumerate(frame_ids):
        for j in model.supports[model.frames[fid].parentJoint]:
            if j > 0:
                jm = model.joints[j]
                mask[k, jm.idx_v:jm.idx_v + jm.nv] = True
    return mask


def evaluate(model: pin.Model, data: pin.Data, qs: np.ndarray, frame_ids, mask: np.ndarray,
             joint_ids=(), jacobians: bool = True, frame_jacobians: bool = True,
             rotations: bool = True, layout=None) -> FrameBatch:
    """Frame placements (and Jacobians) at every configuration of ``qs`` ``(N, nq)``.

    ``jacobians=False`` skips every Jacobian; ``frame_jacobians=False`` keeps only ``J_world``;
    ``rotations=False`` leaves ``R`` unset (uninitialised memory: do not read it). With a
    :class:`pmstiff.core.kinematics.tree.Layout` the compiled path computes the same numbers.
    """
    if layout is not None:
        from . import tree  # deferred: numba
        return FrameBatch(*tree.evaluate(layout, qs, frame_ids, mask, joint_ids, jacobians, frame_jacobians))
    qs = np.asarray(qs, float).reshape(-1, model.nq)
    N, F, K = len(qs), len(frame_ids), len(joint_ids)
    p, R = np.empty((N, F, 3)), np.empty((N, F, 3, 3))
    Jw = np.empty((N, 6, model.nv))
    jp, jR = np.empty((N, K, 3)), np.empty((N, K, 3, 3))
    # References into data.oMf / data.oMi stay valid while data lives (checked): fetching them
    # once per batch saves a Boost.Python indexing call per frame and pose.
    fref = [data.oMf[int(f)] for f in frame_ids]
    jref = [data.oMi[int(j)] for j in joint_ids]
    for n in range(N):
        if jacobians:
            pin.computeJointJacobians(model, data, qs[n])
            Jw[n] = np.reshape(data.J, (6, model.nv))      # nv = 1: Pinocchio returns a (6,) vector
        else:
            pin.forwardKinematics(model, data, qs[n])
        pin.updateFramePlacements(model, data)
        pn, Rn = p[n], R[n]
        for k, M in enumerate(fref):
            pn[k] = M.translation
            if rotations:
                Rn[k] = M.rotation
        for k, M in enumerate(jref):
            jp[n, k] = M.translation
            jR[n, k] = M.rotation
    if not (jacobians and frame_jacobians):
        return FrameBatch(p, R, np.empty((N, F, 6, 0)), jp, jR, Jw)
    return FrameBatch(p, R, frame_jacobians_of(Jw, p, mask), jp, jR, Jw)


def frame_jacobians_of(Jw: np.ndarray, p: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``(N, F, 6, nv)`` LOCAL_WORLD_ALIGNED Jacobians at origins ``p`` ``(N, F, 3)`` from the world
    twists ``Jw`` ``(N, 6, nv)``, on the columns of ``mask`` ``(F, nv)``."""
    N, F = p.shape[:2]
    # LOCAL_WORLD_ALIGNED at p: linear rows v_0 + ω × p = v_0 − skew(p)·ω.
    J = np.broadcast_to(Jw[:, None], (N, F) + Jw.shape[1:]).copy()
    J[:, :, :3] -= skew(p) @ Jw[:, None, 3:]
    J *= mask[None, :, None, :]
    return J
