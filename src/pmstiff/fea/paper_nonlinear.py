"""Geometrically nonlinear frame model of the manipulator in OpenSees (corotational).

The linear model of :mod:`pmstiff.fea` holds the joints with ``zeroLength``
elements, whose axes stay fixed in space: under large rotations they stop
releasing the right directions, and ``rigidLink`` is a small-rotation constraint.
Here every part is a corotational beam (``geomTransf('Corotational')``), so every
local frame turns with its body:

- a flexible link is ``elements`` ``forceBeamColumn`` elements with an elastic
  Timoshenko section (``section('Elastic', ..., G, J, k, k)``, shear area k·A);
- a revolute joint about axis a through X is a short beam from X to X + ε·a,
  very soft in torsion (the free rotation about a) and very stiff otherwise; a
  pin may sit anywhere on its axis, so the offset ε·a changes nothing. A U joint
  is two such pins through the same point, joined by a stiff cross piece;
- the rigid platform and the cross pieces are stiff elastic beams.

"Stiff" and "soft" are ratios to the link's own stiffness (E·A/l, E·I/l). Loads
are dead: a fixed force and a fixed-axis moment at o, base axes (N, N·m), applied
in load steps (``LoadControl``, Newton with step halving). The platform rotation
is read from the platform's node positions (rotation vector, rad), not from the
nodal rotation DOFs, which OpenSees accumulates additively.
"""

from __future__ import annotations

import numpy as np

from ..core.screws import check_wrench
from ..errors import ConvergenceError, InputError
from ..machines.upr_pru.design import Design
from ..machines.upr_pru.kinematics import assemble
from ..machines.upr_pru.stiffness import deformation as analytic
from .tools import check_options, new_model, opensees, perpendicular, relative_errors

STIFF = 1e6          #: joint and rigid-body stiffness over the link stiffness
SOFT = 1e-6          #: free joint rotation stiffness over the link bending stiffness E·I/l
# Not the generic model's 1e5/1e-5 (pmstiff.fea.corotational, where 1e6 stalls Newton): here 1e6 converges
# and holds the linear limit to 2.5e-5 of the closed form, 1e5 only to 2.5e-4 (tests/test_fea.py).
JOINT_LENGTH = 1e-3  #: ε of the joint beams, as a fraction of the PRU link length l


