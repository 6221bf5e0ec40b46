"""Linear frame finite-element model of the manipulator in OpenSees (optional ``fea`` extra).

An independent check of the strain-energy model (paper Sections 3.1–3.4) built
the way the paper's ANSYS model is: each limb link is ``elements`` Timoshenko
beam elements (``ElasticTimoshenkoBeam``, shear area k·A) between its two end
joints; each joint is a ``zeroLength`` element oriented on the joint axes, with
a stiff elastic spring on every constrained direction and none on the free
rotations (U: two free axes, R: one); the base side is clamped; the platform is
rigid (``rigidLink('beam')`` from o to A_1..A_4 with ``constraints('Transformation')``,
which eliminates the slave DOFs exactly). The load is applied at o.

The joint springs are ``penalty`` times the link's own stiffness (E·A/l for the
translations, E·I/l for the rotations, l the PRU link length), so the model's
error against a rigid joint is of order 1/penalty; :func:`convergence_study`
measures it. ``ElasticTimoshenkoBeam`` is exact for a uniform beam loaded at its
ends, so the result does not depend on ``elements``.

Wrench (Fx, Fy, Fz, Mx, My, Mz) and deformation (δx, δy, δz, δθ, δφ, δψ) at o,
base axes, SI (N, N·m; m, rad). OpenSees is imported on first use.
"""

from __future__ import annotations

import numpy as np

from .machines.upr_pru.design import Design
from .errors import InputError, SingularPoseError
from .machines.upr_pru.kinematics import Assembly, assemble
from .core.screws import check_wrench

INSTALL_HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"
#: Joint-axis frames (local x, local y') and the constrained local DOFs of each joint
#: of each limb: (base-side joint, platform-side joint). DOFs 1–3 translations, 4–6 rotations.
#: UPR: U at B (axes y, u: free 4, 5), R at A (about u: free 4). PRU: R at B (about y),
#: U at A (axes y, u).
JOINT_AXES = {
    "upr": (("y", "u", (1, 2, 3, 6)), ("u", "y", (1, 2, 3, 5, 6))),
    "pru": (("y", "u", (1, 2, 3, 5, 6)), ("y", "u", (1, 2, 3, 6))),
}
DEFAULT_PENALTY = 1e6


def opensees():
    """The ``openseespy.opensees`` module, imported on first use.

    Raises:
        ImportError: openseespy is not installed or its system libraries
            (BLAS/LAPACK) are missing; the message carries the install hint.
    """
    try:
        import openseespy.opensees as ops
    except Exception as exc:  # ImportError, or RuntimeError/OSError for a missing libblas
        raise ImportError(f"the finite-element check needs openseespy ({exc.__class__.__name__}: "
                          f"{exc}); {INSTALL_HINT}") from exc
    return ops


def new_model(ops) -> None:
    """Wipe OpenSees and start a 3-D, 6-DOF model with the console output silenced."""
    ops.wipe()
    try:
        ops.logFile("/dev/null", "-noEcho")
    except Exception:  # pragma: no cover - older openseespy without logFile
        pass
    ops.model("basic", "-ndm", 3, "-ndf", 6)


