"""Linear OpenSees frame model of any described machine (optional ``fea`` extra).

An independent check of the generic energy method, built from the description alone
(the parts, joints and beams of :func:`pmstiff.fea.layout.layout`):

- each member is ``elements`` ``ElasticTimoshenkoBeam`` elements (shear areas A_y, A_z;
  the local y axis along the section's y axis), at least one per segment of a stepped
  member; the element is exact for a uniform beam loaded at its ends;
- each rigid part is one master node and ``rigidLink('beam')`` slaves at its other points,
  eliminated exactly by ``constraints('Transformation')``; base parts are clamped;
- each joint is a ``zeroLength`` element oriented (``-orient``) on axes that carry its free
  motions, with ``penalty`` × the machine's stiffest member stiffness (E·A/L, E·I/L) on the
  constrained directions and ``soft`` × that on the free ones (``soft`` only removes the idle
  motions, e.g. a rod spinning between two spherical joints); a 3d closure is a spherical
  joint; locked actuators and 6d closures weld their parts;
- a compliant actuator is its joint with a spring of its stiffness on the free direction; a
  joint's bearing stiffness is a second ``zeroLength`` in series (its own frame, the joint's
  child frame at q), with the penalty on rigid (inf) axes; a coupled 6×6 goes on its
  principal axes at the centre where it decouples (bearings off the joint origin).

The penalty's error is first order: about c/penalty, with c measured by
:func:`penalty_study`. Wrench (N, N·m) and deformation (m, rad) at the platform origin,
base axes, linear part first. OpenSees is imported on first use.
"""

from __future__ import annotations

import numpy as np

from ..core.spatial.screws import check_gravity, check_wrench
from ..errors import DesignError, InputError, SingularPoseError
from .layout import layout
from .masses import add_weights, piece_parts
from .opensees import check_options as check
from .opensees import new_model, opensees, relative_errors
from .spec import FrameSpec, Layout, MemberSpec, Segment

DEFAULT_PENALTY = 1e6
DEFAULT_SOFT = 1e-8
DEFAULT_ELEMENTS = 4


def check_options(elements, penalty, soft) -> tuple[int, float, float]:
    """Validate the mesh size, the joint penalty and the soft factor.

    Raises:
        InputError: ``elements`` not an integer >= 1, ``penalty`` or ``soft`` not finite > 0.
    """
    elements, penalty = check(elements, penalty)
    if isinstance(soft, bool) or not isinstance(soft, (int, float)) or not (
            np.isfinite(soft) and 0 < soft < 1):
        raise InputError(f"soft = {soft!r}: expected a number in (0, 1) "
                         "(free-joint stiffness / member stiffness)")
    return elements, penalty, float(soft)


