"""The elastic error along a tool path (docs/path.md): :func:`path_error` behind ``Mechanism.path_error``.

Each point of the path is a task pose (:mod:`pmstiff.core.machining.path_input`) assembled by the batched assembly,
loaded by a wrench at the tool (base axes). The linear error is the deformation at o carried to the tool
(:mod:`pmstiff.core.kinematics.tool`); the nonlinear one is the tool's displacement at the equilibrium of
:meth:`pmstiff.Mechanism.equilibrium` with ``at="tool"``: the wrench acts at the tool point of the deformed
platform (its moment arm turns with the platform), each point's equilibrium started from the previous one's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...checks import flag
from ...errors import ConvergenceError, InputError, SingularPoseError, UnreachablePoseError
from ..kinematics import assembly, cautions, motions, tool
from ..kinematics.batch_assembly import assemble_batch
from ..loads import entry as loads
from ..spatial.screws import shift_twist, shift_wrench
from . import path_input

#: The batched assembly's wave reach along a path (:func:`pmstiff.core.kinematics.batch_assembly.continuation`; 1.5 for
#: a grid): a path is a chain of small steps, so a wave takes the poses up to 10 spacings beyond the solved
#: ones, each from its nearest solved pose, extrapolated along the path (the secant of its last two): a
#: tenth of the waves of a path sampled finely, the same configurations (to round-off, within the 1e-12
#: closure tolerance).
PATH_REACH = 10.0


@dataclass(frozen=True)
class PathError:
    """The tool's elastic error at each of ``N`` path points (batch-first; NaN rows where ``valid`` is False).

    Attributes:
        translation: ``(N, 3)`` the tool point's displacement under the load, loaded − nominal (m, base axes).
        rotation: ``(N, 3)`` the tool's small rotation (rad, base axes; nonlinear: the log of the rotation).
        actuator_forces: ``(N, n_act)`` the generalised force the load puts on each actuator (N | N·m,
            ``name_mot`` order; negative: a prismatic actuator in compression): rigid statics at the
            nominal pose without gravity, the linear solution's (every actuator, the weight included) with it.
        kappa: ``(N,)`` κ = 1/(Wᵀ·C·W) (J⁻¹) of the wrench at the point (inf for a zero wrench; the same at o
            and at the tool); nonlinear: with the tangent compliance K_T⁻¹ at the point (the wrench acting there).
        valid: ``(N,)`` False where the point is out of reach or singular (``on_invalid="nan"``).
        q: ``(N, nq)`` the nominal (unloaded) configurations.
        position: ``(N, 3)`` the nominal position of the point the error is at (m, base axes).
        wrench: ``(N, 6)`` the wrench at that point (N, N·m, base axes).
        at: ``"tool"`` or ``"o"``. nonlinear: whether the equilibrium was used.
    """

    translation: np.ndarray
    rotation: np.ndarray
    actuator_forces: np.ndarray
    kappa: np.ndarray
    valid: np.ndarray
    q: np.ndarray
    position: np.ndarray
    wrench: np.ndarray
    at: str = "tool"
    nonlinear: bool = False

    @property
    def D(self) -> np.ndarray:
        """``(N, 6)`` translation and rotation together (m, rad), linear first."""
        return np.concatenate([self.translation, self.rotation], 1)


def check_on_invalid(on_invalid) -> str:
    """Raises: InputError for anything but ``"raise"`` or ``"nan"``."""
    if on_invalid not in ("raise", "nan"):
        raise InputError(f"on_invalid = {on_invalid!r}: expected 'raise' or 'nan'")
    return on_invalid


def nominal(mech, path, wrenches, on_invalid: str = "raise"):
    """(task ``{c: (N,)}``, wrenches ``(N, 6)``, nominal configurations ``(N, nq)``, valid ``(N,)``).

    Raises:
        InputError: as :func:`pmstiff.core.machining.path_input.read`; a value that is not finite (``"raise"``).
        UnreachablePoseError: (``"raise"``) a point whose loops do not close, naming the point and its values.
    """
    check_on_invalid(on_invalid)
    task, w = path_input.read(mech, path, wrenches)
    X = np.column_stack([task[c] for c in mech.task_coordinates])
    if on_invalid == "raise":
        check_finite(mech, task)
    if assembly.is_batch(None, task, "nan"):
        q = assemble_batch(mech.linkage, None, task, None, "nan", reach=PATH_REACH)
        cautions.warn_limits(mech.linkage, q)
    else:
        q = mech.assemble(task=task, on_invalid="nan")
    q = q.reshape(len(X), -1)
    valid = np.isfinite(q).all(1)
    if on_invalid == "raise" and not valid.all():
        i = int(np.flatnonzero(~valid)[0])
        raise UnreachablePoseError(f"{mech.name}: path point {i} of {len(X)} ({_values(mech, X[i])}) is out of "
                                   "reach: its loops do not close; expected a pose in the workspace (or "
                                   "on_invalid='nan' for NaN rows)")
    return task, w, q, valid


def check_finite(mech, task: dict) -> None:
    """Raises: InputError naming the first path point of ``task`` ``{c: (N,)}`` with a value that is not finite."""
    X = np.column_stack([task[c] for c in mech.task_coordinates])
    finite = np.isfinite(X).all(1)
    if not finite.all():
        i = int(np.flatnonzero(~finite)[0])
        raise InputError(f"path point {i}: {_values(mech, X[i])}: expected finite values")


def _values(mech, x) -> str:
    return ", ".join(f"{c} = {v * 1e3:.6g} mm" if c in ("x", "y", "z") else f"{c} = {np.degrees(v):.6g}°"
                     for c, v in zip(mech.task_coordinates, x))


def actuator_loads(mech, qs: np.ndarray, w_o: np.ndarray) -> np.ndarray:
    """``(N, n_act)`` rigid statics: τ with τᵀ·q̇_act = w_oᵀ·t_o on every closure-keeping motion (N | N·m).

    Least squares for a redundantly actuated machine (the minimum-norm split, not the elastic one).
    """
    Jc, J_o = motions.jacobians(mech.linkage, qs, mech.frame_id(mech.platform_frame))
    N = motions.closure_motions(mech.linkage, qs, Jc)
    B = J_o @ N                                              # platform twist per motion
    A = N[:, mech.linkage.actuator_v]                        # actuator rates per motion
    rhs = np.einsum("nkd,nk->nd", B, w_o)
    if A.shape[1] == A.shape[2]:                             # as many actuators as motions: one answer
        return np.linalg.solve(np.swapaxes(A, 1, 2), rhs[..., None])[..., 0]
    return np.einsum("nad,nd->na", np.linalg.pinv(np.swapaxes(A, 1, 2)), rhs)


def actuator_forces(mech, qs: np.ndarray, w_o: np.ndarray, gravity) -> np.ndarray:
    """``(N, n_act)`` the load on each actuator (N | N·m) under wrenches ``w_o`` at o: rigid statics
    (:func:`actuator_loads`) without gravity, the engine's loaded solution (weight included) with it."""
    if gravity is None:
        return actuator_loads(mech, qs, w_o)
    sol = mech.solve(np.atleast_2d(qs), np.atleast_2d(w_o), gravity=gravity)      # one batched record
    return np.column_stack([sol.actuator_forces[a] for a in mech.actuators])


