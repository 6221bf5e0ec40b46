"""Compiled kinematics of a Pinocchio tree: placements and Jacobians of a batch, one pass per pose.

What :func:`pmstiff.core.kinematics.frames.evaluate` gets from one Pinocchio call per pose, for the joint
types the descriptions use (revolute about a principal or any axis, continuous, prismatic,
spherical, universal; fixed joints are merged by Pinocchio into their parent body):

- oMi of every joint: oMi = oM(parent)·jointPlacement·X_j(q) (Pinocchio's rule);
- every joint's twist at the world origin, world axes (``data.J`` of ``computeJointJacobians``):
  a rotation about ω through the joint origin p is (p × ω; ω), a translation along a is (a; 0);
- a frame's placement oMf = oMi(parent joint)·placement and its LOCAL_WORLD_ALIGNED Jacobian
  (twist at the frame origin, base axes), v_f = v_0 + ω × p_f over the joints that support it.

``numba`` compiles it (``cache=True``; no fastmath: the results are held to Pinocchio's at 1e-12,
and the bits must not depend on which CPU compiled the cache). :func:`layout` returns ``None``
for a tree with any other joint type; the caller then keeps Pinocchio.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import pinocchio as pin

REVOLUTE, CONTINUOUS, PRISMATIC, SPHERICAL, UNIVERSAL = range(5)
_PRINCIPAL = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


@dataclass(frozen=True)
class Layout:
    """The tree's arrays: per joint (index 0 the universe) its type, parent, placement in the parent
    (``M_R`` ``(nj, 3, 3)``, ``M_p`` ``(nj, 3)``), axes, ``idx_q``, ``idx_v``; per frame its joint
    and placement."""

    kind: np.ndarray
    parent: np.ndarray
    M_R: np.ndarray
    M_p: np.ndarray
    axis1: np.ndarray
    axis2: np.ndarray
    idx_q: np.ndarray
    idx_v: np.ndarray
    frame_joint: np.ndarray
    frame_R: np.ndarray
    frame_p: np.ndarray
    nq: int
    nv: int


def _joint_kind(jm):
    name = jm.shortname()
    if name in ("JointModelRX", "JointModelRY", "JointModelRZ"):
        return REVOLUTE, _PRINCIPAL[name[-1]], (0.0, 0.0, 0.0)
    if name in ("JointModelPX", "JointModelPY", "JointModelPZ"):
        return PRISMATIC, _PRINCIPAL[name[-1]], (0.0, 0.0, 0.0)
    if name in ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ"):
        return CONTINUOUS, _PRINCIPAL[name[-1]], (0.0, 0.0, 0.0)
    if name == "JointModelRevoluteUnaligned":
        return REVOLUTE, tuple(jm.extract().axis), (0.0, 0.0, 0.0)
    if name == "JointModelRevoluteUnboundedUnaligned":          # no ``axis`` binding: read it from S
        jd = jm.createData()
        jm.calc(jd, np.array([1.0, 0.0]))
        return CONTINUOUS, tuple(np.asarray(jd.S).reshape(-1)[3:6]), (0.0, 0.0, 0.0)
    if name == "JointModelPrismaticUnaligned":
        return PRISMATIC, tuple(jm.extract().axis), (0.0, 0.0, 0.0)
    if name == "JointModelSpherical":
        return SPHERICAL, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    if name == "JointModelUniversal":
        e = jm.extract()
        return UNIVERSAL, tuple(e.axis1), tuple(e.axis2)
    return None


def unknown_joint(model: pin.Model) -> tuple[str, str] | None:
    """(name, Pinocchio type) of the first joint the compiled path does not cover, ``None`` if none."""
    for j in range(1, model.njoints):
        if _joint_kind(model.joints[j]) is None:
            return model.names[j], model.joints[j].shortname()
    return None


def layout(model: pin.Model) -> Layout | None:
    """The compiled path's arrays of ``model``, or ``None`` if a joint type is not covered."""
    nj = model.njoints
    kind, a1, a2 = np.full(nj, -1), np.zeros((nj, 3)), np.zeros((nj, 3))
    M_R, M_p = np.broadcast_to(np.eye(3), (nj, 3, 3)).copy(), np.zeros((nj, 3))
    iq, iv = np.zeros(nj, np.int64), np.zeros(nj, np.int64)
    for j in range(1, nj):
        jm = model.joints[j]
        got = _joint_kind(jm)
        if got is None:
            return None
        kind[j], a1[j], a2[j] = got
        M_R[j], M_p[j] = model.jointPlacements[j].rotation, model.jointPlacements[j].translation
        iq[j], iv[j] = jm.idx_q, jm.idx_v
    frames = list(model.frames)
    return Layout(kind, np.array(model.parents, np.int64), M_R, M_p, a1, a2, iq, iv,
                  np.array([f.parentJoint for f in frames], np.int64),
                  np.array([f.placement.rotation for f in frames]), np.array([f.placement.translation for f in frames]),
                  model.nq, model.nv)


