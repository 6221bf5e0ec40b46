"""The compiled batch path against the generic per-pose path (two routes, one number)."""

import numpy as np
import pytest

from pmstiff import Design, InputError, SingularPoseError, UnreachablePoseError
from pmstiff.machines.upr_pru import batch
from pmstiff.machines.upr_pru.stiffness import deformation, evaluate, stiffness, stiffness_index


def poses(n=3000, seed=7):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.4, 0.8, n), rng.uniform(-0.75, 0.75, n), rng.uniform(-0.75, 0.75, n)


@pytest.mark.filterwarnings("ignore::pmstiff.errors.PmStiffWarning")  # poses past z_range on purpose
@pytest.mark.parametrize("design", [Design(), Design(l1=0.2, l2=0.3, l3=0.15, l4=0.3, l=0.6,
                                                     d=0.03, shear_coefficient=0.7)])
def test_batch_equals_generic(design):
    z, b, g = poses()
    ref = evaluate(design, z, b, g, on_unreachable="nan", on_singular="nan")
    K, status = batch.stiffness(design, z, b, g)
    assert ((status == batch.UNREACHABLE) == ~ref.reachable).all()
    ok = ref.valid
    assert ok.sum() > 1000 and (~ref.reachable).sum() > 100
    assert np.abs(K[ok] - ref.K_M[ok]).max() <= 1e-10 * np.abs(ref.K_M[ok]).max()
    assert np.isnan(K[~ok]).all()
    rng = np.random.default_rng(1)
    w = rng.normal(size=(z.size, 6)) * [100, 100, 100, 50, 50, 50]
    kappa, D, st = batch.kappa(design, z, b, g, w, with_deformation=True)
    D_ref = np.linalg.solve(ref.K_M[ok], w[ok][..., None])[..., 0]
    k_ref = 1 / np.einsum("ni,ni->n", w[ok], D_ref)
    assert np.abs(kappa[ok] / k_ref - 1).max() < 1e-10
    assert np.abs(D[ok] - D_ref).max() < 1e-10 * np.abs(D_ref).max()
    assert np.isnan(kappa[~ok]).all() and (st[~ok] != 0).all()


def test_public_functions_use_it_and_keep_errors():
    d = Design()
    z = np.array([0.5, 0.75, 0.6])
    b = np.radians([10.0, 40.0, 0.0])
    w = np.full(6, 100.0)
    k = stiffness_index(d, z, b, 0.1, w, on_invalid="nan")
    assert np.isnan(k[1]) and np.isfinite(k[[0, 2]]).all()
    assert k[0] == pytest.approx(float(stiffness_index(d, 0.5, b[0], 0.1, w, method="pinocchio")), rel=1e-9)
    with pytest.raises(UnreachablePoseError, match=r"z = 0.75 m.*limb 3"):
        stiffness_index(d, z, b, 0.1, w)
    with pytest.raises(InputError, match="on_invalid"):
        stiffness(d, 0.6, 0, 0, on_invalid="skip")
    from scipy.optimize import brentq
    b3 = brentq(lambda x: d.l**2 - (0.6 * np.tan(x) - d.l3 * np.cos(x) + d.l4)**2, 0.6, 0.8)
    with pytest.raises(SingularPoseError, match="parallel to x"):
        deformation(d, 0.6, b3, 0.2, w)
    assert np.isnan(deformation(d, 0.6, [b3, 0.0], 0.2, w, on_invalid="nan")[0]).all()
