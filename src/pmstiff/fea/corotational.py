"""Geometrically nonlinear (corotational) OpenSees model of any described machine.

The same parts, joints and beams as the linear model (:func:`pmstiff.fea.layout.layout`), but
every piece turns with its body (``geomTransf('Corotational')``): a ``zeroLength`` joint keeps
its axes fixed in space and ``rigidLink`` is a small-rotation constraint, so under large motions
neither releases the right directions. The paper's 2UPR–2PRU uses this model too, through
:mod:`pmstiff.fea.paper` (a Design and a pose in, this model of its description out).

- a member is ``elements`` corotational ``forceBeamColumn`` elements with an elastic
  Timoshenko section (shear coefficients A_y/A, A_z/A) per segment;
- a rigid part is a star of stiff elastic beams from its first point to the others;
- each free rotation of a joint is a pin: a short beam from the joint point X to X + ε·a, soft
  in torsion about a and stiff otherwise, then a stiff beam back to X; the motions of a joint
  (U: two, spherical or 3d closure: three) are pins in series in the joint's own order, so a
  U's second axis turns with its first. A free slide is a short beam along the axis, soft in
  extension. A compliant actuator's pin or slide has its spring's stiffness instead;
- a bearing stiffness stays a ``zeroLength`` element (fixed axes: its deflections are small).

"Stiff" and "soft" are ``stiff`` and ``soft`` times the stiffest member's E·A/L, E·I/L. Dead
loads at the platform origin, base axes, in load steps (Newton with step halving,
:mod:`pmstiff.fea.stepping`). The platform's rotation is its rotation vector from the positions
of its points (Kabsch), not the nodal rotation DOFs, which OpenSees accumulates additively.
:func:`cantilever` is one member of this model clamped at one end: the element check against the
elastica.
"""

from __future__ import annotations

import numpy as np

from ..core.spatial.screws import check_wrench
from ..errors import ConvergenceError, InputError
from .layout import FrameSpec, Layout, layout
from .linear import FrameModel, deformation_spec, spec_of
from .opensees import check_options, new_model, opensees, perpendicular, relative_errors
from .spec import Beam, Part, Segment
from .stepping import check_factors, load_path, threshold

# 1e5/1e-5 hold the 2UPR–2PRU's linear limit to 1e-5 of its closed form with 8 elements per member
# (the penalty error goes with 1/stiff: tests/fea). 1e6/1e-6 converge too (every gallery machine, the
# 2UPR–2PRU at the full Table 2 case 4 load) and move that result by 2.5e-5: the extra decade of
# stiff-to-soft ratio buys nothing the checks can see.
STIFF = 1e5          #: joints and rigid parts over the stiffest member's stiffness
SOFT = 1e-5          #: free joint motions over the same
JOINT_LENGTH = 1e-2  #: ε of the pin and slide beams, as a fraction of the longest member (docs/fea.md)