class Frame:
    """Tag bookkeeping for a corotational OpenSees frame (SI units).

    Args:
        ops: the openseespy module (model already created by :func:`pmstiff.fea.new_model`).
        E, G, area, inertia, polar, k_shear: link material and section (Pa, m², m⁴, -).
        length: reference link length l (m) for the stiff/soft ratios.
        stiff, soft: see :data:`STIFF`, :data:`SOFT`. joint_length: ε (m).
    """

    def __init__(self, ops, E: float, G: float, area: float, inertia: float, polar: float,
                 k_shear: float, length: float, stiff: float = STIFF, soft: float = SOFT,
                 joint_length: float | None = None):
        self.ops, self.E, self.G = ops, E, G
        self.area, self.inertia, self.polar, self.k = area, inertia, polar, k_shear
        self.length, self.stiff, self.soft = length, stiff, soft
        self.eps = JOINT_LENGTH * length if joint_length is None else joint_length
        self.xyz: dict[int, np.ndarray] = {}
        self._node = self._ele = self._transf = 0
        self._section = None

    @classmethod
    def for_design(cls, ops, design: Design, **kw) -> "Frame":
        """A frame with the 2UPR–2PRU link section and material of ``design`` (SI)."""
        return cls(ops, design.E, design.G, design.area, design.inertia, design.polar_inertia,
                   design.k_shear, design.l, **kw)

    def node(self, x) -> int:
        """A new node at ``x`` (3,) m in base axes; returns its tag."""
        self._node += 1
        self.xyz[self._node] = np.asarray(x, float).copy()
        self.ops.node(self._node, *self.xyz[self._node])
        return self._node

    def fix(self, n: int) -> None:
        """Clamp node ``n`` (all six degrees of freedom)."""
        self.ops.fix(n, 1, 1, 1, 1, 1, 1)

    def _transform(self, n1: int, n2: int) -> int:
        self._transf += 1
        self.ops.geomTransf("Corotational", self._transf,
                            *perpendicular(self.xyz[n2] - self.xyz[n1]))
        return self._transf

    def _elastic(self, n1: int, n2: int, torsion_soft: bool) -> None:
        """A stiff elastic beam; its stiffness ∝ 1/length is scaled back to ``stiff``× the link's."""
        L = float(np.linalg.norm(self.xyz[n2] - self.xyz[n1]))
        f = self.stiff * L / self.length
        J = (self.soft * self.E * self.inertia * L / (self.G * self.length) if torsion_soft
             else f * self.polar)
        self._ele += 1
        self.ops.element("elasticBeamColumn", self._ele, n1, n2, f * self.area, self.E, self.G,
                         J, f * self.inertia, f * self.inertia, self._transform(n1, n2))

    def rigid(self, n1: int, n2: int) -> None:
        """A stiff beam between two nodes of one rigid body."""
        self._elastic(n1, n2, torsion_soft=False)

    def pin(self, n1: int, axis) -> int:
        """A revolute joint about ``axis`` through node ``n1``; returns the other body's node."""
        axis = np.asarray(axis, float) / np.linalg.norm(axis)
        n2 = self.node(self.xyz[n1] + self.eps * axis)
        self._elastic(n1, n2, torsion_soft=True)
        return n2

    def universal(self, n1: int, first, second) -> int:
        """A U joint at node ``n1``: pin about ``first``, cross piece, pin about ``second``.

        Returns a new node of the far body at the joint centre.
        """
        cross = self.pin(n1, first)
        centre = self.node(self.xyz[n1])
        self.rigid(cross, centre)
        tip = self.pin(centre, second)
        out = self.node(self.xyz[n1])
        self.rigid(tip, out)
        return out

    def link(self, n1: int, end, elements: int) -> int:
        """A flexible link from node ``n1`` to point ``end``: corotational force-based
        Timoshenko elements. Returns the end node."""
        if self._section is None:
            self._section = 1
            self.ops.section("Elastic", 1, self.E, self.area, self.inertia, self.inertia, self.G,
                             self.polar, self.k, self.k)
            self.ops.beamIntegration("Lobatto", 1, 1, 3)
        start = self.xyz[n1]
        end = np.asarray(end, float)
        nodes = [n1] + [self.node(start + (end - start) * j / elements)
                        for j in range(1, elements + 1)]
        transf = self._transform(n1, nodes[-1])
        for a, b in zip(nodes[:-1], nodes[1:]):
            self._ele += 1
            self.ops.element("forceBeamColumn", self._ele, a, b, transf, 1)
        return nodes[-1]

    def position(self, n: int) -> np.ndarray:
        """Current position of node ``n`` (m)."""
        return self.xyz[n] + np.asarray(self.ops.nodeDisp(n)[:3])


def body_rotation(x0, x1) -> np.ndarray:
    """Rotation vector (rad, (3,)) of the best rigid motion taking points x0 to x1 (Kabsch)."""
    from scipy.spatial.transform import Rotation
    a = np.asarray(x0, float) - np.mean(x0, 0)
    b = np.asarray(x1, float) - np.mean(x1, 0)
    u, _, vt = np.linalg.svd(b.T @ a)
    R = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
    return Rotation.from_matrix(R).as_rotvec()


def setup_static(ops, tol: float = 1e-10, iterations: int = 15) -> None:
    """Newton static analysis with a displacement-increment test (tolerance in m and rad)."""
    ops.system("UmfPack")
    ops.numberer("RCM")
    ops.constraints("Plain")
    ops.test("NormDispIncr", tol, iterations)
    ops.algorithm("Newton")
    ops.integrator("LoadControl", 0.1)
    ops.analysis("Static")


def step_to(ops, targets, max_step: float, on_step=None, min_step: float = 1e-6) -> float:
    """Load-control the pattern(s) through the load factors ``targets`` (ascending).

    The step starts at ``max_step``, is halved on a failed Newton solve and grows
    again (×1.5, up to ``max_step``) after easy ones; ``on_step`` (called with the
    factor reached) runs at each target. Returns the last converged load factor
    (below the last target when the step fell under ``min_step``).
    """
    lam, step = 0.0, max_step
    for target in targets:
        while lam < target - 1e-12:
            h = min(step, target - lam)
            ops.integrator("LoadControl", h)
            if ops.analyze(1) != 0:                  # OpenSees reverts to the last commit
                step = h / 2
                if step < min_step:
                    return lam
                continue
            lam += h
            if ops.testIter() <= 8:
                step = min(max_step, 1.5 * step)
        if on_step is not None:
            on_step(lam)
    return lam