@numba.njit(cache=True, inline="always")
def axis_rotation(a, c, s, out):
    """Rodrigues: rotation by the angle (cos c, sin s) about the unit axis ``a``."""
    t = 1.0 - c
    x, y, z = a[0], a[1], a[2]
    out[0, 0] = c + t * x * x
    out[0, 1] = t * x * y - s * z
    out[0, 2] = t * x * z + s * y
    out[1, 0] = t * x * y + s * z
    out[1, 1] = c + t * y * y
    out[1, 2] = t * y * z - s * x
    out[2, 0] = t * x * z - s * y
    out[2, 1] = t * y * z + s * x
    out[2, 2] = c + t * z * z


@numba.njit(cache=True, inline="always")
def _quat_rotation(x, y, z, w, out):
    """Eigen's Quaternion::toRotationMatrix (what Pinocchio's spherical joint uses)."""
    tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    out[0, 0] = 1.0 - (tyy + tzz)
    out[0, 1] = txy - twz
    out[0, 2] = txz + twy
    out[1, 0] = txy + twz
    out[1, 1] = 1.0 - (txx + tzz)
    out[1, 2] = tyz - twx
    out[2, 0] = txz - twy
    out[2, 1] = tyz + twx
    out[2, 2] = 1.0 - (txx + tyy)


@numba.njit(cache=True, inline="always")
def matmul3(A, B, out):
    for i in range(3):
        for k in range(3):
            out[i, k] = A[i, 0] * B[0, k] + A[i, 1] * B[1, k] + A[i, 2] * B[2, k]


@numba.njit(cache=True, inline="always")
def _set_column(Jw, col, p, w, rotation):
    """Twist at the world origin of a unit motion: rotation about w through p, or translation w."""
    if rotation:
        Jw[0, col] = p[1] * w[2] - p[2] * w[1]
        Jw[1, col] = p[2] * w[0] - p[0] * w[2]
        Jw[2, col] = p[0] * w[1] - p[1] * w[0]
        Jw[3, col], Jw[4, col], Jw[5, col] = w[0], w[1], w[2]
    else:
        Jw[0, col], Jw[1, col], Jw[2, col] = w[0], w[1], w[2]
        Jw[3, col] = Jw[4, col] = Jw[5, col] = 0.0


@numba.njit(cache=True, inline="always")
def _principal(a):
    """0, 1, 2 where ``a`` is the base axis e_x, e_y, e_z; −1 otherwise."""
    if a[1] == 0.0 and a[2] == 0.0 and a[0] == 1.0:
        return 0
    if a[0] == 0.0 and a[2] == 0.0 and a[1] == 1.0:
        return 1
    if a[0] == 0.0 and a[1] == 0.0 and a[2] == 1.0:
        return 2
    return -1


