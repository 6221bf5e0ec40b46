"""Where the masses of docs/format.md 3.7 sit on the FE frame model, and their weight.

:func:`piece_parts` puts each URDF link's inertia and the payload on the rigid part that carries
its frame (``Layout.frame_parts``, the layout's own rules); :mod:`pmstiff.fea.modes` hangs them as
point masses, :func:`add_weights` loads the linear model (:mod:`pmstiff.fea.linear`) with their
weight and the members' own weight:

- a body's weight m·g at its centre of mass, on its rigid part: the force and its moment about the
  part's master node (the part is rigid, so that is the same load);
- a member's weight per length ρ·A·g (each segment its own A) as a uniform element load on each of
  its Timoshenko elements, ``eleLoad -ele t -type -beamUniform wy wz wx`` in the element's local
  axes (x along the element, y and z of its ``geomTransf``).
"""

from __future__ import annotations

import numpy as np


def piece_parts(mech, lay, q) -> list:
    """``[(part index, mass, COM (3,), inertia about the COM (3, 3))]`` base axes, SI.

    Each URDF link's inertia and the payload go to the part that carries their frame
    (``frame_parts`` of :class:`pmstiff.fea.spec.Layout`: the layout's own rules).
    """
    import pinocchio as pin  # deferred: pinocchio

    from ..core.loads.inertia import link_inertias, payload_inertia  # deferred: pinocchio
    model = mech.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    pieces = [(fid, I) for fid, _, I in link_inertias(model)]
    p = mech.description.payload
    if p is not None:
        pieces.append((mech.frame_id(p.frame or mech.platform_frame), payload_inertia(p)))
    out = []
    for fid, I in pieces:
        k = lay.frame_parts.get(fid)
        if k is None:
            continue
        M = data.oMf[fid]
        R = M.rotation
        out.append((k, float(I.mass), M.act(I.lever), R @ I.inertia @ R.T))
    return out


def add_weights(fm, pieces, densities: dict, gravity) -> None:
    """Load the model of ``fm`` (a :class:`pmstiff.fea.linear.FrameModel` after its build, inside a
    load pattern) with the weight under ``gravity`` (3,) m/s², base axes: the ``pieces`` of
    :func:`piece_parts` and each member of ``densities`` ``{name: kg/m³ or None}``."""
    ops, lay = fm.ops, fm.lay
    g = np.asarray(gravity, float)
    for k, mass, com, _ in pieces:
        if lay.parts[k].base or mass <= 0:
            continue
        force = mass * g
        arm = np.asarray(com, float) - np.asarray(lay.parts[k].points[0], float)
        ops.load(fm.nodes[(k, 0)], *force, *np.cross(arm, force))
    for name, tag, area, axes in fm.beam_elements:
        rho = densities.get(name)
        if rho:
            f = rho * area * g                              # N/m, base axes
            x, y, z = axes.T
            ops.eleLoad("-ele", tag, "-type", "-beamUniform", float(f @ y), float(f @ z), float(f @ x))