def build_manipulator(ops, design: Design, z: float, beta: float, gamma: float,
                      elements: int, **frame_options) -> tuple[Frame, int, list[int]]:
    """The corotational manipulator model at one pose; returns (frame, o node, platform nodes).

    Raises:
        UnreachablePoseError: the pose is out of reach.
    """
    asm = assemble(design, z, beta, gamma)
    new_model(ops)
    f = Frame.for_design(ops, design, **frame_options)
    y, u = np.array([0.0, 1.0, 0.0]), asm.R[:, 0]
    o = f.node(asm.p)
    platform = [o]
    for i in range(4):
        A, B = asm.A[i], asm.B[i]
        if i < 2:   # UPR: U at B (y base-fixed, u), locked P, R at A about u
            ground = f.node(B)
            f.fix(ground)
            start = f.universal(ground, y, u)
            top = f.pin(f.link(start, A, elements), u)
        else:       # PRU: locked slider, R at B about y, U at A (y on the link, u)
            ground = f.node(B - f.eps * y)
            f.fix(ground)
            start = f.pin(ground, y)
            top = f.universal(f.link(start, A, elements), y, u)
        f.rigid(o, top)
        platform.append(top)
    return f, o, platform


def check_factors(factors) -> np.ndarray:
    f = np.asarray(factors, float).ravel()
    if f.size == 0 or not np.isfinite(f).all() or (f <= 0).any() or (np.diff(f) <= 0).any():
        raise InputError(f"load factors {factors!r}: expected positive, strictly increasing numbers")
    return f


def deformation_path(design: Design, z: float, beta: float, gamma: float, wrench,
                     factors=(1.0,), elements: int = 8, max_step: float = 0.02,
                     min_step: float = 1e-6, **frame_options) -> dict:
    """Nonlinear platform deformation at o under the load scaled by each factor.

    Args:
        design: the manipulator. z, beta, gamma: one pose (m, rad, rad).
        wrench: W_M at o, base axes (N, N·m), ``(6,)``, applied as a dead load.
        factors: increasing load factors at which to record (the last one is the goal).
        elements: corotational Timoshenko elements per link.
        max_step: largest load step (fraction of the full load).
        min_step: give up when a halved step falls below this.
        frame_options: ``stiff``, ``soft``, ``joint_length`` of :class:`Frame`.

    Returns:
        ``{"factors": (n,), "D": (n, 6), "reached": float, "converged": bool}``: the
        factors reached, the deformations there (δx, δy, δz in m; the platform's
        rotation vector in rad, base axes), the last converged load factor, and
        whether it is the last requested one.

    Raises:
        ImportError: openseespy is missing. UnreachablePoseError: pose out of reach.
        InputError: bad wrench, options or factors.
    """
    elements, _ = check_options(elements, 1.0)
    w = check_wrench(wrench)
    if w.shape != (6,):
        raise InputError(f"wrench of shape {w.shape}: expected one (6,) load")
    factors = check_factors(factors)
    ops = opensees()
    try:
        f, o, platform = build_manipulator(ops, design, float(z), float(beta), float(gamma),
                                           elements, **frame_options)
        return load_path(ops, f, o, platform, w, factors, max_step, min_step)
    finally:
        ops.wipe()


def load_path(ops, frame, node: int, probes, w, factors, max_step: float, min_step: float,
              iterations: int = 15) -> dict:
    """Apply the dead load ``w`` at ``node`` in steps up to each factor and record the platform's
    displacement (its first probe point) and rotation vector (Kabsch over the probes).

    Returns: ``{"factors", "D" (n, 6), "reached", "converged"}`` as :func:`deformation_path`.
    """
    x0 = np.array([frame.xyz[n] for n in probes])
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(node, *w)
    setup_static(ops, iterations=iterations)
    got, D = [], []

    def record(lam: float) -> None:
        x1 = np.array([frame.position(n) for n in probes])
        got.append(lam)
        D.append(np.concatenate([x1[0] - x0[0], body_rotation(x0, x1)]))

    reached = step_to(ops, factors, max_step, record, min_step)
    return {"factors": np.array(got), "D": np.array(D).reshape(-1, 6), "reached": reached,
            "converged": bool(len(got) == len(factors))}