class FrameModel:
    """Tag bookkeeping of one linear OpenSees model."""

    def __init__(self, ops, lay: Layout, penalty: float, soft: float):
        self.ops, self.lay = ops, lay
        kt, kr, _ = lay.stiffness_scale
        self.stiff = (penalty * kt, penalty * kr)
        self.soft = (soft * kt, soft * kr)
        self.nodes: dict[tuple, int] = {}
        self.n = self.ele = self.mat = self.transf = 0
        self.beam_elements: list[tuple] = []     # (member name, element tag, A, local axes (3, 3) columns x y z)

    def new_node(self, x) -> int:
        self.n += 1
        self.ops.node(self.n, *np.asarray(x, float))
        return self.n

    def material(self, k: float) -> int:
        self.mat += 1
        self.ops.uniaxialMaterial("Elastic", self.mat, float(k))
        return self.mat

    def parts(self) -> None:
        for part in self.lay.parts:
            for k, x in enumerate(part.points):
                self.nodes[(part.index, k)] = self.new_node(x)
                if part.base:
                    self.ops.fix(self.n, 1, 1, 1, 1, 1, 1)
                elif k:
                    self.ops.rigidLink("beam", self.nodes[(part.index, 0)], self.n)

    def spring(self, n1: int, n2: int, axes: np.ndarray, values: dict) -> None:
        """A zeroLength element with uniaxial springs {local dof: stiffness}."""
        dofs = sorted(values)
        mats = [self.material(values[d]) for d in dofs]
        self.ele += 1
        self.ops.element("zeroLength", self.ele, n1, n2, "-mat", *mats, "-dir", *dofs,
                         "-orient", *axes[:, 0], *axes[:, 1])

    def stiff_value(self, dof: int, k: float) -> float:
        return self.stiff[dof > 3] if not np.isfinite(k) else k

    def release(self, r) -> None:
        n1, n2 = self.nodes[r.parent], self.nodes[r.child]
        if r.bearing is not None:
            mid = self.new_node(r.position)
            self.bearing(mid, n2, r)
            n2 = mid
        values = {d: (r.spring.get(d, self.soft[d > 3]) if d in r.free else self.stiff[d > 3])
                  for d in range(1, 7)}
        self.spring(n1, n2, r.axes, values)

    def bearing(self, n1: int, n2: int, r, link=None) -> None:
        """The joint's 6×6 bearing stiffness (joint frame) between ``n1`` (a free node) and
        ``n2`` (on the child part): diagonal; or two decoupled 3×3 blocks, each turned to its
        principal axes; or coupled the way bearings off the joint origin couple it,
        K = Xᵀ·K_c·X with K_c decoupled at a centre c (X moves a twist from the origin to c):
        then the decoupled springs sit at c, on arms rigidly attached to both sides
        (``link(master, slave)``, default ``rigidLink('beam')``).

        Raises:
            DesignError: any other coupling, or inf off the diagonal.
        """
        K = r.bearing
        d = np.diag(K)
        off = np.where(np.eye(6) > 0, 0.0, K)
        fin = np.where(np.isfinite(d), np.abs(d), 0.0)
        if np.all(np.isfinite(off)) and np.all(np.abs(off) <= 1e-12 * max(fin.max(), 1e-300)):
            self.spring(n1, n2, r.bearing_axes, {k + 1: self.stiff_value(k + 1, d[k])
                                                 for k in range(6)})
            return
        coupled = DesignError(f"joint {r.name!r}: its bearing stiffness couples translations and "
                              "rotations other than by an offset centre (or has inf off the "
                              "diagonal); the FE model takes K = Xᵀ·K_c·X with K_c decoupled")
        if not np.all(np.isfinite(K)):
            raise coupled
        A, B, D = K[:3, :3], K[:3, 3:], K[3:, 3:]
        axes = r.bearing_axes
        if np.abs(B).max() > 1e-12 * np.abs(K).max():
            S = -np.linalg.solve(A, B)                     # B = −A·[c]×  (c in the joint frame)
            if np.abs(S + S.T).max() > 1e-9 * np.abs(S).max():
                raise coupled
            c = np.array([S[2, 1], S[0, 2], S[1, 0]])
            D = D + S @ A @ S                              # D = D_c − [c]×·A·[c]×
            link = link or (lambda m, n: self.ops.rigidLink("beam", m, n))
            x = r.position + axes @ c
            n1c, n2c = self.new_node(x), self.new_node(x)
            link(n1, n1c)
            link(self.nodes[(r.child[0], 0)], n2c)
            n1, n2 = n1c, n2c
        for block, first in ((A, 1), (D, 4)):
            w, U = np.linalg.eigh(block)
            if np.linalg.det(U) < 0:
                U[:, 2] *= -1
            self.spring(n1, n2, axes @ U, {first + k: w[k] for k in range(3)})

    def beam(self, b) -> None:
        start, end = self.nodes[b.start], self.nodes[b.end]
        x0 = self.lay.parts[b.start[0]].points[b.start[1]]
        x1 = self.lay.parts[b.end[0]].points[b.end[1]]
        L = float(np.linalg.norm(x1 - x0))
        axis = (x1 - x0) / L
        self.transf += 1
        vecxz = np.cross(axis, b.y_axis)
        self.ops.geomTransf("Linear", self.transf, *vecxz)   # local x–z plane
        z = vecxz - (vecxz @ axis) * axis
        z /= np.linalg.norm(z)
        local = np.column_stack([axis, np.cross(z, axis), z])
        total = sum(length for length, _ in b.segments)
        count = [max(1, round(self.elements * length / total)) for length, _ in b.segments]
        prev, s0 = start, 0.0
        for i, ((length, sec), n) in enumerate(zip(b.segments, count)):
            for k in range(1, n + 1):
                s = s0 + length * k / n
                last = k == n and i == len(b.segments) - 1
                node = end if last else self.new_node(x0 + axis * s * L / total)
                self.ele += 1
                self.ops.element("ElasticTimoshenkoBeam", self.ele, prev, node, sec.E, sec.G, sec.A,
                                 sec.J, sec.Iy, sec.Iz, sec.Ay, sec.Az, self.transf)
                self.beam_elements.append((b.name, self.ele, sec.A, local))
                prev = node
            s0 += length


def build(ops, lay: Layout, elements: int, penalty: float, soft: float, model: bool = False):
    """The linear model of ``lay`` in a fresh OpenSees domain; returns the platform node (and,
    with ``model``, the :class:`FrameModel`)."""
    new_model(ops)
    m = FrameModel(ops, lay, penalty, soft)
    m.elements = elements
    m.parts()
    for r in lay.releases:
        m.release(r)
    for b in lay.beams:
        m.beam(b)
    return (m.nodes[lay.platform], m) if model else m.nodes[lay.platform]