class CorotationalFrame:
    """Tag bookkeeping of one corotational OpenSees model of a layout (SI units)."""

    def __init__(self, ops, lay: Layout, elements: int, stiff: float = STIFF, soft: float = SOFT,
                 joint_length: float | None = None):
        kt, kr, length = lay.stiffness_scale
        self.ops, self.lay, self.elements = ops, lay, elements
        self.kt, self.kr, self.stiff, self.soft = kt, kr, stiff, soft
        self.eps = JOINT_LENGTH * length if joint_length is None else joint_length
        self.xyz: dict[int, np.ndarray] = {}
        self.nodes: dict[tuple, int] = {}
        self.n = self.ele = self.transf = self.sec = 0

    def node(self, x) -> int:
        self.n += 1
        self.xyz[self.n] = np.asarray(x, float).copy()
        self.ops.node(self.n, *self.xyz[self.n])
        return self.n

    def _transform(self, n1: int, n2: int, y=None) -> int:
        axis = self.xyz[n2] - self.xyz[n1]
        axis = axis / np.linalg.norm(axis)
        self.transf += 1
        vecxz = perpendicular(axis) if y is None else np.cross(axis, y)
        self.ops.geomTransf("Corotational", self.transf, *vecxz)
        return self.transf

    def elastic(self, n1: int, n2: int, axial: float, torsion: float, bending: float) -> None:
        """A beam n1–n2 with axial stiffness E·A/L = ``axial`` (N/m), torsion G·J/L =
        ``torsion`` and bending E·I/L = ``bending`` (N·m/rad); E = G = 1 Pa."""
        L = float(np.linalg.norm(self.xyz[n2] - self.xyz[n1]))
        self.ele += 1
        self.ops.element("elasticBeamColumn", self.ele, n1, n2, axial * L, 1.0, 1.0, torsion * L,
                         bending * L, bending * L, self._transform(n1, n2))

    def rigid(self, n1: int, n2: int) -> None:
        """A stiff beam: ``stiff`` × the member stiffness in every direction, its bending also
        stiff against transverse loads (12·E·I/L³ ≥ stiff·k_t: a long rigid arm bends too)."""
        s_t, s_r = self.stiff * self.kt, self.stiff * self.kr
        L = float(np.linalg.norm(self.xyz[n2] - self.xyz[n1]))
        s_b = max(s_r, s_t * L**2 / 12)
        self.elastic(n1, n2, s_t, max(s_r, s_t * L**2 / 12), s_b)

    def parts(self) -> None:
        for part in self.lay.parts:
            for k, x in enumerate(part.points):
                self.nodes[(part.index, k)] = n = self.node(x)
                if part.base:
                    self.ops.fix(n, 1, 1, 1, 1, 1, 1)
                elif k:
                    self.rigid(self.nodes[(part.index, 0)], n)

    def release(self, r) -> None:
        n1, n2 = self.nodes[r.parent], self.nodes[r.child]
        if r.bearing is not None:
            mid = self.node(r.position)
            self._bearing(mid, n2, r)
            n2 = mid
        if not r.motions:
            self.rigid_zero(n1, n2, r)
            return
        prev = n1
        for k, (slides, a) in enumerate(r.motions):
            tip = self.node(self.xyz[prev] + self.eps * a)
            k_free = r.spring.get(r.free[0], None) if r.spring else None
            s_t, s_r = self.stiff * self.kt, self.stiff * self.kr
            if slides:
                self.elastic(prev, tip, k_free if k_free is not None else self.soft * self.kt,
                             s_r, s_r)
            else:
                self.elastic(prev, tip, s_t, k_free if k_free is not None else self.soft * self.kr,
                             s_r)
            nxt = n2 if k == len(r.motions) - 1 else self.node(r.position)
            self.rigid(tip, nxt)
            prev = nxt

    def _link(self, n1: int, n2: int) -> None:
        """A rigid arm n1 → n2 made by the spring model (its nodes are this model's nodes)."""
        self.xyz[n2] = np.asarray(self.ops.nodeCoord(n2), float)
        self.ele = self._spring_model.ele
        self.rigid(n1, n2)
        self._spring_model.ele = self.ele

    def _springs(self):
        """The linear model's spring maker, sharing this model's element tags."""
        if not hasattr(self, "_spring_model"):
            self._spring_model = FrameModel(self.ops, self.lay, self.stiff, self.soft)
            self._spring_model.nodes = self.nodes
        self._spring_model.ele = self.ele
        return self._spring_model

    def rigid_zero(self, n1: int, n2: int, r) -> None:
        """Two coincident nodes held together: a stiff ``zeroLength``."""
        m = self._springs()
        m.spring(n1, n2, np.eye(3), {d: m.stiff[d > 3] for d in range(1, 7)})
        self.ele = m.ele

    def _bearing(self, n1: int, n2: int, r) -> None:
        m = self._springs()
        m.n = self.n
        m.bearing(n1, n2, r, link=self._link)
        self.n = m.n
        self.ele = m.ele

    def beam(self, b) -> None:
        start, end = self.nodes[b.start], self.nodes[b.end]
        x0, x1 = self.xyz[start], self.xyz[end]
        total = sum(length for length, _ in b.segments)
        axis = (x1 - x0) / np.linalg.norm(x1 - x0)
        transf = self._transform(start, end, b.y_axis)
        prev, s0 = start, 0.0
        for i, (length, sec) in enumerate(b.segments):
            self.sec += 1
            self.ops.section("Elastic", self.sec, sec.E, sec.A, sec.Iz, sec.Iy, sec.G, sec.J,
                             sec.Ay / sec.A, sec.Az / sec.A)
            self.ops.beamIntegration("Lobatto", self.sec, self.sec, 3)
            n = max(1, round(self.elements * length / total))
            for k in range(1, n + 1):
                last = k == n and i == len(b.segments) - 1
                node = end if last else self.node(x0 + axis * (s0 + length * k / n) / total
                                                  * np.linalg.norm(x1 - x0))
                self.ele += 1
                self.ops.element("forceBeamColumn", self.ele, prev, node, transf, self.sec)
                prev = node
            s0 += length

    def position(self, n: int) -> np.ndarray:
        return self.xyz[n] + np.asarray(self.ops.nodeDisp(n)[:3])


