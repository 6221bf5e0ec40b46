"""Compliance compensation (Klimchik et al.; docs/path.md 3): :func:`compensate` behind ``Mechanism.compensate``.

The commands are the task values c the machine is driven to (its controlled coordinates, the YAML's
``task``), from which the assembly gives the configuration and the actuator values, consistent with
every closure (a redundantly actuated machine too). The loaded tool's coordinates y(c, w) (x, y, z and
the angles of ``task.rotation_order``, of the tool frame) come from the model: the linear deformation
carried to the tool (default), or the nonlinear equilibrium. The fixed point

    c ← c − G⁻¹·(y_ctrl(c, w) − y_ctrl,nominal)

with G = ∂y_ctrl/∂c the rigid machine's closed-loop Jacobian at the nominal pose (tool coordinates
per task coordinate, over the closure-keeping motions) is a chord method: it converges linearly at the
rate at which the deflection changes with the commands, a few steps when the deflection is small
against the workspace. With the nonlinear model each outer step holds the nonlinear model's offset from
the linear one and solves the linear model by that chord, so that few equilibria are needed. What the commands cannot reach (a 3-DoF machine's parasitic coordinates) is the
residual on the other coordinates, reported, not hidden.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ...checks import flag
from ...errors import ConvergenceError, InputError, SingularPoseError
from ..description.sidecar import TASK_COORDINATES
from ..kinematics import motions, tool
from ..kinematics.angles import canonical, like
from ..kinematics.batch_assembly import task_values_batch
from ..loads import entry as loads
from ..spatial.screws import shift_twist, shift_wrench, twist_shift_matrix
from .path import actuator_forces, nominal


@dataclass(frozen=True)
class Compensation:
    """Commands that put the loaded tool on the nominal path, per point (batch-first, ``N`` points).

    Attributes:
        task: ``{coordinate: (N,)}`` the commanded task values (m | rad).
        actuators: ``(N, n_act)`` the commanded actuator values (m | rad), ``name_mot`` order.
        q: ``(N, nq)`` the commanded (unloaded) configurations.
        controlled: names of the coordinates the commands set (the task coordinates).
        before: ``(N, 6)`` the loaded tool's coordinate error at the nominal commands, loaded − nominal,
            over (x, y, z, rx, ry, rz) of the tool frame (m | rad; angles of ``task.rotation_order``).
        after: ``(N, 6)`` the same at the compensated commands.
        iterations: fixed-point steps taken. model: ``"linear"`` or ``"nonlinear"``. tol: the tolerance met.
        actuator_forces: ``(N, n_act)`` the load on each actuator at the commanded pose (N | N·m), as
            ``PathError.actuator_forces`` (:class:`pmstiff.core.machining.path.PathError`) (for a redundantly actuated machine, the
            least-norm split of rigid statics, not the elastic one).
        elements: ``(N,)`` the springs per member of each point's equilibria (:mod:`pmstiff.core.loads.refine`; 0 for
            the linear model).
    """

    task: dict
    actuators: np.ndarray
    q: np.ndarray
    controlled: tuple[str, ...]
    before: np.ndarray
    after: np.ndarray
    iterations: int
    model: str
    tol: float
    actuator_forces: np.ndarray
    elements: np.ndarray | None = None

    @property
    def uncontrolled(self) -> tuple[str, ...]:
        """The coordinates the commands cannot set (empty on a 6-DoF machine)."""
        return tuple(c for c in TASK_COORDINATES if c not in self.controlled)

    @property
    def residual(self) -> np.ndarray:
        """``(N, n_c)`` what is left on the controlled coordinates (within ``tol``)."""
        return self.after[:, [TASK_COORDINATES.index(c) for c in self.controlled]]

    @property
    def uncorrectable(self) -> np.ndarray:
        """``(N, 6 − n_c)`` the error on the coordinates the commands cannot reach (m | rad)."""
        return self.after[:, [TASK_COORDINATES.index(c) for c in self.uncontrolled]]


def tool_coordinates(mech, p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``(N, 6)`` x, y, z (m) and the angles (rad) of ``task.rotation_order`` of poses ``(N, 3)``, ``(N, 3, 3)``."""
    return task_values_batch(p, R, None, mech.task.rotation_order)[0]


