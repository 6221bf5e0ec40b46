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


def _expected_status(design, z, b, g):
    """The status the one threshold decides: kinematics first, then core.conditioning on raw K_M."""
    from pmstiff.core.stiffness.conditioning import is_singular
    K_raw, raw = batch.stiffness(design, z, b, g, _check=False)
    return np.where(raw != 0, raw, np.where(is_singular(K_raw), batch.SINGULAR, batch.VALID)), raw


def test_status_is_the_conditioning_decision():
    from scipy.optimize import brentq
    d = Design()
    zr, br, gr = poses(2000, seed=3)
    # Towards z → 0 (UPR links along y: K_M loses rank) and towards the PRU singular β at 600 mm.
    z0 = np.logspace(-7, -1, 61)
    b3 = brentq(lambda x: d.l**2 - (0.6 * np.tan(x) - d.l3 * np.cos(x) + d.l4)**2, 0.6, 0.8)
    bs = b3 - np.logspace(-14, -1, 80)
    z = np.concatenate([zr, z0, np.full(bs.size, 0.6)])
    b = np.concatenate([br, np.zeros(z0.size), bs])
    g = np.concatenate([gr, np.zeros(z0.size), np.full(bs.size, 0.2)])
    expected, raw = _expected_status(d, z, b, g)
    k, st = batch.kappa(d, z, b, g, np.full(6, 100.0))
    _, st_K = batch.stiffness(d, z, b, g)
    assert np.array_equal(st, expected) and np.array_equal(st_K, expected)
    by_condition = (raw == 0) & (expected == batch.SINGULAR)
    assert by_condition.sum() >= 5 and (expected == batch.VALID).sum() > 1000
    assert st[np.searchsorted(z0, 1e-5) + zr.size] == batch.SINGULAR       # z = 1e-5 m, β = γ = 0
    assert np.isnan(k[st != 0]).all() and np.isfinite(k[st == 0]).all()


def test_grid_kernel_against_flat_kernel_and_numpy():
    from pmstiff.core.stiffness.conditioning import balanced_condition
    d = Design()
    zs, bs, gs = np.array([0.45, 0.6, 0.75]), np.radians(np.arange(-40, 41, 8.0)), np.radians([-30, 0, 17.5])
    w = np.array([100.0, -50.0, 30.0, 5.0, 12.0, -8.0])
    r = batch.kappa_grid(d, zs, bs, gs, w, condition=True, compliance=True)
    Z, B, G = np.meshgrid(zs, bs, gs, indexing="ij")
    k, st = batch.kappa(d, Z, B, G, w)
    assert np.array_equal(r.cause, st) and (st == 0).sum() > 50 and (st == 1).sum() > 5
    ok = st == 0
    assert np.abs(r.kappa[ok] / k[ok] - 1).max() < 1e-12 and np.isnan(r.kappa[~ok]).all()
    K, _ = batch.stiffness(d, Z, B, G)
    assert np.abs(r.condition[ok] / balanced_condition(K[ok]) - 1).max() < 1e-9
    C = np.linalg.inv(K[ok])
    assert np.abs(r.compliance_t[ok] / np.linalg.eigvalsh(C[:, :3, :3])[:, -1] - 1).max() < 1e-9
    assert np.abs(r.compliance_r[ok] / np.linalg.eigvalsh(C[:, 3:, 3:])[:, -1] - 1).max() < 1e-9