def build(ops, lay: Layout, elements: int, **options) -> tuple[CorotationalFrame, int, list]:
    """The corotational model of ``lay``; returns (frame, platform node, platform probe nodes)."""
    new_model(ops)
    f = CorotationalFrame(ops, lay, elements, **options)
    f.parts()
    for r in lay.releases:
        f.release(r)
    for b in lay.beams:
        f.beam(b)
    o = f.nodes[lay.platform]
    length = lay.stiffness_scale[2]
    probes = [o]
    for e in np.eye(3)[:2]:                      # two points off o: the platform's rotation
        probes.append(f.node(f.xyz[o] + length * e))
        f.rigid(o, probes[-1])
    return f, o, probes


def deformation_path(spec: FrameSpec, q, wrench, factors=(1.0,), elements: int = 4,
                     max_step: float = 0.05, min_step: float = 1e-6, point=None, **options) -> dict:
    """Nonlinear platform deformation at o under the load scaled by each factor.

    Args:
        spec: the machine (:func:`pmstiff.fea.linear.spec_of` of a Mechanism). q: (nq,).
        wrench: (6,) dead load at o, base axes (N, N·m); with ``point``, at that point.
        factors: increasing load factors to record (the last is the goal).
        elements: corotational elements per member. max_step, min_step: load steps.
        point: ``(3,)`` r = p − p_o (m, base axes, unloaded): the load acts at a node there, joined to o by a
            stiff beam, so that its arm turns with the platform (a tool point); None: at o.
        options: ``stiff``, ``soft``, ``joint_length`` of :class:`CorotationalFrame`.

    Returns:
        ``{"factors": (n,), "D": (n, 6), "reached": float, "converged": bool}``: platform
        displacement (m) and rotation vector (rad), base axes, at each factor reached.

    Raises:
        ImportError: openseespy missing. DesignError: see :func:`pmstiff.fea.layout.layout`.
        InputError: bad wrench, options or factors.
    """
    elements, _ = check_options(elements, 1.0)
    w = check_wrench(wrench)
    if w.shape != (6,):
        raise InputError(f"wrench of shape {w.shape}: expected one (6,) load")
    factors = check_factors(factors)
    lay = layout(spec, q)
    ops = opensees()
    try:
        f, o, probes = build(ops, lay, elements, **options)
        node = o
        if point is not None:
            r = np.asarray(point, float).reshape(3)
            if np.abs(r).max() > 0:
                node = f.node(f.xyz[o] + r)
                f.rigid(o, node)
        return load_path(ops, f, node, probes, w, factors, max_step, min_step, iterations=25)
    finally:
        ops.wipe()