def loaded_tool(mech, q, w, gravity, nonlinear: bool, elements=None, memo: dict | None = None,
                points=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The loaded tool's pose ``(N, 3)``, ``(N, 3, 3)`` at configurations ``q`` under wrenches ``w`` at the tool,
    and the springs per member each nonlinear equilibrium used ``(N,)`` (0 for the linear model).

    Linear: p_t + δp_t, exp(δθ)·R_t with δ the deformation carried to the tool; nonlinear: the tool's displacement
    at the equilibrium with the wrench at the tool point of the deformed platform (``at="tool"``), the springs per
    member refined (``elements`` None) or pinned per point to ``elements`` ``(N,)`` without a new estimate.
    ``memo`` ``{path point: Equilibrium}`` (updated) and ``points`` ``(N,)`` (the path points of ``q``): each
    equilibrium starts from that point's last one, else from the previous point's (the same answer, fewer
    Newton iterations: :func:`pmstiff.core.loads.entry.equilibrium`).
    """
    p_t, R_t, r = tool.pose(mech.linkage, q)
    used = np.zeros(len(q), int)
    if not nonlinear:
        D = shift_twist(mech.deformation(q, shift_wrench(w, -r), gravity=gravity), r)
        return p_t + D[:, :3], Rotation.from_rotvec(D[:, 3:]).as_matrix() @ R_t, used
    memo = {} if memo is None else memo
    points = np.arange(len(q)) if points is None else points
    D = np.empty((len(q), 6))
    prev = None
    for i, k in enumerate(points.tolist()):
        pinned = None if elements is None else int(elements[i])
        # stacklevel: the user's call of Mechanism.compensate
        eq = loads.equilibrium(mech, q[i], w[i], gravity, 10, pinned, pinned is None, stacklevel=6, at="tool",
                               start=memo.get(k, prev))
        if eq.limit:
            raise ConvergenceError(f"{mech.name}: compensation of path point {k}: {eq.message}")
        D[i], used[i], memo[k], prev = eq.D, eq.elements, eq, eq
    return p_t + D[:, :3], Rotation.from_rotvec(D[:, 3:]).as_matrix() @ R_t, used


def command_jacobian(mech, q) -> np.ndarray:
    """``(N, n_c, n_c)`` G = ∂(tool's controlled coordinates)/∂(task values), rigid, at configurations ``q``.

    Raises:
        SingularPoseError: the task coordinates do not set the pose there (naming the point).
    """
    names = mech.task_coordinates
    rows = [TASK_COORDINATES.index(c) for c in names]
    Nm = motions.closure_motions(mech.linkage, q)      # with idle motions (a rod spinning about its line) too
    if Nm.shape[2] < len(names):
        raise SingularPoseError(f"{mech.name}: the loops leave {Nm.shape[2]} motions along the path and there are "
                                f"{len(names)} task coordinates {list(names)}; expected at least as many")
    fb = mech.linkage.frame_batch(q, (mech.frame_id(mech.platform_frame), mech.frame_id(mech.task.frame)))
    order = mech.task.rotation_order
    rates_task = task_values_batch(fb.p[:, 1], fb.R[:, 1], fb.J[:, 1] @ Nm, order)[1][:, rows]
    p_t, R_t, r = tool.pose(mech.linkage, q)
    J_t = twist_shift_matrix(r) @ fb.J[:, 0] @ Nm
    rates_tool = task_values_batch(p_t, R_t, J_t, order)[1][:, rows]
    cond = np.linalg.cond(rates_task)                  # (n_c, motions): the idle motions move neither
    if not (cond < 1e12).all():
        i = int(np.flatnonzero(~(cond < 1e12))[0])
        raise SingularPoseError(f"{mech.name}: at path point {i} the task coordinates do not set the pose "
                                f"(condition number {cond[i]:.3g}); expected a point away from singularities")
    return rates_tool @ np.linalg.pinv(rates_task)


def _wrap(e: np.ndarray) -> np.ndarray:
    e = e.copy()
    e[:, 3:] = (e[:, 3:] + np.pi) % (2 * np.pi) - np.pi
    return e


def compensate(mech, path, wrenches, gravity=None, tol: float = 1e-9, nonlinear: bool = False,
               max_iter: int = 30) -> Compensation:
    """:meth:`pmstiff.Mechanism.compensate`."""
    if not (isinstance(tol, numbers.Real) and not isinstance(tol, (bool, np.bool_)) and 0 < tol < np.inf):
        raise InputError(f"tol = {tol!r}: expected a positive number (m | rad)")
    tol = float(tol)
    if not (isinstance(max_iter, (int, np.integer)) and not isinstance(max_iter, bool) and max_iter >= 1):
        raise InputError(f"max_iter = {max_iter!r}: expected a positive integer")
    nonlinear = flag(nonlinear, "nonlinear")
    task, w, q_nom, _ = nominal(mech, path, wrenches)
    names = mech.task_coordinates
    n = len(q_nom)
    rows = [TASK_COORDINATES.index(c) for c in names]
    y_nom = tool_coordinates(mech, *tool.pose(mech.linkage, q_nom)[:2])
    G = command_jacobian(mech, q_nom)
    order = mech.task.rotation_order
    given = np.column_stack([task[k] for k in names])
    c = canonical(names, given, order)         # as the rates of G are taken (the middle angle within ±90°)
    q = q_nom.copy()

    def step(idx: np.ndarray, e_ctrl: np.ndarray) -> None:
        """The chord step c ← c − G⁻¹·e at points ``idx``, and their new configurations."""
        c[idx] -= np.linalg.solve(G[idx], e_ctrl[..., None])[..., 0]
        qs = mech.assemble(task={k: c[idx, j] for j, k in enumerate(names)}, on_invalid="nan")
        qs = qs.reshape(len(idx), -1)
        lost = ~np.isfinite(qs).all(1)
        if lost.any():
            i = int(idx[np.flatnonzero(lost)[0]])
            raise ConvergenceError(f"{mech.name}: compensation of path point {i}: the corrected command "
                                   f"{dict(zip(names, c[i].round(9).tolist()))} is out of reach")
        q[idx] = qs

    def linear_solve(idx: np.ndarray, target: np.ndarray) -> None:
        """Solve the linear model's y_ctrl(c) = ``target`` at points ``idx`` (the inner loop of the nonlinear one)."""
        for _ in range(int(max_iter)):
            p, R, _ = loaded_tool(mech, q[idx], w[idx], gravity, False)
            e = _wrap(tool_coordinates(mech, p, R) - target)[:, rows]
            moving = ~(np.abs(e) <= tol / 10).all(1)
            if not moving.any():
                return
            idx, target = idx[moving], target[moving]
            step(idx, e[moving])

    before = after = None
    todo = np.arange(n)
    elements = None
    memo: dict = {}
    for it in range(int(max_iter) + 1):
        p, R, used = loaded_tool(mech, q[todo], w[todo], gravity, nonlinear,
                                 None if elements is None else elements[todo], memo, todo)
        y = tool_coordinates(mech, p, R)
        e = _wrap(y - y_nom[todo])
        if before is None:                      # the first step refines the springs; the others keep them
            before, after, elements = e.copy(), e.copy(), used
        after[todo] = e
        done = (np.abs(e[:, rows]) <= tol).all(1)
        y, todo = y[~done], todo[~done]
        if not len(todo):
            break
        if it == max_iter:
            i = int(todo[0])
            raise ConvergenceError(f"{mech.name}: compensation of path point {i} did not converge in {max_iter} "
                                   f"steps: controlled error {np.abs(after[i, rows]).max():.3g} m | rad > tol = "
                                   f"{tol:g}; expected a deflection small against the workspace (or a larger tol)")
        if nonlinear:
            # Hold the nonlinear model's offset from the linear one at these commands and solve the linear
            # model (cheap, batched): the offset changes little with the commands, so the next equilibrium
            # usually meets tol; the chord alone would take one equilibrium more.
            p, R, _ = loaded_tool(mech, q[todo], w[todo], gravity, False)
            offset = _wrap(y - tool_coordinates(mech, p, R))
            linear_solve(todo, y_nom[todo] - offset)
        else:
            step(todo, e[~done][:, rows])
    actuators = np.array([mech.actuator_values(qi) for qi in q])
    forces = actuator_forces(mech, q, shift_wrench(w, -tool.pose(mech.linkage, q)[2]), gravity)
    c = like(names, c, given, order)           # the commands as the path writes its angles
    return Compensation({k: c[:, j].copy() for j, k in enumerate(names)}, actuators, q, tuple(names), before,
                        after, it, "nonlinear" if nonlinear else "linear", float(tol), forces, elements)