@numba.njit(cache=True)
def joint_poses(q, kind, parent, M_R, M_p, a1, a2, iq, iv, oR, op, Jw, want_J, base, Rj, Rk, w):
    """oMi of every joint into (oR, op); with ``want_J`` every joint's world twist into Jw (6, nv).

    ``base``, ``Rj``, ``Rk`` (3, 3) and ``w`` (3,) are scratch; ``oR[0]``, ``op[0]`` the identity."""
    nj = len(kind)
    for j in range(1, nj):
        pa = parent[j]
        for i in range(3):
            op[j, i] = op[pa, i] + oR[pa, i, 0] * M_p[j, 0] + oR[pa, i, 1] * M_p[j, 1] + oR[pa, i, 2] * M_p[j, 2]
        k = kind[j]
        qi, vi = iq[j], iv[j]
        ax = _principal(a1[j]) if k == REVOLUTE or k == CONTINUOUS else -1
        if ax >= 0:
            # About a base axis e_ax: M_R·R_ax(θ) mixes two columns of M_R, and the joint's world axis is
            # column ax of oR[j] (what a rotation about it leaves in place).
            c, s_ = (np.cos(q[qi]), np.sin(q[qi])) if k == REVOLUTE else (q[qi], q[qi + 1])
            b, d = (ax + 1) % 3, (ax + 2) % 3
            for i in range(3):
                Rj[i, ax] = M_R[j, i, ax]
                Rj[i, b] = c * M_R[j, i, b] + s_ * M_R[j, i, d]
                Rj[i, d] = c * M_R[j, i, d] - s_ * M_R[j, i, b]
            matmul3(oR[pa], Rj, oR[j])
            if want_J:
                for i in range(3):
                    w[i] = oR[j, i, ax]
                _set_column(Jw, vi, op[j], w, True)
            continue
        matmul3(oR[pa], M_R[j], base)
        if k == PRISMATIC:
            oR[j] = base
            for i in range(3):
                w[i] = base[i, 0] * a1[j, 0] + base[i, 1] * a1[j, 1] + base[i, 2] * a1[j, 2]
                op[j, i] += w[i] * q[qi]
            if want_J:
                _set_column(Jw, vi, op[j], w, False)
            continue
        if k == REVOLUTE or k == CONTINUOUS:
            if k == REVOLUTE:
                axis_rotation(a1[j], np.cos(q[qi]), np.sin(q[qi]), Rj)
            else:
                axis_rotation(a1[j], q[qi], q[qi + 1], Rj)
            matmul3(base, Rj, oR[j])
            if want_J:
                for i in range(3):
                    w[i] = base[i, 0] * a1[j, 0] + base[i, 1] * a1[j, 1] + base[i, 2] * a1[j, 2]
                _set_column(Jw, vi, op[j], w, True)
        elif k == SPHERICAL:
            _quat_rotation(q[qi], q[qi + 1], q[qi + 2], q[qi + 3], Rj)
            matmul3(base, Rj, oR[j])
            if want_J:
                for c in range(3):
                    for i in range(3):
                        w[i] = oR[j, i, c]
                    _set_column(Jw, vi + c, op[j], w, True)
        else:                                            # UNIVERSAL: about axis1, then the moved axis2
            axis_rotation(a1[j], np.cos(q[qi]), np.sin(q[qi]), Rj)
            matmul3(base, Rj, Rk)
            axis_rotation(a2[j], np.cos(q[qi + 1]), np.sin(q[qi + 1]), Rj)
            matmul3(Rk, Rj, oR[j])
            if want_J:
                for i in range(3):
                    w[i] = base[i, 0] * a1[j, 0] + base[i, 1] * a1[j, 1] + base[i, 2] * a1[j, 2]
                _set_column(Jw, vi, op[j], w, True)
                for i in range(3):
                    w[i] = Rk[i, 0] * a2[j, 0] + Rk[i, 1] * a2[j, 1] + Rk[i, 2] * a2[j, 2]
                _set_column(Jw, vi + 1, op[j], w, True)


