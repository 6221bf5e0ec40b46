"""The nonlinear statics' geometric tangent from the Jacobians (pmstiff.core.loads.tangent) against central
differences of the exact generalised forces, on every gallery machine's augmented tree."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pmstiff import gallery
from pmstiff.core.loads import tangent
from pmstiff.core.loads.nonlinear import Statics

W = np.array([3000.0, -2000.0, -10000.0, 200.0, 300.0, -100.0])


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("name", gallery.names())
def test_the_analytic_tangent_equals_central_differences(name):
    m = gallery.build(name)
    st = Statics(m, m.home, (0.0, 0.0, -9.81), 2)
    assert st.mask is not None
    rng = np.random.default_rng(3)
    m_c = len(st.kinematics(st.q0)[0])
    lam = rng.normal(size=m_c) * 1e4
    # at the closed loops (where the 6d closures' rule is exact), and the platform load and gravity on
    # the geometric part alone (K, much larger, would hide it)
    H = st._tangent(st.q0, lam, W, 1.0) - st.K
    H_fd = st.tangent_differences(st.q0, lam, W, 1.0) - st.K
    assert np.abs(H_fd).max() > 1e3 and _rel(H, H_fd) < 1e-7
    if all(kind == "3d" for *_, kind in st.closures):
        # with point closures the rule holds at any configuration
        q = pin.integrate(st.model, st.q0, 0.05 * rng.normal(size=st.model.nv))
        assert _rel(st._tangent(q, lam, W, 0.7) - st.K, st.tangent_differences(q, lam, W, 0.7) - st.K) < 1e-7


def test_a_joint_without_a_constant_subspace_falls_back_to_differences():
    model = pin.Model()
    model.addJoint(0, pin.JointModelSphericalZYX(), pin.SE3.Identity(), "zyx")
    assert not tangent.supported(model)
    model2 = pin.Model()
    model2.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "s")
    assert tangent.supported(model2)
