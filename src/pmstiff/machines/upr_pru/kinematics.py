"""Closed-form kinematics of the 2UPR–2PRU manipulator (paper Eqs. 1–4).

Everything is batch-first: ``z, beta, gamma`` broadcast against each other and
every result carries their broadcast shape ``(...)`` in front. Points and
directions are in the base frame O-xyz (m).

Limb order is 1, 2 (UPR), 3, 4 (PRU). The joints of each limb, in URDF order:
UPR ``u1`` (about y at B), ``u2`` (about the turned x, i.e. u), ``p`` (stroke
q = |B A|), ``r`` (about u at A); PRU ``p`` (slider height q along z), ``r``
(about y at the slider B), ``u1`` (about y at A), ``u2`` (about u at A).
"""

from __future__ import annotations

import numbers
import warnings
from dataclasses import dataclass

import numpy as np

from ... import units
from ...errors import InputError, PmStiffWarning, UnreachablePoseError
from .design import LENGTH_RANGE, Design, as_design

LIMBS = ("upr1", "upr2", "pru3", "pru4")
#: Eq. 4 radicands within this fraction of l² of zero count as the singularity, not out of reach.
SINGULAR_MARGIN = 1e-10
#: Highest pose height accepted (m): the largest length a design may have (1 km).
Z_MAX = LENGTH_RANGE[1]

JOINTS = {
    "upr1": ("u1", "u2", "p", "r"),
    "upr2": ("u1", "u2", "p", "r"),
    "pru3": ("p", "r", "u1", "u2"),
    "pru4": ("p", "r", "u1", "u2"),
}


def rotation(beta, gamma) -> np.ndarray:
    """Platform orientation R = Ry(β)·Rx(γ) (paper Eq. 1), shape ``(..., 3, 3)``."""
    beta, gamma = np.broadcast_arrays(np.asarray(beta, float), np.asarray(gamma, float))
    cb, sb, cg, sg = np.cos(beta), np.sin(beta), np.cos(gamma), np.sin(gamma)
    zero = np.zeros_like(cb)
    return np.stack([
        np.stack([cb, sb * sg, sb * cg], -1),
        np.stack([zero, cg, -sg], -1),
        np.stack([-sb, cb * sg, cb * cg], -1),
    ], -2)


def angles_from_rotation(R) -> tuple[np.ndarray, np.ndarray]:
    """(β, γ) of R = Ry(β)·Rx(γ), the inverse of :func:`rotation` (rad)."""
    R = np.asarray(R, float)
    return np.arctan2(-R[..., 2, 0], R[..., 0, 0]), np.arctan2(-R[..., 1, 2], R[..., 1, 1])


def platform_centre(z, beta) -> np.ndarray:
    """p = (z·tanβ, 0, z) of o in O-xyz (m), shape ``(..., 3)``."""
    z, beta = np.broadcast_arrays(np.asarray(z, float), np.asarray(beta, float))
    return np.stack([z * np.tan(beta), np.zeros_like(z), z], -1)


@dataclass(frozen=True)
class Assembly:
    """The closed-form assembly of a batch of poses (all in O-xyz, SI).

    Attributes:
        z, beta, gamma: the poses, broadcast, shape ``(...)`` (m, rad, rad).
        R: ``(..., 3, 3)`` platform orientation. p: ``(..., 3)`` centre o (m).
        A, B: ``(..., 4, 3)`` the platform-side and base-side joint points of each
            limb link (m); for PRU limbs B is the slider point.
        q: ``(..., 4)`` actuator values: UPR strokes |B A|, PRU slider heights (m).
        joints: ``(..., 4, 4)`` every joint value of every limb in URDF order (rad, m).
        link_length: ``(..., 4)`` length of each flexible link |B A| (m).
        reachable: ``(...)`` False where a limb cannot reach: a PRU link too short for
            its horizontal span, or a UPR stroke shorter than the link diameter d
            (that limb's q, B, joints and link_length are NaN).
        margin: ``(..., 2)`` the radicand of Eq. 4 for limbs 3 and 4 (m²); zero at the
            inverse-kinematic singularity (PRU link parallel to x).
    """

    z: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    R: np.ndarray
    p: np.ndarray
    A: np.ndarray
    B: np.ndarray
    q: np.ndarray
    joints: np.ndarray
    link_length: np.ndarray
    reachable: np.ndarray
    margin: np.ndarray

    @property
    def shape(self) -> tuple[int, ...]:
        """The batch shape ``(...)`` of the poses."""
        return self.z.shape


