"""Cross-check of the closed-loop frame Jacobian with Gepetto's toolbox-parallel-robots (PyPI).

The package's top-level import needs casadi, qpsolvers and pinocchio.casadi (absent from the
``pin`` wheel), but its Jacobian module needs only numpy and pinocchio: load that module file by
itself. Its ActuationData assumes a free-flyer base, so its fields are laid out by hand
(SPEC.md); ``computeDerivative_dq_dqmot`` reads ``dq_no`` from the actuation *model*, so the
model shares the data's array.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

import pmstiff
from tests.support import need
from tests.support.machines import rps3, ups6


def _toolbox_module(name: str):
    spec = importlib.util.find_spec("toolbox_parallel_robots")
    if spec is None or not spec.submodule_search_locations:
        need("toolbox-parallel-robots is not installed (pip install toolbox-parallel-robots: the test extra)")
    path = Path(spec.submodule_search_locations[0]) / f"{name}.py"
    sub = importlib.util.spec_from_file_location(f"_tpr_{name}", path)
    module = importlib.util.module_from_spec(sub)
    sub.loader.exec_module(module)
    return module


def _toolbox_jacobian(m: pmstiff.Mechanism, q: np.ndarray, frame: str) -> np.ndarray:
    jac = _toolbox_module("jacobian")
    act_model = _toolbox_module("actuation_model").ActuationModel(m.model, list(m.actuators))
    model, data = m.model, m.model.createData()
    cms = []
    for c in m.closures:
        f1, f2 = (model.frames[m.frame_id(n)] for n in (c.frame1, c.frame2))
        kind = pin.ContactType.CONTACT_6D if c.kind == "6d" else pin.ContactType.CONTACT_3D
        cms.append(pin.RigidConstraintModel(kind, model, f1.parentJoint, f1.placement, f2.parentJoint,
                                            f2.placement, pin.ReferenceFrame.LOCAL))
    cds = [cm.createData() for cm in cms]
    pin.forwardKinematics(model, data, q)
    for cm, cd in zip(cms, cds):
        cm.calc(model, data, cd)                 # SPEC: the constraint Jacobian is stale without calc
    nv, mot, free = model.nv, act_model.mot_ids_v, act_model.free_ids_v
    sizes = [6 if c.kind == "6d" else 3 for c in m.closures]
    nc, nm = sum(sizes), len(mot)
    Smot, Sfree = np.zeros((nv, nm)), np.zeros((nv, nv - nm))
    Smot[mot, range(nm)] = 1
    Sfree[free, range(nv - nm)] = 1
    ad = SimpleNamespace(Smot=Smot, Sfree=Sfree, Jmot=np.zeros((nc, nm)), Jfree=np.zeros((nc, nv - nm)),
                         pinvJfree=np.zeros((nv - nm, nc)), dq_no=np.zeros((nv, nm)), dq=np.zeros((nv, nm)),
                         LJ=[np.zeros((n, nv)) for n in sizes], constraints_sizes=sizes,
                         Jf_closed=np.zeros((6, nm)))
    act_model.dq_no = ad.dq_no
    J_local = jac.computeClosedLoopFrameJacobian(model, data, cms, cds, act_model, ad, q, m.frame_id(frame))
    # LOCAL -> LOCAL_WORLD_ALIGNED: rotate both parts to base axes.
    R = m.placement(q, frame).rotation
    return np.vstack([R @ J_local[:3], R @ J_local[3:]])


@pytest.mark.parametrize("maker", [rps3, ups6])
def test_closed_loop_jacobian_agrees_with_toolbox(maker):
    u, y, _ = maker()
    m = pmstiff.Mechanism.from_texts(u, y)
    rng = np.random.default_rng(0)
    target = {c: v + rng.uniform(-0.03, 0.03) for c, v in m.task_values(m.home).items()}
    q = m.assemble(task=target)
    ours = m.closed_loop_jacobian(q)
    theirs = _toolbox_jacobian(m, q, "platform")
    assert np.abs(ours - theirs).max() < 1e-9 * np.abs(ours).max()


def test_closed_loop_jacobian_is_the_derivative_of_assembly():
    u, y, _ = rps3()
    m = pmstiff.Mechanism.from_texts(u, y)
    q = m.home
    qa = m.actuator_values(q)
    J = m.closed_loop_jacobian(q)
    M0, h = m.placement(q, "platform"), 1e-6
    for k in range(len(qa)):
        cols = []
        for s in (1, -1):
            step = qa.copy()
            step[k] += s * h
            M = m.placement(m.assemble(actuators=step, q0=q), "platform")
            # twist at the origin, base axes: (dp, log3(R·R0ᵀ))
            cols.append(np.concatenate([M.translation - M0.translation, pin.log3(M.rotation @ M0.rotation.T)]))
        fd = (cols[0] - cols[1]) / (2 * h)
        np.testing.assert_allclose(J[:, k], fd, rtol=0, atol=1e-7 * np.abs(J).max())
