"""Natural frequencies of the linear OpenSees frame model of any described machine (``fea`` extra).

The frame model is :mod:`pmstiff.fea.linear`'s (Timoshenko members, rigid parts by
``rigidLink``, joints as oriented ``zeroLength`` releases, actuators locked) with the masses of
docs/format.md 3.7 added:

- each member's own mass as the beam's *consistent* mass (``-mass ρA -cMass``) over its
  ``elements`` elements, so that the members' own bending modes appear;
- each link's ``<inertial>`` and the payload on the rigid part that carries them, at their centre of
  mass: the mass on a node there and the rotational inertia as six point masses on the principal
  axes (masses μ_k = (I_j + I_l − I_k)/(4a²) at ±a along axis k, a² = (I_1 + I_2 + I_3)/m, the
  rest of m at the COM), all on rigid links to the part. OpenSees' nodal mass is diagonal in
  base axes; the point masses carry any inertia tensor exactly.

OpenSees assembles K and M (``integrator('GimmeMCK', ...)``, ``printA``); the generalised eigenproblem
is solved on them as μ = 1/ω² against the Cholesky factor of K, so that ``count`` is bounded by the
mass-carrying degrees of freedom (the rank of M) and no eigenvalue comes from a singular mass (``eigen`` with
``-fullGenLapack`` gave 2e153 Hz there, and "See log file" past the model's size). The joints'
``soft`` springs (idle motions: a rod spinning between two spherical joints) give spurious low
modes where the idle motion carries inertia, so compare machines without idle motions.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..core.modes.mode_record import Modes
from ..errors import ConvergenceError, InputError
from .layout import layout
from .linear import DEFAULT_ELEMENTS, DEFAULT_PENALTY, DEFAULT_SOFT, build, check_options, refuse_singular, spec_of
from .masses import piece_parts
from .opensees import opensees

MASS_RTOL = 1e-10         # eigenvalues of the assembled mass below this × the largest: massless directions
MU_RTOL = 1e-12           # μ = 1/ω² below this × the largest: not resolved above rounding (ω above 1e6 × the lowest)


class _MassProxy:
    """``openseespy.opensees`` with ρA and a consistent mass on every member's Timoshenko elements.

    :class:`pmstiff.fea.linear.FrameModel` declares one ``geomTransf`` per member (in the order of
    the layout's beams) and then its elements, so the transformation count names the member.
    """

    def __init__(self, ops, densities):
        self._ops, self._densities, self._beam = ops, densities, -1

    def __getattr__(self, name):
        return getattr(self._ops, name)

    def geomTransf(self, *args):
        self._beam += 1
        return self._ops.geomTransf(*args)

    def element(self, kind, *args):
        rho = self._densities[self._beam] if kind == "ElasticTimoshenkoBeam" else None
        if rho:
            area = args[5]                             # tag, i, j, E, G, A, ...
            return self._ops.element(kind, *args, "-mass", rho * area, "-cMass")
        return self._ops.element(kind, *args)


def _add_masses(fm, lay, pieces) -> None:
    ops = fm.ops

    def point(master: int, x, mass: float) -> None:
        n = fm.new_node(x)
        ops.rigidLink("beam", master, n)
        ops.mass(n, mass, mass, mass, 0.0, 0.0, 0.0)

    for k, mass, com, I in pieces:
        if lay.parts[k].base or mass <= 0:
            continue
        master = fm.nodes[(k, 0)]
        w, U = np.linalg.eigh((I + I.T) / 2)
        a2 = w.sum() / mass
        rest = mass
        if a2 > 0:
            a = np.sqrt(a2)
            for axis in range(3):
                mu = (w.sum() - 2 * w[axis]) / (4 * a2)
                if mu > 0:
                    for side in (1.0, -1.0):
                        point(master, com + side * a * U[:, axis], mu)
                    rest -= 2 * mu
        point(master, com, rest)


def modes(mechanism, q, count: int = 6, elements: int = DEFAULT_ELEMENTS,
          penalty: float = DEFAULT_PENALTY, soft: float = DEFAULT_SOFT) -> Modes:
    """The ``count`` lowest undamped natural modes of the FE model at ``q`` ``(nq,)``, actuators locked.

    OpenSees assembles the stiffness and mass matrices (``integrator GimmeMCK``); the eigenproblem is
    solved on them as μ = 1/ω² (module docstring), so only the mass-carrying degrees of freedom give
    modes: no spurious eigenvalue from LAPACK's QZ on a singular mass.

    Args:
        mechanism: a :class:`pmstiff.Mechanism` with elastic data and masses (docs/format.md 3.7).
        q: an assembled configuration.
        count: how many modes, at most the model's mass-carrying degrees of freedom.
        elements: Timoshenko elements per member (consistent mass: more elements resolve more of
            the members' own modes); penalty, soft: the joint springs of :mod:`pmstiff.fea.linear`.

    Returns:
        :class:`pmstiff.core.modes.natural.Modes` with ``frequencies`` (Hz, ascending), ``shapes`` (the platform's
        twist at o of each mass-normalised mode, base axes, linear first), ``platform_share`` (the
        platform part's bodies' share of the kinetic energy) and ``elements``; no ``dq``, ``columns``,
        ``modal_masses``, ``member`` names or ``error``.

    Raises:
        ImportError: openseespy missing (with the install hint). DesignError: the description
        cannot be modelled. InputError: bad q, count or options, no mass, or ``count`` above the
        model's mass-carrying degrees of freedom (the message gives their number).
        SingularPoseError: the locked mechanism keeps a mobility. ConvergenceError: the assembled
        stiffness is not positive definite.
    """
    from ..core.loads.inertia import spatial_inertia  # deferred: pinocchio
    elements, penalty, soft = check_options(elements, penalty, soft)
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InputError(f"count = {count!r}: expected a positive whole number of modes")
    count = int(count)
    q = mechanism.check_q(q)
    refuse_singular(mechanism, q, None)
    spec = spec_of(mechanism)
    lay = layout(spec, q)
    pieces = piece_parts(mechanism, lay, q)
    densities = [m.material.density for m in mechanism.members]
    if not pieces and not any(densities):
        raise InputError(f"{mechanism.name}: no mass (URDF <inertial>, material density or payload); "
                         "expected masses for the modes (docs/format.md 3.7)")
    ops = opensees()
    try:
        _, fm = build(_MassProxy(ops, densities), lay, elements, penalty, soft, model=True)
        _add_masses(fm, lay, pieces)
        K, M = _matrices(ops)
        part = lay.platform[0]
        master = fm.nodes[(part, 0)]
        dofs = np.array(ops.nodeDOFs(master), int)
    finally:
        ops.wipe()
    w2, Phi = _eigen(K, M, count, mechanism.name)
    u = np.zeros((6, count))
    ok = dofs >= 0
    u[ok] = Phi[dofs[ok]]
    p_m = np.asarray(lay.parts[part].points[0], float)
    o = np.asarray(lay.parts[part].points[lay.platform[1]], float)
    shapes = np.vstack([u[:3] + np.cross(u[3:], (o - p_m)[:, None], axis=0), u[3:]]).T
    M_part = np.zeros((6, 6))
    for k, mass, com, I in pieces:
        if k == part:
            M_part += spatial_inertia(mass, np.asarray(com, float) - p_m, I)
    share = np.einsum("ik,ij,jk->k", u, M_part, u)
    L = mechanism.length_scale
    key = shapes * np.where(np.arange(6) < 3, 1 / L, 1.0)
    sign = np.sign(key[np.arange(count), np.argmax(np.abs(key), 1)])
    sign[sign == 0] = 1.0
    return Modes(np.sqrt(w2) / (2 * np.pi), shapes * sign[:, None], None, None, (), share, (None,) * count,
                 None, elements, None)


def _matrices(ops) -> tuple[np.ndarray, np.ndarray]:
    """The assembled (K, M) of the model in OpenSees (equation numbering, ``nodeDOFs``)."""
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.algorithm("Linear")
    ops.analysis("Transient")
    out = []
    for factors in ((0.0, 0.0, 1.0), (1.0, 0.0, 0.0)):
        ops.integrator("GimmeMCK", *factors)
        ops.analyze(1, 0.0)                 # forms the system (the solve itself is not used: M is singular)
        n = int(ops.systemSize())
        out.append(np.array(ops.printA("-ret"), float).reshape(n, n))
    K, M = out
    return (K + K.T) / 2, (M + M.T) / 2


def _eigen(K: np.ndarray, M: np.ndarray, count: int, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(ω² ``(count,)``, mass-normalised vectors ``(n, count)``) of (K, M).

    Solved as μ = 1/ω², the eigenvalues of L⁻¹·M·L⁻ᵀ with K = L·Lᵀ (K is positive definite: the joints'
    penalty and soft springs hold every degree of freedom), so that massless directions give μ = 0
    rather than a singular mass, and the lowest frequencies are the largest μ, computed to full
    accuracy even with the joints' penalty in K (a static condensation of the massless degrees of
    freedom loses them to cancellation). The modes with mass: the rank of M, and μ above rounding.
    """
    lam = np.linalg.eigvalsh(M)
    rank = int((lam > MASS_RTOL * max(lam[-1], 1e-300)).sum())
    try:
        L = np.linalg.cholesky(K)
    except np.linalg.LinAlgError:
        raise ConvergenceError(f"{name}: the FE stiffness is not positive definite; expected a machine without "
                               "a mobility") from None
    B = scipy.linalg.solve_triangular(L, scipy.linalg.solve_triangular(L, M, lower=True).T, lower=True)
    mu, W = np.linalg.eigh((B + B.T) / 2)
    massive = min(rank, int((mu > MU_RTOL * mu[-1]).sum()))
    if count > massive:
        raise InputError(f"count = {count}: the FE model of {name} has {massive} modes with mass (its mass matrix "
                         f"has rank {rank}, {len(mu)} degrees of freedom); expected count <= {massive}")
    order = np.argsort(mu)[::-1][:count]
    Phi = scipy.linalg.solve_triangular(L.T, W[:, order], lower=False)
    Phi /= np.sqrt(np.einsum("ik,ij,jk->k", Phi, M, Phi))
    return 1.0 / mu[order], Phi