def perpendicular(axis) -> np.ndarray:
    """A unit vector perpendicular to ``axis`` (3,), for a beam's local x–z plane."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    trial = np.eye(3)[int(np.argmin(np.abs(axis)))]
    v = trial - axis * (trial @ axis)
    return v / np.linalg.norm(v)


def check_options(elements, penalty) -> tuple[int, float]:
    """Validate the mesh size and the joint penalty factor.

    Raises:
        InputError: ``elements`` is not an integer >= 1 or ``penalty`` not a finite
            number > 0.
    """
    if isinstance(elements, bool) or not isinstance(elements, (int, np.integer)) or elements < 1:
        raise InputError(f"elements = {elements!r}: expected an integer >= 1 per limb link")
    if isinstance(penalty, bool) or not isinstance(penalty, (int, float)) or not (
            np.isfinite(penalty) and penalty > 0):
        raise InputError(f"penalty = {penalty!r}: expected a finite number > 0 "
                         "(joint stiffness / link stiffness)")
    return int(elements), float(penalty)


def _solve_static(ops) -> None:
    ops.system("UmfPack")
    ops.numberer("RCM")
    ops.constraints("Transformation")
    ops.integrator("LoadControl", 1.0)
    ops.algorithm("Linear")
    ops.analysis("Static")
    if ops.analyze(1) != 0:  # pragma: no cover - a linear solve fails only when singular
        raise SingularPoseError("the linear FE model is singular at this pose: expected a "
                                "pose away from the singular curves")


def _pose_deformation(ops, design: Design, asm: Assembly, k: tuple, wrench: np.ndarray,
                      elements: int, penalty: float) -> np.ndarray:
    new_model(ops)
    R, p = asm.R[k], asm.p[k]
    axes = {"y": np.array([0.0, 1.0, 0.0]), "u": R[:, 0]}
    E, G, area = design.E, design.G, design.area
    shear = design.k_shear * area
    k_t = penalty * E * area / design.l
    k_r = penalty * E * design.inertia / design.l
    ops.uniaxialMaterial("Elastic", 1, k_t)
    ops.uniaxialMaterial("Elastic", 2, k_r)
    o = 1
    ops.node(o, *p)
    tag = {"node": 1, "ele": 0, "transf": 0}

    def node(x) -> int:
        tag["node"] += 1
        ops.node(tag["node"], *x)
        return tag["node"]

    def joint(n1: int, n2: int, spec) -> None:
        x_ax, y_ax, dofs = spec
        tag["ele"] += 1
        ops.element("zeroLength", tag["ele"], n1, n2, "-mat", *[1 if d <= 3 else 2 for d in dofs],
                    "-dir", *dofs, "-orient", *axes[x_ax], *axes[y_ax])

    for i in range(4):
        A, B = asm.A[k][i], asm.B[k][i]
        base_joint, top_joint = JOINT_AXES["upr" if i < 2 else "pru"]
        ground = node(B)
        ops.fix(ground, 1, 1, 1, 1, 1, 1)
        tag["transf"] += 1
        ops.geomTransf("Linear", tag["transf"], *perpendicular(A - B))
        chain = [node(B + (A - B) * j / elements) for j in range(elements + 1)]
        for n1, n2 in zip(chain[:-1], chain[1:]):
            tag["ele"] += 1
            ops.element("ElasticTimoshenkoBeam", tag["ele"], n1, n2, E, G, area,
                        design.polar_inertia, design.inertia, design.inertia, shear, shear,
                        tag["transf"])
        top = node(A)
        ops.rigidLink("beam", o, top)                                  # rigid platform
        joint(ground, chain[0], base_joint)
        joint(chain[-1], top, top_joint)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(o, *wrench)
    _solve_static(ops)
    out = np.array(ops.nodeDisp(o), float)
    ops.wipe()
    return out


def deformation(design, *args, **options) -> np.ndarray:
    """Platform deformation by the linear frame FE model, ``(..., 6)`` (m, rad).

    ``deformation(mechanism, q, wrench, ...)``: any described machine (a
    :class:`pmstiff.Mechanism`), by :func:`pmstiff.fea_generic.deformation`.
    ``deformation(design, z, beta, gamma, wrench, elements=8, penalty=1e6)``: the
    2UPR–2PRU of a :class:`~pmstiff.machines.upr_pru.design.Design` (below).
    """
    if not isinstance(design, Design):
        if hasattr(design, "description") and hasattr(design, "model"):
            from .fea_generic import deformation as generic
            return generic(design, *args, **options)
        raise InputError(f"fea.deformation got a {type(design).__name__}: expected a "
                         "pmstiff.Mechanism or a 2UPR–2PRU Design")
    return _design_deformation(design, *args, **options)


def _design_deformation(design: Design, z, beta, gamma, wrench, elements: int = 8,
                        penalty: float = DEFAULT_PENALTY) -> np.ndarray:
    """Platform deformation of the 2UPR–2PRU by the linear frame FE model, ``(..., 6)`` (m, rad).

    Args:
        design: the manipulator.
        z, beta, gamma: poses (m, rad, rad), broadcastable; one FE solve per pose.
        wrench: W_M = (Fx, Fy, Fz, Mx, My, Mz) at o, base axes (N, N·m), ``(..., 6)``.
        elements: Timoshenko beam elements per limb link.
        penalty: joint spring stiffness over the link stiffness (dimensionless).

    Returns:
        (δx, δy, δz, δθ, δφ, δψ): displacement and small rotation about x, y, z of
        the node at o, base axes.

    Raises:
        ImportError: openseespy is missing (with the install hint).
        UnreachablePoseError: a pose is out of reach. SingularPoseError: the FE model
            cannot be solved. InputError: malformed pose, wrench or options.
    """
    elements, penalty = check_options(elements, penalty)
    w = check_wrench(wrench)
    asm = assemble(design, z, beta, gamma)
    ops = opensees()
    shape = np.broadcast_shapes(asm.shape, w.shape[:-1])
    asm = _broadcast_assembly(asm, shape)
    w = np.broadcast_to(w, shape + (6,))
    out = np.empty(shape + (6,))
    for k in np.ndindex(*shape):
        out[k] = _pose_deformation(ops, design, asm, k, w[k], elements, penalty)
    return out


def _broadcast_assembly(asm: Assembly, shape: tuple) -> Assembly:
    if asm.shape == shape:
        return asm
    fields = {}
    for name in ("z", "beta", "gamma", "R", "p", "A", "B", "q", "joints", "link_length",
                 "reachable", "margin"):
        v = getattr(asm, name)
        fields[name] = np.broadcast_to(v, shape + v.shape[asm.z.ndim:])
    return Assembly(**fields)


def relative_errors(D, D_ref, length: float | None = None) -> tuple[float, float]:
    """(translation, rotation) relative errors ‖D − D_ref‖/‖D_ref‖ of two (6,) deformations.

    The parts are measured separately (m and rad do not mix); a zero reference part
    gives the absolute error of that part. With ``length`` (m) the translation error is
    taken relative to max(‖δt_ref‖, length·‖δθ_ref‖), so that a load whose translation at
    o happens to nearly cancel is not divided by almost nothing.
    """
    D, D_ref = np.asarray(D, float), np.asarray(D_ref, float)
    out = []
    for sl in (slice(0, 3), slice(3, 6)):
        ref = np.linalg.norm(D_ref[..., sl], axis=-1)
        if length is not None and sl.start == 0:
            ref = np.maximum(ref, length * np.linalg.norm(D_ref[..., 3:], axis=-1))
        err = np.linalg.norm(D[..., sl] - D_ref[..., sl], axis=-1)
        out.append(float(np.max(np.where(ref > 0, err / np.where(ref > 0, ref, 1.0), err))))
    return out[0], out[1]


def convergence_study(design: Design, z: float, beta: float, gamma: float, wrench,
                      elements=(1, 2, 4, 8, 16), penalties=(1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8),
                      fixed_elements: int = 8,
                      fixed_penalty: float = DEFAULT_PENALTY) -> dict:
    """FE against the analytic model as the mesh is refined and the joint penalty raised.

    Args:
        design, z, beta, gamma, wrench: one pose and load (SI).
        elements: mesh sizes to try (with ``fixed_penalty``).
        penalties: joint penalty factors to try (with ``fixed_elements``).

    Returns:
        ``{"analytic": (6,), "mesh": [{"elements", "deformation", "err_translation",
        "err_rotation"}...], "penalty": [{"penalty", ...}...]}``; errors are relative
        (see :func:`relative_errors`).

    Raises:
        ImportError, UnreachablePoseError, InputError: see :func:`deformation`.
    """
    from .machines.upr_pru.stiffness import deformation as analytic
    ref = analytic(design, z, beta, gamma, wrench)
    out = {"analytic": ref, "mesh": [], "penalty": []}
    for n in elements:
        D = deformation(design, z, beta, gamma, wrench, elements=n, penalty=fixed_penalty)
        et, er = relative_errors(D, ref)
        out["mesh"].append({"elements": int(n), "deformation": D, "err_translation": et,
                            "err_rotation": er})
    for pen in penalties:
        D = deformation(design, z, beta, gamma, wrench, elements=fixed_elements, penalty=pen)
        et, er = relative_errors(D, ref)
        out["penalty"].append({"penalty": float(pen), "deformation": D, "err_translation": et,
                               "err_rotation": er})
    return out


def cantilever_tip(E: float, G: float, area: float, inertia: float, polar: float,
                   shear_area: float, length: float, load, elements: int = 8) -> np.ndarray:
    """Tip displacement and rotation of a linear Timoshenko cantilever along x, ``(6,)``.

    Clamped at the origin, ``elements`` ``ElasticTimoshenkoBeam`` elements, ``load``
    (6,) at the tip in global axes (N, N·m). SI in and out.

    Raises:
        ImportError: openseespy is missing.
    """
    ops = opensees()
    new_model(ops)
    for j in range(elements + 1):
        ops.node(j + 1, length * j / elements, 0.0, 0.0)
    ops.fix(1, 1, 1, 1, 1, 1, 1)
    ops.geomTransf("Linear", 1, 0.0, 0.0, 1.0)
    for j in range(elements):
        ops.element("ElasticTimoshenkoBeam", j + 1, j + 1, j + 2, E, G, area, polar, inertia,
                    inertia, shear_area, shear_area, 1)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(elements + 1, *np.asarray(load, float))
    _solve_static(ops)
    out = np.array(ops.nodeDisp(elements + 1), float)
    ops.wipe()
    return out