@numba.njit(cache=True, inline="always")
def frame_placement(f, fid, oR, op, frame_joint, frame_R, frame_p, R_out, p_out):
    """The placement of frame ``fid`` from its joint's (``oR``, ``op`` of every joint) into row ``f`` of
    ``R_out`` ``(F, 3, 3)`` and ``p_out`` ``(F, 3)``. Indexed in full, not through row views: a view made
    and passed for each frame cost more than the arithmetic."""
    j = frame_joint[fid]
    for i in range(3):
        for k in range(3):
            R_out[f, i, k] = oR[j, i, 0] * frame_R[fid, 0, k] + oR[j, i, 1] * frame_R[fid, 1, k] \
                + oR[j, i, 2] * frame_R[fid, 2, k]
        p_out[f, i] = op[j, i] + oR[j, i, 0] * frame_p[fid, 0] + oR[j, i, 1] * frame_p[fid, 1] \
            + oR[j, i, 2] * frame_p[fid, 2]


@numba.njit(cache=True)
def batch(qs, kind, parent, M_R, M_p, a1, a2, iq, iv, frame_joint, frame_R, frame_p, frames, mask, joints,
          want_J, frame_J, p_out, R_out, J_out, Jw_out, jp_out, jR_out):
    """Fill the outputs of :func:`evaluate` for every row of ``qs``."""
    N = qs.shape[0]
    nj = len(kind)
    nv = Jw_out.shape[2]
    oR = np.empty((nj, 3, 3))
    op = np.empty((nj, 3))
    oR[0] = np.eye(3)
    op[0] = 0.0
    Jw = np.zeros((6, nv))
    base, Rj, Rk, w = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty(3)
    for n in range(N):
        joint_poses(qs[n], kind, parent, M_R, M_p, a1, a2, iq, iv, oR, op, Jw, want_J, base, Rj, Rk, w)
        for f in range(len(frames)):
            frame_placement(f, frames[f], oR, op, frame_joint, frame_R, frame_p, R_out[n], p_out[n])
            if want_J and frame_J:
                px, py, pz = p_out[n, f, 0], p_out[n, f, 1], p_out[n, f, 2]
                for c in range(nv):
                    if mask[f, c]:
                        wx, wy, wz = Jw[3, c], Jw[4, c], Jw[5, c]
                        J_out[n, f, 0, c] = Jw[0, c] + wy * pz - wz * py
                        J_out[n, f, 1, c] = Jw[1, c] + wz * px - wx * pz
                        J_out[n, f, 2, c] = Jw[2, c] + wx * py - wy * px
                        J_out[n, f, 3, c], J_out[n, f, 4, c], J_out[n, f, 5, c] = wx, wy, wz
                    else:
                        for r in range(6):
                            J_out[n, f, r, c] = 0.0
        for k in range(len(joints)):
            j = joints[k]
            jR_out[n, k] = oR[j]
            jp_out[n, k] = op[j]
        if want_J:
            Jw_out[n] = Jw


def evaluate(lay: Layout, qs: np.ndarray, frame_ids, mask: np.ndarray, joint_ids=(), jacobians: bool = True,
             frame_jacobians: bool = True):
    """``(p, R, J, joint_p, joint_R, J_world)`` as :class:`pmstiff.core.kinematics.frames.FrameBatch` holds them."""
    qs = np.ascontiguousarray(qs, float).reshape(-1, lay.nq)
    N, F, K = len(qs), len(frame_ids), len(joint_ids)
    p, R = np.empty((N, F, 3)), np.empty((N, F, 3, 3))
    want_fj = jacobians and frame_jacobians
    J = np.empty((N, F, 6, lay.nv) if want_fj else (N, F, 6, 0))
    Jw = np.empty((N, 6, lay.nv))                # unset without jacobians, as in frames.evaluate
    jp, jR = np.empty((N, K, 3)), np.empty((N, K, 3, 3))
    batch(qs, lay.kind, lay.parent, lay.M_R, lay.M_p, lay.axis1, lay.axis2, lay.idx_q, lay.idx_v,
          lay.frame_joint, lay.frame_R, lay.frame_p, np.array(frame_ids, np.int64).reshape(-1),
          np.ascontiguousarray(mask, np.bool_).reshape(F, lay.nv), np.array(joint_ids, np.int64).reshape(-1),
          bool(jacobians), bool(want_fj), p, R, J, Jw, jp, jR)
    return p, R, J, jp, jR, Jw