def solve(ops, node: int, wrench: np.ndarray, more=None) -> np.ndarray:
    """Apply ``wrench`` (6,) at ``node`` (and the loads ``more()`` adds to the pattern), solve the
    linear static problem, return its (6,) displacement and rotation.

    Raises:
        SingularPoseError: the assembled stiffness matrix is singular.
    """
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(node, *wrench)
    if more is not None:
        more()
    ops.system("UmfPack")
    ops.numberer("RCM")
    ops.constraints("Transformation")
    ops.integrator("LoadControl", 1.0)
    ops.algorithm("Linear")
    ops.analysis("Static")
    if ops.analyze(1) != 0:
        raise SingularPoseError("the linear FE model is singular at this configuration: "
                                "expected the locked machine to hold the platform")
    out = np.array(ops.nodeDisp(node), float)
    if not np.all(np.isfinite(out)):
        raise SingularPoseError("the linear FE solve gave a non-finite platform deformation: "
                                "expected the locked machine to hold the platform")
    return out


def deformation_spec(spec: FrameSpec, q, wrench, elements: int = DEFAULT_ELEMENTS,
                     penalty: float = DEFAULT_PENALTY, soft: float = DEFAULT_SOFT) -> np.ndarray:
    """Platform deformation (6,) (m, rad) of the FE model of ``spec`` at configuration q.

    Args:
        spec: the machine (:class:`pmstiff.fea.layout.FrameSpec`).
        q: an assembled configuration (nq,).
        wrench: (6,) at the platform origin, base axes (N, N·m).
        elements: Timoshenko elements per member; penalty, soft: joint spring factors.

    Raises:
        ImportError: openseespy missing. DesignError: see :func:`pmstiff.fea.layout.layout`.
        SingularPoseError: the model cannot be solved. InputError: bad wrench or options.
    """
    elements, penalty, soft = check_options(elements, penalty, soft)
    w = check_wrench(wrench)
    if w.shape != (6,):
        raise InputError(f"wrench of shape {w.shape}: expected one (6,) load")
    lay = layout(spec, q)
    ops = opensees()
    try:
        return solve(ops, build(ops, lay, elements, penalty, soft), w)
    finally:
        ops.wipe()


def compliance_spec(spec: FrameSpec, q, elements: int = DEFAULT_ELEMENTS,
                    penalty: float = DEFAULT_PENALTY, soft: float = DEFAULT_SOFT) -> np.ndarray:
    """Compliance C_M (6, 6) of the FE model at q: column k is the deformation under the
    unit wrench e_k (m/N, rad/(N·m) …), one model build and six solves."""
    elements, penalty, soft = check_options(elements, penalty, soft)
    lay = layout(spec, q)
    ops = opensees()
    C = np.zeros((6, 6))
    try:
        for k in range(6):
            C[:, k] = solve(ops, build(ops, lay, elements, penalty, soft), np.eye(6)[k])
    finally:
        ops.wipe()
    return C


def penalty_study(spec: FrameSpec, q, wrench, reference, penalties=(1e2, 1e3, 1e4, 1e5, 1e6),
                  elements: int = DEFAULT_ELEMENTS, length: float | None = None) -> dict:
    """The joint penalty's error: FE at each penalty against ``reference`` (6,) (m, rad).

    Returns:
        ``{"rows": [{"penalty", "deformation", "error"}...], "coefficient": c}`` with the
        larger of the translation and rotation relative errors
        (:func:`pmstiff.fea.relative_errors`) and c the median of error × penalty over the
        penalties ≤ 1e5 (above that, round-off takes over): error ≈ c/penalty.

    Raises:
        see :func:`deformation_spec`.
    """
    rows = []
    for pen in penalties:
        D = deformation_spec(spec, q, wrench, elements=elements, penalty=pen)
        rows.append({"penalty": float(pen), "deformation": D,
                     "error": max(relative_errors(D, reference, length=length))})
    low = [r["error"] * r["penalty"] for r in rows if r["penalty"] <= 1e5] or [
        rows[0]["error"] * rows[0]["penalty"]]
    return {"rows": rows, "coefficient": float(np.median(low))}