def load_sweep(mechanism, q, wrench, factors=None, elements: int = 4, reference=None,
               levels=(0.01, 0.05), **options) -> dict:
    """Relative error of the linear model against the corotational FE as the load grows.

    Args:
        mechanism: a :class:`pmstiff.Mechanism` (or a FrameSpec). q: (nq,) assembled.
        wrench: (6,) at o, base axes (N, N·m): the load at factor 1.
        factors: increasing load factors (default 13 from 1e-3 to 1, log spaced).
        reference: the linear deformation (6,) at factor 1 (m, rad); default the linear FE.

    Returns:
        dict with ``factors`` (n,), ``linear``, ``nonlinear`` (n, 6) (m, rad),
        ``err_translation``, ``err_rotation``, ``err_max`` (n,), ``reached``, ``converged``,
        ``thresholds`` {level: load factor where err_max passes it, or None}. Errors as
        :func:`pmstiff.fea.relative_errors`, the nonlinear result as reference.

    Raises:
        see :func:`deformation_path`.
    """
    spec = mechanism if isinstance(mechanism, FrameSpec) else spec_of(mechanism)
    factors = np.logspace(-3, 0, 13) if factors is None else check_factors(factors)
    lin1 = deformation_spec(spec, q, wrench) if reference is None else np.asarray(reference, float)
    path = deformation_path(spec, q, wrench, factors, elements, **options)
    lam = path["factors"]
    lin = lam[:, None] * lin1[None, :]
    errs = np.array([relative_errors(a, b) for a, b in zip(lin, path["D"])]).reshape(-1, 2)
    worst = errs.max(axis=1) if len(errs) else np.zeros(0)
    return {"factors": lam, "linear": lin, "nonlinear": path["D"], "err_translation": errs[:, 0],
            "err_rotation": errs[:, 1], "err_max": worst, "reached": path["reached"],
            "converged": path["converged"],
            "thresholds": {lv: threshold(lam, worst, lv) for lv in levels}}


def deformation(mechanism, q, wrench, elements: int = 4, point=None, **options) -> np.ndarray:
    """Geometrically nonlinear platform deformation at o, (6,) (m; rotation vector, rad), under the dead
    ``wrench`` at o or at ``point`` (r from o, base axes: :func:`deformation_path`).

    Raises:
        ConvergenceError: Newton failed before the full load. See also :func:`deformation_path`.
    """
    spec = mechanism if isinstance(mechanism, FrameSpec) else spec_of(mechanism)
    out = deformation_path(spec, q, wrench, (1.0,), elements, point=point, **options)
    if not out["converged"]:
        raise ConvergenceError(f"nonlinear FE solve stopped at load factor {out['reached']:.4g} "
                               "of the requested load: expected to reach 1")
    return out["D"][-1]


def cantilever(E: float, G: float, area: float, inertia: float, polar: float, k_shear: float,
               length: float, load, factors=(1.0,), elements: int = 16,
               max_step: float = 0.05) -> np.ndarray:
    """Large-deflection cantilever along +x clamped at the origin, dead ``load`` (6,) at the tip.

    One member of this model (``elements`` corotational elements, elastic Timoshenko section with
    shear area ``k_shear``·``area``, equal bending inertias) from a clamped part to a free one.

    Returns:
        ``(n, 6)``: the tip position (m) and the tip node's rotation DOFs (rad; for a planar
        bending about a fixed axis, the rotation angle, past 2π too) at each factor.

    Raises:
        ImportError: openseespy is missing. ConvergenceError: Newton failed.
        InputError: bad factors or ``elements``.
    """
    elements, _ = check_options(elements, 1.0)
    factors = check_factors(factors)
    seg = Segment(None, E, G, area, inertia, inertia, polar, k_shear * area, k_shear * area)
    tip = np.array([length, 0.0, 0.0])
    beam = Beam("link", (0, 0), (1, 0), ((length, seg),), np.array([0.0, 1.0, 0.0]))
    # stiff parts (the tip's probe arms) scaled on the bending stiffness: an inextensible section's
    # E·A/L would make them stiff enough to put a round-off floor under the mesh convergence
    scale = (E * inertia / length**3, E * inertia / length, length)
    lay = Layout([Part(0, [np.zeros(3)], base=True), Part(1, [tip])], [], [beam], (1, 0), scale)
    ops = opensees()
    try:
        f, o, probes = build(ops, lay, elements)
        out = load_path(ops, f, o, probes, np.asarray(load, float), factors, max_step, 1e-6,
                        iterations=30)
    finally:
        ops.wipe()
    if not out["converged"]:
        raise ConvergenceError(f"cantilever solve stopped at load factor {out['reached']:.4g}: "
                               "expected to reach every requested factor")
    return np.hstack([tip + out["node"][:, :3], out["node"][:, 3:]])