def test_scale_invariant_wrench_and_no_warnings_on_tiny_batches():
    import warnings
    d = Design()
    w = np.array([100.0, 0, 50, 0, 10, 0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        k1, D1, _ = batch.kappa(d, 0.6, 0.1, 0.2, w, with_deformation=True)
        k2, D2, _ = batch.kappa(d, 0.6, 0.1, 0.2, w * 1e-90, with_deformation=True)
        k3, st3 = batch.kappa(d, np.array([]), 0.0, 0.0, w)
        K4, st4 = batch.stiffness(d, np.zeros((0, 3)) + 0.6, 0.0, 0.0)
        r5 = batch.kappa_grid(d, [0.6], [0.1], [], w)
        r6 = batch.kappa_grid(d, [0.6], [0.1], [0.2], w)
    assert k2 == pytest.approx(k1 * 1e180, rel=1e-13) and np.allclose(D2 * 1e90, D1, rtol=1e-13, atol=0)
    assert k3.shape == st3.shape == (0,) and K4.shape == (0, 3, 6, 6) and r5.kappa.shape == (1, 1, 0)
    assert r6.kappa[0, 0, 0] == pytest.approx(float(k1), rel=1e-13)


def test_threads_give_identical_bits():
    import numba
    d = Design()
    z, b, g = poses(2 * batch.PARALLEL_MIN_POSES + 7, seed=11)
    w = np.full(6, 100.0)
    n0 = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        k1, D1, s1 = batch.kappa(d, z, b, g, w, with_deformation=True)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        k2, D2, s2 = batch.kappa(d, z, b, g, w, with_deformation=True)
    finally:
        numba.set_num_threads(n0)
    assert np.array_equal(s1, s2) and np.array_equal(k1, k2, equal_nan=True)
    assert np.array_equal(D1, D2, equal_nan=True)
    # Serial small chunks (broadcast inputs copied chunk by chunk) give the same bits.
    import pmstiff.machines.upr_pru.batch as bm
    old = bm.CHUNK
    try:
        bm.CHUNK = 1000
        k3, s3 = batch.kappa(d, z[:, None], b[:, None], g[:, None], np.broadcast_to(w, (1, 2, 6)))
    finally:
        bm.CHUNK = old
    assert k3.shape == (z.size, 2) and np.array_equal(k3[:, 1], k1, equal_nan=True)
    assert np.array_equal(s3[:, 0], s1)


@pytest.mark.parametrize("bad", [np.ones((2, 2)), "x", None, [np.nan]])
def test_grid_axes_are_checked(bad):
    with pytest.raises(InputError):
        batch.kappa_grid(Design(), bad, [0.0], [0.0], np.ones(6))


def test_kernel_marks_collapsed_upr_strokes_as_the_assembly_does():
    from pmstiff.machines.upr_pru.kinematics import assemble, collapsed_upr
    d = Design(l1=0.5, l2=0.4)
    gamma = np.radians(np.linspace(30.0, 44.0, 141))
    K, status = batch.stiffness(d, 0.3, 0.0, gamma)
    asm = assemble(d, 0.3, 0.0, gamma, on_unreachable="nan")
    short = collapsed_upr(d, 0.3, 0.0, gamma)
    assert 0 < short.sum() < gamma.size                 # the stroke passes below d inside the range
    np.testing.assert_array_equal(status == batch.UNREACHABLE, ~asm.reachable)
    np.testing.assert_array_equal(status == batch.UNREACHABLE, short)
    assert np.isnan(K[short]).all() and np.isfinite(K[~short]).all()


@pytest.mark.slow
@pytest.mark.skipif(__import__("platform").machine() not in ("x86_64", "AMD64"), reason="x86 assembly")
@pytest.mark.parametrize("name", ["_flat_kappa", "_grid_kappa", "_grid_compliance"])
def test_the_pose_loops_vectorise(name):
    """The κ loops compile to packed (SIMD) square roots: a call or a branch that LLVM cannot
    vectorise, such as Python's max() in the per-pose code, halves their speed. A fresh,
    uncached compile, since numba does not show the assembly of cached code."""
    from numba import njit

    from pmstiff.core.stiffness.conditioning import SINGULAR_CONDITION
    from pmstiff.machines.upr_pru.kernel import FASTMATH
    fn = njit(error_model="numpy", fastmath=FASTMATH)(getattr(batch, name).py_func)
    d = Design()
    prm, w, n = batch._params(d), np.array([1.0, 0.5, 0.0, 0.2, 0.0, 0.1]), 64
    b = np.linspace(-0.5, 0.5, n)
    if name == "_flat_kappa":
        k, st = np.empty(n), np.empty(n, np.int8)
        fn(0, n, np.full(n, 0.6), b, b[::-1].copy(), w, 100.0, prm, k, st, SINGULAR_CONDITION)
        ref, ref_st = batch.kappa(d, 0.6, b, b[::-1], w * 100.0)
    else:
        k, st = np.empty((1, 1, n)), np.empty((1, 1, n), np.int8)
        grid = (0, 0, np.array([0.6]), np.cos(b[:1]), np.sin(b[:1]), np.cos(b), np.sin(b), w, 100.0, prm, k, st)
        extra = (np.empty((1, 1, n)), np.empty((1, 1, n))) if name == "_grid_compliance" else ()
        fn(*grid, *extra, SINGULAR_CONDITION)
        ref, ref_st = batch.kappa(d, 0.6, b[0], b, w * 100.0)
    ok = ref_st == 0
    assert ok.sum() > n // 2 and np.allclose(k.ravel()[ok], ref[ok], rtol=1e-12, atol=0)
    asm = "".join(fn.inspect_asm().values())
    assert "sqrtpd" in asm, f"{name}: no packed square root, the loop over poses is not vectorised"


def test_a_pose_has_the_same_bits_in_any_batch():
    """A pose's κ does not depend on where it falls in a batch (vectorised loop body or scalar
    remainder, serial or parallel, grid or flat): what makes sweeps bit-identical on any scheduler."""
    d = Design()
    w = np.array([100.0, 50.0, 100.0, 20.0, 100.0, 10.0])
    z, b, g = poses(2 * batch.PARALLEL_MIN_POSES + 13, seed=5)
    full, st = batch.kappa(d, z, b, g, w)
    assert (st == 0).sum() > 1000
    for lo, hi in ((0, 1), (3, 10), (7, 70), (1, 4099)):
        part, _ = batch.kappa(d, z[lo:hi], b[lo:hi], g[lo:hi], w)
        assert np.array_equal(part, full[lo:hi], equal_nan=True), (lo, hi)
    ang = np.radians(np.arange(-40, 40.001, 10.0))
    grid = batch.kappa_grid(d, [0.45, 0.6], ang, ang, w)
    with_compliance = batch.kappa_grid(d, [0.45, 0.6], ang, ang, w, compliance=True)
    assert np.array_equal(grid.kappa, with_compliance.kappa, equal_nan=True)
    for iz, zz in enumerate((0.45, 0.6)):
        one = np.array([[batch.kappa_grid(d, [zz], [bb], [gg], w).kappa[0, 0, 0] for gg in ang] for bb in ang])
        flat, _ = batch.kappa(d, zz, ang[:, None], ang[None, :], w)
        assert np.array_equal(grid.kappa[iz], one, equal_nan=True)
        assert np.array_equal(grid.kappa[iz], flat, equal_nan=True)


def _bits() -> str:
    """κ of a flat batch and κ, compliance of a grid, as hex of their bytes."""
    rng = np.random.default_rng(5)
    z, b, g = rng.uniform(0.4, 0.8, 5000), rng.uniform(-0.75, 0.75, 5000), rng.uniform(-0.75, 0.75, 5000)
    w = np.array([100.0, 50.0, 100.0, 20.0, 100.0, 10.0])
    ang = np.radians(np.arange(-40, 40.001, 10.0))
    k, st = batch.kappa(Design(), z, b, g, w)
    assert (st == 0).sum() > 1000
    r = batch.kappa_grid(Design(), [0.45, 0.6], ang, ang, w, compliance=True)
    return np.concatenate([k, r.kappa.ravel(), r.compliance_t.ravel()]).tobytes().hex()


def test_another_process_gives_the_same_bits():
    """A second process (which loads numba's cache where this one may have compiled afresh, as a
    Dask worker does) gives the same bits for the same poses: with fused multiply-adds it did not."""
    import os
    import subprocess
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", "from tests.machines.test_batch import _bits; print(_bits())"],
                         capture_output=True, text=True, timeout=600, cwd=root,
                         env={**os.environ, "PYTHONPATH": os.pathsep.join([str(root / "src"), str(root)])})
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == _bits()


def test_the_grid_s_missing_kappa_code_is_called_cause_as_in_a_sweep():
    """One name for one code (issue 25): the grid's ``cause`` is the sweep dataset's; 0.3's ``status`` warns."""
    r = batch.kappa_grid(Design(), np.array([0.55]), np.radians([0.0, 89.0]), np.radians([0.0]),
                         np.array([0.0, 0.0, -100.0, 0.0, 0.0, 0.0]))
    with pytest.warns(DeprecationWarning, match="GridResult.status is deprecated .* use GridResult.cause"):
        old = r.status
    assert old is r.cause and r.cause.dtype == np.int8 and set(r.cause.ravel()) <= {0, 1, 2}