def spec_of(mechanism) -> FrameSpec:
    """The :class:`~pmstiff.fea.layout.FrameSpec` of a :class:`pmstiff.Mechanism`: its Pinocchio
    model and what its description says (closures, actuators, members with their sections and
    materials, joint and actuator compliances, platform frame).

    Raises:
        DesignError: the description has no platform frame or no elastic data.
    """
    if not mechanism.platform_frame:
        raise DesignError(f"{mechanism.name}: no `platform` frame; expected one for the FE model")
    if not mechanism.has_elastic:
        raise DesignError(f"{mechanism.name}: no elastic data (members, joint or actuator "
                          "compliances); the FE model needs them (docs/format.md section 3)")
    members = []
    for m in mechanism.members:
        mat = m.material
        segs = []
        for length, sec in m.segments:
            ky, kz = sec.shear_coefficients(mat.nu)
            segs.append(Segment(None if length is None else float(length), mat.E, mat.G, sec.A,
                                sec.Iy, sec.Iz, sec.J, ky * sec.A, kz * sec.A))
        members.append(MemberSpec(m.name, m.from_frame, m.to_frame, tuple(segs),
                                  section_y=None if m.section_y is None else tuple(m.section_y)))
    return FrameSpec(mechanism.model, mechanism.platform_frame,
                     tuple((c.frame1, c.frame2, c.kind) for c in mechanism.closures),
                     tuple(mechanism.actuators), tuple(members),
                     dict(mechanism.actuator_stiffness), dict(mechanism.joint_stiffness),
                     name=mechanism.name)


def deformation(mechanism, q, wrench, elements: int = DEFAULT_ELEMENTS,
                penalty: float = DEFAULT_PENALTY, soft: float = DEFAULT_SOFT, gravity=None) -> np.ndarray:
    """Platform deformation of the FE model of a :class:`pmstiff.Mechanism`, ``(..., 6)`` (m, rad).

    Args:
        mechanism: the machine (its description and Pinocchio model).
        q: assembled configurations ``(nq,)`` or ``(N, nq)``; one FE build and solve each.
        wrench: ``(6,)`` or ``(N, 6)`` at the platform origin, base axes (N, N·m).
        elements: Timoshenko elements per member (at least one per segment).
        penalty, soft: joint springs on the constrained / free directions, over the stiffest
            member's stiffness (dimensionless).
        gravity: ``None`` (no weight) or ``(3,)`` m/s², base axes: the machine's own weight too
            (docs/format.md 3.7; :mod:`pmstiff.fea.masses`), as ``Mechanism.deformation(...,
            gravity=...)`` takes it.

    Returns:
        (δx, δy, δz, δθx, δθy, δθz) of the platform origin, base axes.

    Raises:
        ImportError: openseespy is missing (with the install hint). DesignError: the
        description cannot be modelled (see :func:`pmstiff.fea.layout.layout`).
        SingularPoseError: a singular pose (the mechanism with its actuators locked still moves),
            or an FE model that cannot be solved. InputError: bad q, wrench or options.
    """
    spec = spec_of(mechanism)
    qs = np.asarray(q, float)
    if qs.ndim not in (1, 2) or qs.shape[-1] != spec.model.nq or not np.all(np.isfinite(qs)):
        raise InputError(f"q of shape {qs.shape}: expected ({spec.model.nq},) or "
                         f"(N, {spec.model.nq}) finite configurations")
    w = check_wrench(wrench)
    shape = np.broadcast_shapes(qs.shape[:-1], w.shape[:-1])
    qb = np.broadcast_to(qs, shape + (spec.model.nq,))
    wb = np.broadcast_to(w, shape + (6,))
    out = np.empty(shape + (6,))
    g = None
    if gravity is not None:
        g = check_gravity(gravity)
    for k in np.ndindex(*shape):
        refuse_singular(mechanism, qb[k], k if shape else None)
        if g is None:
            out[k] = deformation_spec(spec, qb[k], wb[k], elements, penalty, soft)
        else:
            out[k] = _weighted(mechanism, spec, qb[k], wb[k], g, elements, penalty, soft)
    return out


def _weighted(mechanism, spec, q, w, g, elements, penalty, soft) -> np.ndarray:
    """:func:`deformation_spec` with the weight of the bodies and members under ``g`` (m/s²)."""
    elements, penalty, soft = check_options(elements, penalty, soft)
    lay = layout(spec, q)
    pieces = piece_parts(mechanism, lay, q)
    densities = {m.name: m.material.density for m in mechanism.members}
    ops = opensees()
    try:
        node, fm = build(ops, lay, elements, penalty, soft, model=True)
        return solve(ops, node, w, lambda: add_weights(fm, pieces, densities, g))
    finally:
        ops.wipe()


def refuse_singular(mechanism, q, index) -> None:
    """SingularPoseError where the mechanism with its actuators locked still moves: its FE model
    would stand only on the joint penalty springs and return their deflection, not the machine's."""
    if mechanism.mobility(q).locked > 0:
        where = "this configuration"
        if index is not None:
            where = f"configuration {index[0] if len(index) == 1 else index} of the batch"
        raise SingularPoseError(f"{mechanism.name}: {where}: the locked mechanism keeps a mobility (a singular "
                                "pose); its FE model would measure only the joint penalty springs")
