"""The compiled pass (batched assembly, closure residuals, K_M) against the numpy path it replaces, on every
gallery machine, the user-written Delta and planar 3-RPR of the tests, at poses that need continuation,
out of reach or singular; the same bits on 1 and N threads; the numpy path, with one warning, for a
machine the kernel cannot take; the compile notice and numba's cache across processes."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numba
import numpy as np
import pytest

from pmstiff import Mechanism, gallery
from pmstiff.core.kinematics import compiled_closure, compiled_newton
from pmstiff.core.stiffness import compiled_stiffness
from pmstiff.errors import InputError, PmStiffWarning
from tests.support import need, planar_rpr, user_delta

MACHINES = gallery.names() + ("user delta", "planar 3-rpr", "3-rps, continuous joints")
W = np.array([20.0, -50.0, -1000.0, 10.0, 5.0, -3.0])
TOL_Q = 1e-12               # m | rad, configurations
TOL_K = 1e-11               # relative to the largest entry of K_M (see test_stiffness_holds_to_the_numpy_reference)


DEFAULT_MIN_POSES = compiled_closure.MIN_POSES


@pytest.fixture(scope="module", autouse=True)
def _compiled_from_one_pose():
    """These grids are small (21–37 poses, several waves): compile them as a batch of MIN_POSES would be
    (module scope: before the module's fixtures assemble)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(compiled_closure, "MIN_POSES", 1)
        yield


def test_a_single_pose_and_a_small_batch_stay_on_the_numpy_path(monkeypatch):
    """A first call never waits for the compiler: under MIN_POSES (64) the numpy path answers."""
    monkeypatch.setattr(compiled_closure, "MIN_POSES", DEFAULT_MIN_POSES)
    assert DEFAULT_MIN_POSES == 64
    m = gallery.build("3-rps")
    kin = m.linkage.compiled_kinematics
    assert kin is not None
    assert compiled_closure.for_batch(m.linkage, 1) is None and compiled_closure.for_batch(m.linkage, 63) is None
    assert compiled_closure.for_batch(m.linkage, 64) is kin


def _machine(name, tmp_path_factory):
    if name == "user delta":
        return Mechanism.from_texts(*user_delta.texts())
    if name == "planar 3-rpr":
        return Mechanism.load(planar_rpr.write(tmp_path_factory.mktemp("rpr")))
    if name == "3-rps, continuous joints":             # (cos, sin) coordinates: nq 15, nv 9
        urdf, yaml = gallery.files("3-rps")
        return Mechanism.from_texts(urdf.replace('type="revolute"', 'type="continuous"'), yaml)
    return gallery.build(name)


def _task(m, far: bool = True) -> dict:
    """A 6 × 6 grid over the first two task coordinates, wide enough for several continuation waves, then
    (``far``) a pose out of reach: ry 2.5 rad from home (10 m along x on the machines without ry; the
    Tricept's prismatic legs reach any such, and the 6-UPS's, 3-RPS's, 3-PRS's and Exechon's any tilt,
    turned over past 90°, in steps from the grid: strokes are not enforced). The 3-RPR turns from home to its
    singular poses at rz = −60° (every leg through one point)."""
    home = m.task_values(m.home)
    if m.name == "planar 3-RPR":
        X, RZ = np.meshgrid(np.linspace(-0.1, 0.1, 3), np.radians(np.linspace(0.0, -60.0, 7)), indexing="ij")
        return {"x": X.ravel(), "y": 0.0, "rz": RZ.ravel()}
    a, b = list(m.task_coordinates)[:2]
    span = [0.06 if c in "xyz" else np.radians(12.0) for c in (a, b)]
    A, B = np.meshgrid(home[a] + span[0] * np.linspace(-1, 1, 6), home[b] + span[1] * np.linspace(-1, 1, 6),
                       indexing="ij")
    task = {c: np.full(A.size + far, v) for c, v in home.items()}
    task[a][:A.size], task[b][:A.size] = A.ravel(), B.ravel()
    if far:
        c = "ry" if "ry" in task else "x"
        task[c][-1] += 2.5 if c == "ry" else 10.0
    return task


#: Rows of the grid out of reach (the far pose), and singular (the 3-RPR's rz = −60°).
FAR = {name: 1 for name in ("2upr-2pru", "delta", "user delta")}
SINGULAR = {"planar 3-rpr": 3}


@pytest.fixture(scope="module", params=MACHINES)
def pair(request, tmp_path_factory):
    """(machine, compiled mechanism, numpy reference, task grid, Q compiled, Q reference, waves)."""
    m = _machine(request.param, tmp_path_factory)
    assert m.model.nq > m.model.nv or request.param != "3-rps, continuous joints"
    ref = compiled_closure.numpy_reference(m)
    assert m.linkage.compiled_kinematics is not None and ref.linkage.compiled_kinematics is None
    task = _task(m, request.param in FAR)
    waves = []
    Q = m.assemble(task=task, on_invalid="nan", on_wave=lambda done, n: waves.append(done))
    Qr = ref.assemble(task=task, on_invalid="nan")
    return request.param, m, ref, task, Q, Qr, len(waves)


def test_assembly_holds_to_the_numpy_reference(pair):
    name, m, ref, task, Q, Qr, waves = pair
    assert waves >= 3                                   # continuation: poses solved from solved neighbours
    bad = np.isnan(Q).any(1)
    assert np.array_equal(bad, np.isnan(Qr).any(1))
    assert bad.sum() == FAR.get(name, 0) and bad[-1] == (name in FAR)    # the far pose, and only it
    assert np.abs(Q[~bad] - Qr[~bad]).max() <= TOL_Q
    assert max(m.closure_residual(q) for q in Q[~bad]) < 1e-12


def test_the_compiled_wave_is_what_runs(pair, monkeypatch):
    """The batch goes through the compiled Newton (and only the compiled mechanism's does)."""
    _, m, ref, task, *_ = pair
    calls = []
    real = compiled_newton.solve
    monkeypatch.setattr(compiled_newton, "solve", lambda *a, **k: calls.append(len(a[2])) or real(*a, **k))
    ref.assemble(task=task, on_invalid="nan")
    assert not calls
    m.assemble(task=task, on_invalid="nan")
    assert sum(calls) >= np.broadcast_arrays(*task.values())[0].size      # every pose (a far one in steps)


@pytest.mark.parametrize("method", ["auto", "energy"])
def test_stiffness_holds_to_the_numpy_reference(pair, method):
    """K_M and κ of the kernel against the numpy path at the assembled poses, NaN at the same (out of reach,
    singular) rows. The tolerance is the numpy path's own round-off: its K_M moves by up to 6e-12 (relative
    to the largest entry) when q moves by one ulp on the 6-UPS, whose slender legs make the limb compliance
    wᵀ·C·w cancel; elsewhere the two agree to about 1e-12."""
    name, m, ref, _, Q, _, _ = pair
    K = m.stiffness(Q, on_invalid="nan", method=method)
    Kr = ref.stiffness(Q, on_invalid="nan", method=method)
    nan = np.isnan(K).any((1, 2))
    assert np.array_equal(nan, np.isnan(Kr).any((1, 2)))
    assert nan.sum() == FAR.get(name, 0) + SINGULAR.get(name, 0)
    ok = ~nan
    rel = np.abs(K[ok] - Kr[ok]).max((1, 2)) / np.abs(Kr[ok]).max((1, 2))
    assert rel.max() <= TOL_K
    kappa, kappa_r = m.stiffness_index(Q, W, on_invalid="nan", method=method), \
        ref.stiffness_index(Q, W, on_invalid="nan", method=method)
    assert np.array_equal(np.isnan(kappa), nan)
    assert np.abs(kappa[ok] / kappa_r[ok] - 1).max() <= TOL_K


def test_the_kernel_decides_the_poses_itself(pair):
    """No pose of the grid is left to the numpy path (the kernel's own limb and energy paths decide them)."""
    _, m, _, _, Q, _, _ = pair
    sm = m.stiffness_model
    for method in ("auto", "energy"):
        _, _, todo, closure = compiled_stiffness.evaluate(sm, m.linkage.compiled_kinematics, Q, method)
        assert not todo.any()
    # the kernel's closure check against the numpy residual rows, off the assembled poses (1-dof joints moved)
    from pmstiff.core.kinematics.batch_assembly import closure_error_batch
    ok = np.isfinite(Q).all(1)
    cols = [j.idx_q for j in list(m.model.joints)[1:] if j.nq == 1]
    Qp = Q[ok].copy()
    Qp[:, cols] += 1e-6 * np.random.default_rng(0).standard_normal((len(Qp), len(cols)))
    closure = compiled_stiffness.evaluate(sm, m.linkage.compiled_kinematics, Qp, "auto")[3]
    rows = closure_error_batch(m.linkage, Qp, jacobians=False)[0]
    np.testing.assert_allclose(closure, np.abs(rows).max(1), rtol=1e-9)
    assert closure.min() > 1e-8


def test_one_and_two_threads_give_the_same_bits(monkeypatch):
    """Every wave and batch through the parallel loops (none left to the calling thread), on 1 and on N
    threads: the same configurations, K_M and κ to the last bit."""
    if numba.config.NUMBA_NUM_THREADS < 2:
        need("numba has one thread here: nothing to compare")
    monkeypatch.setattr(compiled_newton, "SERIAL_BELOW", 2)
    runs = []
    m, d = gallery.build("6-ups"), Mechanism.from_texts(*user_delta.texts())
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        numba.set_num_threads(threads)
        try:
            out = []
            for mech in (m, d):
                Q = mech.assemble(task=_task(mech), on_invalid="nan")
                out += [Q, mech.stiffness(Q, on_invalid="nan"), mech.stiffness(Q, on_invalid="nan", method="energy"),
                        mech.stiffness_index(Q, W, on_invalid="nan")]
            runs.append(out)
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert numba.config.NUMBA_NUM_THREADS in compiled_newton._POOLS           # the blocks ran on the pool
    for a, b in zip(*runs):
        assert np.array_equal(a, b, equal_nan=True)
        assert np.isfinite(a).any()


def test_bad_rows_of_a_batch_are_refused_or_nan_as_on_the_numpy_path(pair):
    _, m, ref, _, Q, _, _ = pair
    q = Q[:4].copy()
    q[1, 0] = np.nan                                    # not finite
    q[2, -1] += 0.01                                    # not assembled
    for mech in (m, ref):
        K = mech.stiffness(q, on_invalid="nan")
        assert np.isnan(K[1:3]).all() and np.isfinite(K[[0, 3]]).all()
        with pytest.raises(InputError, match="configuration 1 of the batch"):
            mech.stiffness(q)
        with pytest.raises(InputError, match="configuration 1 of the batch: closure residual"):
            mech.stiffness_index(np.delete(q, 1, 0), W)
    told = []
    for mech in (m, ref):
        with pytest.raises(InputError) as err:
            mech.deformation(np.delete(q, 1, 0), W)
        told.append(str(err.value))
    assert told[0] == told[1]                           # the kernel's check defers to check_q's words


def test_the_stiffness_kernel_checks_the_closure_itself(pair, monkeypatch):
    """An assembled batch on the compiled pass is checked by the stiffness kernel (no residual pass of its
    own), with the tolerance of ``check_q``: a configuration just above it is refused, just below accepted."""
    from pmstiff.core.kinematics import compiled_newton, configuration
    _, m, _, _, Q, _, _ = pair
    q = Q[np.isfinite(Q).all(1)][:6].copy()
    calls = []
    with monkeypatch.context() as mp:
        mp.setattr(compiled_newton, "residual_poses", lambda *a: calls.append(a))
        kappa = m.stiffness_index(q, W)
    assert not calls and np.isfinite(kappa).all()
    tol = configuration.ASSEMBLED_TOL * max(1.0, m.length_scale)
    i = next(j.idx_q for j in list(m.model.joints)[1:] if j.nq == 1)      # a revolute or prismatic joint's q
    step = np.zeros(m.model.nq)
    step[i] = 1e-6
    rate = (m.closure_residual(q[2] + step) - m.closure_residual(q[2])) / 1e-6
    seen = set()
    for scale in (0.5, 2.0):
        q2 = q.copy()
        q2[2] = q[2] + step * (scale * tol / rate / 1e-6)
        r = m.closure_residual(q2[2])
        seen.add(r > tol)
        K = m.stiffness(q2, on_invalid="nan")
        assert np.isnan(K[2]).all() == (r > tol), (scale, r, tol)
        assert np.isfinite(K[[0, 1, 3, 4, 5]]).all()
    assert seen == {False, True}


def test_a_joint_the_kernel_does_not_know_takes_the_numpy_path_with_one_warning(tmp_path, monkeypatch):
    """Every joint a description builds today is one the compiled tree takes; a machine with one it does not
    (here the 3-RPR with the revolute-about-z type withdrawn from the tree) gets the numpy path, says so
    once, and its answers are the compiled machine's and the closed form's."""
    from pmstiff.core.kinematics import tree
    (tmp_path / "plain").mkdir()
    plain = Mechanism.load(planar_rpr.write(tmp_path / "plain"))
    assert plain.linkage.compiled_kinematics is not None
    known = tree._joint_kind
    monkeypatch.setattr(tree, "_joint_kind", lambda jm: None if jm.shortname() == "JointModelRZ" else known(jm))
    m = Mechanism.load(planar_rpr.write(tmp_path))
    assert m.linkage.compiled_kinematics is None
    task = {"x": np.linspace(-0.05, 0.05, 4), "y": 0.02, "rz": 0.1}
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        Q = m.assemble(task=task)
        K = m.stiffness(Q)
        m.stiffness_index(Q, W)
    told = [w for w in seen if issubclass(w.category, PmStiffWarning)]
    assert len(told) == 1
    assert "joint 'leg1_r' is a JointModelRZ, which the compiled pass does not take" in str(told[0].message)
    assert "numpy path" in str(told[0].message)
    Q_plain = plain.assemble(task=task)
    assert np.abs(Q - Q_plain).max() <= TOL_Q
    K_plain = plain.stiffness(Q_plain)
    assert np.abs(K - K_plain).max() <= TOL_K * np.abs(K_plain).max()
    for x, Kq in zip(task["x"], K):
        ref = planar_rpr.in_plane_stiffness(x, 0.02, 0.1)
        assert np.abs(Kq[np.ix_([0, 1, 5], [0, 1, 5])] - ref).max() <= 1e-11 * np.abs(ref).max()


_PROBE = """
import sys, numba
sys.path.insert(0, {folder!r})
from pmstiff.core.kinematics.compiled_closure import announce
import probe_kernel
announce(probe_kernel.twice)
print(probe_kernel.twice(2.0))
"""


def test_the_first_compilation_says_so_and_the_cache_serves_the_next_process(tmp_path):
    (tmp_path / "probe_kernel.py").write_text("import numba\n\n@numba.njit(cache=True)\ndef twice(x):\n"
                                              "    return 2.0 * x\n")
    src = Path(__file__).resolve().parents[2] / "src"
    env = {"PYTHONPATH": str(src), "PATH": "/usr/bin:/bin", "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    runs = [subprocess.run([sys.executable, "-c", _PROBE.format(folder=str(tmp_path))], capture_output=True,
                           text=True, env=env, timeout=300) for _ in range(2)]
    assert [r.stdout.split() for r in runs] == [["4.0"], ["4.0"]], [r.stderr for r in runs]
    first, second = (r.stderr.strip().splitlines() for r in runs)
    assert len(first) == 1 and first[0].startswith("pmstiff: compiling the batched assembly and stiffness kernels")
    assert second == []
    assert list((tmp_path / "cache").rglob("*.nbi"))


def _stiffness_in_child(mech, Q, out):
    out.put(mech.stiffness(Q, on_invalid="nan"))


def test_a_forked_process_computes_on_pools_of_its_own():
    """The parent's pool threads do not exist in a forked child (a Dask or multiprocessing worker): the child
    starts its own pool instead of waiting on the parent's, and gets the parent's bits."""
    import multiprocessing

    if numba.config.NUMBA_NUM_THREADS < 2:
        need("numba has one thread here: no pool")
    m = gallery.build("6-ups")
    Q = m.assemble(task=_task(m), on_invalid="nan")
    Q = np.concatenate([Q] * (compiled_newton.SERIAL_BELOW // len(Q) + 1))
    K = m.stiffness(Q, on_invalid="nan")
    assert compiled_newton._POOLS                                  # the parent used its pool
    ctx = multiprocessing.get_context("fork")
    out = ctx.Queue()
    child = ctx.Process(target=_stiffness_in_child, args=(m, Q, out))
    child.start()
    K_child = out.get(timeout=120)
    child.join(timeout=60)
    assert child.exitcode == 0
    assert np.array_equal(K, K_child, equal_nan=True)