def deformation(design: Design, z: float, beta: float, gamma: float, wrench,
                elements: int = 8, **options) -> np.ndarray:
    """Geometrically nonlinear platform deformation at o, ``(6,)`` (m; rotation vector, rad).

    Raises:
        ConvergenceError: Newton failed before the full load (the message gives the
            factor reached). ImportError, UnreachablePoseError, InputError: see
            :func:`deformation_path`.
    """
    out = deformation_path(design, z, beta, gamma, wrench, (1.0,), elements, **options)
    if not out["converged"]:
        raise ConvergenceError(f"nonlinear FE solve stopped at load factor {out['reached']:.4g} "
                               "of the requested load: expected to reach 1")
    return out["D"][-1]


def threshold(factors, errors, level: float) -> float | None:
    """First load factor where ``errors`` reaches ``level`` (log–log interpolation);
    None when it never does."""
    f, e = np.asarray(factors, float), np.asarray(errors, float)
    above = np.nonzero(e >= level)[0]
    if above.size == 0:
        return None
    k = int(above[0])
    if k == 0:
        return float(f[0])
    t = (np.log(level) - np.log(e[k - 1])) / (np.log(e[k]) - np.log(e[k - 1]))
    return float(np.exp(np.log(f[k - 1]) + t * (np.log(f[k]) - np.log(f[k - 1]))))


def load_sweep(design: Design, z: float, beta: float, gamma: float, wrench,
               factors=None, elements: int = 8, levels=(0.01, 0.05), **options) -> dict:
    """Relative error of the linear model against the nonlinear FE as the load grows.

    The linear deformation at factor λ is λ·D_M (paper Eq. 21 model). Errors as in
    :func:`pmstiff.fea.relative_errors` (translation and rotation parts separately),
    with the nonlinear result as reference.

    Returns:
        dict with ``factors`` (n,), ``linear`` and ``nonlinear`` (n, 6) (m, rad),
        ``err_translation``, ``err_rotation``, ``err_max`` (n,), ``reached``,
        ``converged`` and ``thresholds`` {level: factor or None}.

    Raises:
        ImportError, UnreachablePoseError, InputError: see :func:`deformation_path`.
    """
    factors = np.logspace(-3, 0, 13) if factors is None else check_factors(factors)
    path = deformation_path(design, z, beta, gamma, wrench, factors, elements, **options)
    lam = path["factors"]
    lin = lam[:, None] * analytic(design, z, beta, gamma, wrench)[None, :]
    errs = np.array([relative_errors(a, b) for a, b in zip(lin, path["D"])]).reshape(-1, 2)
    worst = errs.max(axis=1)
    return {"factors": lam, "linear": lin, "nonlinear": path["D"], "err_translation": errs[:, 0],
            "err_rotation": errs[:, 1], "err_max": worst, "reached": path["reached"],
            "converged": path["converged"],
            "thresholds": {lv: threshold(lam, worst, lv) for lv in levels}}


def cantilever(E: float, G: float, area: float, inertia: float, polar: float, k_shear: float,
               length: float, load, factors=(1.0,), elements: int = 16,
               max_step: float = 0.05) -> np.ndarray:
    """Large-deflection cantilever along +x clamped at the origin, dead ``load`` (6,) at the tip.

    Returns ``(n, 6)``: tip position (m) and nodal rotation DOFs (rad; the rotation
    angle for planar bending about a fixed axis) at each factor reached.

    Raises:
        ImportError: openseespy is missing. ConvergenceError: Newton failed.
    """
    ops = opensees()
    new_model(ops)
    f = Frame(ops, E, G, area, inertia, polar, k_shear, length)
    root = f.node((0.0, 0.0, 0.0))
    f.fix(root)
    tip = f.link(root, (length, 0.0, 0.0), elements)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(tip, *np.asarray(load, float))
    setup_static(ops, iterations=30)
    out = []
    reached = step_to(ops, check_factors(factors), max_step,
                      lambda lam: out.append(np.concatenate([f.position(tip),
                                                             ops.nodeDisp(tip)[3:]])))
    ops.wipe()
    if len(out) < len(factors):
        raise ConvergenceError(f"cantilever solve stopped at load factor {reached:.4g}: "
                               "expected to reach every requested factor")
    return np.array(out)