def path_error(mech, path, wrenches, gravity=None, nonlinear: bool = False, at: str = "tool",
               on_invalid: str = "raise") -> PathError:
    """:meth:`pmstiff.Mechanism.path_error`."""
    tool.check_at(at)
    nonlinear = flag(nonlinear, "nonlinear")
    _, w, q, valid = nominal(mech, path, wrenches, on_invalid)
    n = len(q)
    p_t, _, r = tool.pose(mech.linkage, q)
    if at == "o":
        p_t = p_t - r
        r = np.where(np.isfinite(r), 0.0, np.nan)
    w_o = shift_wrench(w, -r)
    D = np.full((n, 6), np.nan)
    kappa = np.full(n, np.nan)
    forces = np.full((n, len(mech.actuators)), np.nan)
    idx = np.flatnonzero(valid)
    if nonlinear:
        prev = None
        for i in idx:
            try:
                eq = loads.equilibrium(mech, q[i], w[i], gravity, 10, None, stacklevel=5, at=at, start=prev)
            except (SingularPoseError, ConvergenceError) as exc:
                if on_invalid == "raise":
                    raise type(exc)(f"path point {i}: {exc}") from None
                continue
            if eq.limit:
                if on_invalid == "raise":
                    raise ConvergenceError(f"{mech.name}: path point {i}: {eq.message}; no equilibrium under the "
                                           "full load")
                continue
            D[i], prev = eq.D, eq
            kappa[i] = _kappa(w[i], np.linalg.inv(eq.K_T))
    elif len(idx):
        C = mech.compliance(q[idx], on_invalid=on_invalid)                # one stiffness evaluation for D and κ
        with np.errstate(divide="ignore"):
            kappa[idx] = 1.0 / np.einsum("ni,nij,nj->n", w_o[idx], C, w_o[idx])
        if gravity is None:
            D_o = np.einsum("nij,nj->ni", C, w_o[idx])
        else:
            try:                        # one solution per point gives D and the actuator loads together
                sol = mech.solve(q[idx], w_o[idx], gravity=gravity)
            except SingularPoseError:
                if on_invalid == "raise":
                    raise
                D_o = mech.deformation(q[idx], w_o[idx], on_invalid=on_invalid, gravity=gravity)
            else:
                D_o = np.atleast_2d(sol.D)
                forces[idx] = np.column_stack([np.atleast_1d(sol.actuator_forces[a]) for a in mech.actuators])
        D[idx] = shift_twist(D_o, r[idx])
    ok = np.isfinite(D).all(1)
    valid = valid & ok
    idx = np.flatnonzero(valid & ~np.isfinite(forces).all(1))
    if len(idx):
        forces[idx] = actuator_forces(mech, q[idx], w_o[idx], gravity)
    D[~valid], kappa[~valid] = np.nan, np.nan
    return PathError(D[:, :3], D[:, 3:], forces, kappa, valid, q, p_t, np.array(w, float), at, nonlinear)


def _kappa(w: np.ndarray, C: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return 1.0 / np.einsum("...i,...ij,...j->...", w, C, w)
