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

``eigen('-fullGenLapack', n)`` then gives ω². Massless directions give infinite eigenvalues; the
joints' ``soft`` springs (idle motions: a rod spinning between two spherical joints) give
spurious low ones where the idle motion carries inertia, so compare machines without idle motions.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConvergenceError, InputError
from .layout import layout
from .linear import DEFAULT_ELEMENTS, DEFAULT_PENALTY, DEFAULT_SOFT, build, check_options, refuse_singular, spec_of
from .masses import piece_parts
from .tools import opensees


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
          penalty: float = DEFAULT_PENALTY, soft: float = DEFAULT_SOFT) -> np.ndarray:
    """The ``count`` lowest natural frequencies (Hz, ascending) of the FE model at ``q`` ``(nq,)``.

    Args:
        mechanism: a :class:`pmstiff.Mechanism` with elastic data and masses (docs/format.md 3.7).
        q: an assembled configuration.
        count: how many frequencies.
        elements: Timoshenko elements per member (consistent mass: more elements resolve more of
            the members' own modes); penalty, soft: the joint springs of :mod:`pmstiff.fea.linear`.

    Raises:
        ImportError: openseespy missing (with the install hint). DesignError: the description
        cannot be modelled. InputError: bad q, count or options, or no mass.
        SingularPoseError: the locked mechanism keeps a mobility.
    """
    elements, penalty, soft = check_options(elements, penalty, soft)
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InputError(f"count = {count!r}: expected a positive whole number of modes")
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
        ops.constraints("Transformation")
        ops.numberer("RCM")
        ops.system("FullGeneral")
        # Massless directions come out of LAPACK's QZ as huge eigenvalues of either sign, and
        # OpenSees sorts them in with the others: ask for more and keep the positive finite ones.
        n = int(count) + 24
        while True:
            w2 = np.array(ops.eigen("-fullGenLapack", n), float)
            good = np.sort(w2[np.isfinite(w2) & (w2 > 0)])
            if len(good) >= count or n > 4 * (count + 24) * 8:
                break
            n *= 2
    finally:
        ops.wipe()
    if len(good) < count:
        raise ConvergenceError(f"{mechanism.name}: the FE eigen solve gave {len(good)} positive eigenvalues; "
                               f"expected {count}")
    return np.sqrt(good[:count]) / (2 * np.pi)