def integrate(lay: Layout, qs: np.ndarray, vs: np.ndarray) -> np.ndarray:
    """``pin.integrate`` of each row (q ⊕ v), vectorised: q + v, except continuous joints (angle
    added to (cos, sin)) and spherical ones (quaternion times exp(v), v in the joint frame)."""
    out = qs.copy()
    for j in range(1, len(lay.kind)):
        k, qi, vi = lay.kind[j], lay.idx_q[j], lay.idx_v[j]
        if k in (REVOLUTE, PRISMATIC):
            out[:, qi] += vs[:, vi]
        elif k == UNIVERSAL:
            out[:, qi:qi + 2] += vs[:, vi:vi + 2]
        elif k == CONTINUOUS:
            c, s, dc, ds = qs[:, qi], qs[:, qi + 1], np.cos(vs[:, vi]), np.sin(vs[:, vi])
            nc, ns = dc * c - ds * s, ds * c + dc * s
            scale = (3.0 - (nc * nc + ns * ns)) / 2.0           # Pinocchio's first-order renormalisation
            out[:, qi], out[:, qi + 1] = nc * scale, ns * scale
        else:
            out[:, qi:qi + 4] = _quat_times_exp(qs[:, qi:qi + 4], vs[:, vi:vi + 3])
    return out


def difference(lay: Layout, q0s: np.ndarray, q1s: np.ndarray) -> np.ndarray:
    """``pin.difference`` of each row (q₁ ⊖ q₀: the v with q₀ ⊕ v = q₁, :func:`integrate`'s inverse),
    vectorised: q₁ − q₀, except continuous joints (the angle from q₀'s (cos, sin) to q₁'s) and spherical
    ones (log of conj(quat₀)·quat₁, in the joint frame, the shorter way round)."""
    out = np.zeros((len(q0s), lay.nv))
    for j in range(1, len(lay.kind)):
        k, qi, vi = lay.kind[j], lay.idx_q[j], lay.idx_v[j]
        if k in (REVOLUTE, PRISMATIC):
            out[:, vi] = q1s[:, qi] - q0s[:, qi]
        elif k == UNIVERSAL:
            out[:, vi:vi + 2] = q1s[:, qi:qi + 2] - q0s[:, qi:qi + 2]
        elif k == CONTINUOUS:
            c0, s0, c1, s1 = q0s[:, qi], q0s[:, qi + 1], q1s[:, qi], q1s[:, qi + 1]
            out[:, vi] = np.arctan2(c0 * s1 - s0 * c1, c0 * c1 + s0 * s1)
        else:
            x0, y0, z0, w0 = q0s[:, qi:qi + 4].T
            x1, y1, z1, w1 = q1s[:, qi:qi + 4].T
            r = np.stack([w0 * x1 - x0 * w1 - y0 * z1 + z0 * y1, w0 * y1 + x0 * z1 - y0 * w1 - z0 * x1,
                          w0 * z1 - x0 * y1 + y0 * x1 - z0 * w1, w0 * w1 + x0 * x1 + y0 * y1 + z0 * z1], 1)
            r *= np.where(r[:, 3:] < 0, -1.0, 1.0)                  # the shorter rotation
            n = np.linalg.norm(r[:, :3], axis=1)
            small = n < 1e-8
            f = np.where(small, 2.0 / np.maximum(r[:, 3], 1e-300), 2.0 * np.arctan2(n, r[:, 3]) / np.where(small, 1.0, n))
            out[:, vi:vi + 3] = r[:, :3] * f[:, None]
    return out


def _quat_times_exp(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    th = np.linalg.norm(v, axis=1)
    half = th / 2
    small = th < 1e-8
    k = np.where(small, 0.5 - th**2 / 48, np.sin(half) / np.where(small, 1.0, th))
    b = np.concatenate([v * k[:, None], np.cos(half)[:, None]], 1)        # (x, y, z, w)
    x1, y1, z1, w1 = quat.T
    x2, y2, z2, w2 = b.T
    out = np.stack([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                    w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2], 1)
    return out / np.linalg.norm(out, axis=1, keepdims=True)