def check_pose_arrays(z, beta, gamma, copy: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Broadcast and validate a batch of poses (m, rad, rad).

    ``copy=False`` returns (read-only broadcast) views of float64 inputs instead of copies: for
    callers that only read the poses (the compiled κ path, see ``scripts/bench``: where the
    allocator puts fresh copies changes that kernel's speed up to threefold on this VM).

    Raises:
        InputError: not real numbers (strings, booleans and complex numbers are refused),
            not broadcastable, not finite, z outside (0, 1000] m, or |β|, |γ| >= 90°.
    """
    arrays = []
    for name, v in (("z", z), ("beta", beta), ("gamma", gamma)):
        try:
            a = np.asarray(v)
            if a.dtype.kind == "O" and all(isinstance(x, numbers.Real) and not isinstance(x, bool)
                                           for x in a.ravel()):
                a = a.astype(float)                       # Fraction, Decimal-like reals
        except (TypeError, ValueError):
            a = None
        if a is None or a.dtype.kind not in "iuf":
            kind = "complex numbers" if a is not None and a.dtype.kind == "c" else repr(v)
            if len(kind) > 60:
                kind = kind[:57] + "..."
            raise InputError(f"pose {name} = {kind}: expected real numbers "
                             f"({'m' if name == 'z' else 'rad'})")
        arrays.append(a.astype(float, copy=copy))        # a copy: results keep their own poses
    try:
        z, beta, gamma = np.broadcast_arrays(*arrays)
    except ValueError:
        raise InputError(f"pose arrays of shapes z {arrays[0].shape}, beta {arrays[1].shape}, "
                         f"gamma {arrays[2].shape}: expected broadcastable shapes") from None
    if z.size == 0 or _inside(z, 0.0, Z_MAX, True) and _inside(beta) and _inside(gamma):
        return z, beta, gamma
    for name, v in (("z", z), ("beta", beta), ("gamma", gamma)):
        bad = ~np.isfinite(v)
        if bad.any():
            raise InputError(f"pose {name} = {units.number(v[bad].flat[0])}: expected a finite number")
    bad = ~((z > 0) & (z <= Z_MAX))
    if bad.any():
        raise InputError(f"pose z = {units.length(z[bad].flat[0])}: expected z > 0 (platform "
                         f"above the base) and z <= {units.length(Z_MAX)}")
    for name, v in (("beta", beta), ("gamma", gamma)):
        big = np.abs(v) >= np.pi / 2
        if big.any():
            raise InputError(f"pose {name} = {units.angle(v[big].flat[0])}: expected "
                             f"|{name}| < {units.angle(np.pi / 2)}")
    return z, beta, gamma


def _inside(v: np.ndarray, low: float = -np.pi / 2, high: float = np.pi / 2, closed: bool = False) -> bool:
    """low < v < high (v <= high if ``closed``) everywhere, from two reductions (no temporaries);
    False on NaN, which the comparisons refuse."""
    lo, hi = v.min(), v.max()
    return bool(lo > low and (hi <= high if closed else hi < high))


def warn_outside_z_range(design: Design, z, stacklevel: int = 2) -> None:
    """Warn (:class:`~pmstiff.errors.PmStiffWarning`) when a height lies outside ``design.z_range``.

    The model holds there, but the design's joint limits and URDF do not cover the pose.
    """
    z = np.asarray(z, float)
    lo, hi = design.z_range
    if z.size == 0 or (z.min() >= lo and z.max() <= hi):          # two reductions, no temporaries
        return
    out = (z < lo) | (z > hi)
    if out.any():
        warnings.warn(PmStiffWarning(
            f"pose z = {units.length(z[out].flat[0])} is outside the design's z_range "
            f"[{units.length(lo)}, {units.length(hi)}]"), stacklevel=stacklevel + 1)


def assemble(design: Design, z, beta, gamma, on_unreachable: str = "raise") -> Assembly:
    """Inverse displacement (paper Eq. 4) and every joint value, for a batch of poses.

    Args:
        design: the manipulator.
        z, beta, gamma: height of o (m) and the two rotations (rad), broadcastable.
        on_unreachable: ``"raise"`` or ``"nan"`` (NaN values, ``reachable`` False).

    A UPR stroke shorter than the link diameter ``design.d`` counts as out of reach: the
    limb's beam model (and any real actuator) needs a link longer than it is thick, and
    at zero stroke the actuation direction is undefined.

    Raises:
        UnreachablePoseError: a pose needs a PRU link longer than ``design.l``, or a UPR
            stroke shorter than ``design.d`` (``on_unreachable="raise"``); the message
            names the limb and the pose.
        InputError: malformed pose arrays or an unknown ``on_unreachable``.
    """
    design = as_design(design)
    if not isinstance(on_unreachable, str) or on_unreachable not in ("raise", "nan"):
        raise InputError(f"on_unreachable = {on_unreachable!r}: expected 'raise' or 'nan'")
    z, beta, gamma = check_pose_arrays(z, beta, gamma)
    R = rotation(beta, gamma)
    p = platform_centre(z, beta)
    local = np.array([[0, -design.l1, 0], [0, design.l1, 0],
                      [-design.l3, 0, 0], [design.l3, 0, 0]], float)
    A = p[..., None, :] + np.einsum("...ij,kj->...ki", R, local)          # paper Eq. 2, 3
    # Radicand of Eq. 4 for the PRU limbs: l² minus the squared horizontal span.
    span = A[..., 2:, 0] - np.array([-design.l4, design.l4])
    margin = design.l**2 - span**2
    margin = np.where(np.abs(margin) <= SINGULAR_MARGIN * design.l**2, 0.0, margin)
    strokes = upr_strokes(design, z, beta, gamma)
    reachable = (margin >= 0).all(-1) & (strokes >= design.d).all(-1)
    if on_unreachable == "raise" and not reachable.all():
        _raise_unreachable(design, z, beta, gamma, margin, strokes)
    root = np.sqrt(np.where(margin >= 0, margin, np.nan))
    q34 = A[..., 2:, 2] - root                                            # paper Eq. 4, slider below A
    B = np.empty_like(A)
    B[..., 0, :] = (0.0, -design.l2, 0.0)
    B[..., 1, :] = (0.0, design.l2, 0.0)
    B[..., 2, 0], B[..., 3, 0] = -design.l4, design.l4
    B[..., 2:, 1] = 0.0
    B[..., 2:, 2] = q34
    link = A - B
    q12 = np.linalg.norm(link[..., :2, :], axis=-1)                       # paper Eq. 4, UPR strokes
    q = np.concatenate([q12, q34], -1)
    link_length = np.concatenate([q12, np.full_like(q34, design.l)], -1)
    with np.errstate(divide="ignore", invalid="ignore"):                  # a zero UPR stroke: NaN
        s = link / link_length[..., None]
    joints = np.empty(z.shape + (4, 4))
    # UPR: link direction Ry(θ1)·Rx(θ2)·e_z, θ1 = β; tip Ry(θ1)·Rx(θ2+θ3) = R.
    theta2 = np.arctan2(-s[..., :2, 1], s[..., :2, 0] * np.sin(beta)[..., None]
                        + s[..., :2, 2] * np.cos(beta)[..., None])
    joints[..., :2, 0] = beta[..., None]
    joints[..., :2, 1] = theta2
    joints[..., :2, 2] = q12
    joints[..., :2, 3] = gamma[..., None] - theta2
    # PRU: link direction Ry(θR)·e_z; tip Ry(θR + θU1)·Rx(θU2) = R.
    theta_r = np.arctan2(s[..., 2:, 0], s[..., 2:, 2])
    joints[..., 2:, 0] = q34
    joints[..., 2:, 1] = theta_r
    joints[..., 2:, 2] = beta[..., None] - theta_r
    joints[..., 2:, 3] = gamma[..., None]
    short = strokes < design.d                                            # a collapsed UPR limb
    if short.any():
        q[..., :2][short] = np.nan
        B[..., :2, :][short] = np.nan
        joints[..., :2, :][short] = np.nan
        link_length[..., :2][short] = np.nan
    return Assembly(z=z, beta=beta, gamma=gamma, R=R, p=p, A=A, B=B, q=q, joints=joints,
                    link_length=link_length, reachable=reachable, margin=margin)


def upr_strokes(design: Design, z, beta, gamma) -> np.ndarray:
    """UPR strokes q1, q2 = |B_i A_i| (paper Eq. 4), ``(..., 2)`` (m), without the full assembly.

    A_i − B_i = p ∓ l1·v ± l2·e_y with v = R·e_y (paper Eqs. 2–3), |p| = z/cosβ and
    p·v = z·sinγ/cosβ, so q² = u² + l1² + l2² − 2·l1·l2·cosγ ∓ 2·l1·u·sinγ with u = z/cosβ.
    The poses are taken as checked (:func:`check_pose_arrays`).
    """
    design = as_design(design)
    return np.sqrt(np.maximum(_stroke_squares(design, z, beta, gamma), 0.0))


def collapsed_upr(design: Design, z, beta, gamma) -> np.ndarray:
    """``(...)`` True where a UPR stroke is shorter than the link diameter d (out of reach,
    see :func:`assemble`); a few vector operations per pose, for large batches."""
    design = as_design(design)
    return (_stroke_squares(design, z, beta, gamma) < design.d**2).any(-1)


def _stroke_squares(design: Design, z, beta, gamma) -> np.ndarray:
    z, beta, gamma = (np.asarray(v, float) for v in (z, beta, gamma))
    u = z / np.cos(beta)
    l1, l2 = design.l1, design.l2
    common = u * u + (l1 * l1 + l2 * l2) - (2 * l1 * l2) * np.cos(gamma)
    cross = (2 * l1) * u * np.sin(gamma)
    return np.stack(np.broadcast_arrays(common - cross, common + cross), -1)


def inverse_displacement(design: Design, z, beta, gamma, on_unreachable: str = "raise") -> np.ndarray:
    """Actuator values (q1, q2, q3, q4) of paper Eq. 4, shape ``(..., 4)`` (m).

    q1, q2 are the UPR strokes |B_i A_i|; q3, q4 the PRU slider heights.

    Raises:
        UnreachablePoseError: see :func:`assemble`.
    """
    return assemble(design, z, beta, gamma, on_unreachable).q


def helix_poses(design: Design, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The helical tool-tip trajectory of paper Eq. 5 and the poses that follow it.

    Args:
        t: times (s); the paper runs t in [0, 20].

    Returns:
        (tool, z, beta, gamma): tool-tip points o' ``(..., 3)`` (m) and the poses.
        Inverse of o' = p + R·(0, 0, h): γ = −asin(y/h), β = atan(x/z'), z = z' − h·cosβ·cosγ.

    Raises:
        InputError: the design has no tool offset (h = 0) to turn the helix into poses.
    """
    design = as_design(design)
    if not design.h > 0:
        raise InputError(f"design h = {design.h!r} m: the helix check needs a tool offset h > 0")
    try:
        t = np.asarray(t, float)
    except (TypeError, ValueError):
        raise InputError(f"t = {t!r}: expected times in s (real numbers)") from None
    if not np.isfinite(t).all():
        raise InputError("t: expected finite times in s")
    w = np.pi / 2                                                          # paper Eq. 5 (rad/s)
    tool = np.stack([0.005 * np.cos(w * t), 0.005 * np.sin(w * t), 0.120 + 0.002 * w * t], -1)
    gamma = -np.arcsin(tool[..., 1] / design.h)
    beta = np.arctan(tool[..., 0] / tool[..., 2])
    z = tool[..., 2] - design.h * np.cos(beta) * np.cos(gamma)
    return tool, z, beta, gamma


def random_reachable_poses(design: Design, count: int, seed: int = 0, margin: float = 0.0):
    """``count`` reachable poses drawn uniformly in the design's ranges (m, rad).

    Args:
        count: how many poses. seed: of the random generator.
        margin: keep poses whose Eq. 4 radicands all exceed ``margin``·l² (0: any
            reachable pose off the singularity).

    Returns:
        (z, beta, gamma), each ``(count,)``.

    Raises:
        InputError: fewer than ``count`` such poses in 100 rounds of draws.
    """
    design = as_design(design)
    for name, v in (("count", count), ("seed", seed)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise InputError(f"{name} = {v!r}: expected a whole number >= 0")
    if isinstance(margin, bool) or not isinstance(margin, (int, float, np.integer, np.floating)) \
            or not 0 <= margin < np.inf:
        raise InputError(f"margin = {margin!r}: expected a finite number >= 0 (a fraction of l²)")
    if count == 0:
        return tuple(np.empty(0) for _ in range(3))
    rng = np.random.default_rng(seed)
    found, got = [], 0
    for _ in range(100):
        n = 4 * count + 16
        z = rng.uniform(*design.z_range, n)
        b = rng.uniform(-design.beta_limit, design.beta_limit, n)
        g = rng.uniform(-design.gamma_limit, design.gamma_limit, n)
        asm = assemble(design, z, b, g, on_unreachable="nan")
        ok = asm.reachable & (asm.margin > margin * design.l**2).all(-1)
        found.append((z[ok], b[ok], g[ok]))
        got += int(ok.sum())
        if got >= count:
            return tuple(np.concatenate(parts)[:count] for parts in zip(*found))
    raise InputError(f"design {design.name!r}: only {got} of {count} random poses are reachable "
                     f"with margin {margin:g}·l²; expected a design that reaches part of its ranges")


def tool_tip(design: Design, z, beta, gamma) -> np.ndarray:
    """Tool tip o' = p + R·(0, 0, h) in O-xyz (m), shape ``(..., 3)``.

    Raises:
        InputError: malformed design or poses.
    """
    design = as_design(design)
    z, beta, gamma = check_pose_arrays(z, beta, gamma)
    return platform_centre(z, beta) + rotation(beta, gamma)[..., :, 2] * design.h


def _raise_unreachable(design, z, beta, gamma, margin, strokes) -> None:
    bad = (np.concatenate([strokes < design.d, margin < 0], -1)).reshape(-1, 4)
    pose = int(np.argmax(bad.any(-1)))
    idx = np.unravel_index(pose, z.shape) if z.ndim else ()
    limb = int(np.argmax(bad[pose])) + 1
    where = (f"pose z = {units.length(z[idx])}, beta = {units.angle(beta[idx])}, "
             f"gamma = {units.angle(gamma[idx])} is out of reach: ")
    if limb <= 2:
        raise UnreachablePoseError(
            where + f"limb {limb} (UPR) needs a stroke q{limb} = {units.length(strokes[idx + (limb - 1,)])}, "
            f"shorter than its link diameter d = {units.length(design.d)}")
    span = np.sqrt(design.l**2 - margin[idx + (limb - 3,)])
    raise UnreachablePoseError(
        where + f"limb {limb} (PRU) needs a horizontal span of {units.length(span)} but its "
        f"link is l = {units.length(design.l)}")
