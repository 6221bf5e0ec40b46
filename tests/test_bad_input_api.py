"""Bad input through the Python API: the PmStiffError family, never a numpy/OS error, a silent
NaN or an all-NaN matrix (the command-line half is tests/test_bad_input.py)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pmstiff import Design, DesignError, InputError, Manipulator, SingularPoseError, UnreachablePoseError
from pmstiff.core.stiffness.conditioning import SINGULAR_CONDITION, balanced_condition
from pmstiff.errors import PmStiffWarning
from pmstiff.machines.upr_pru.stiffness import SMALL_BATCH, deformation, evaluate, stiffness, stiffness_index

GAMMA0 = np.arcsin(0.6)        # Design(l1=0.5, l2=0.4) at z = 0.3, beta = 0: A1 on B1


# -- the API -------------------------------------------------------------------------------

@pytest.mark.slow
def test_singular_by_balanced_condition_on_every_path():
    d = Design()
    with pytest.warns(PmStiffWarning):
        res = evaluate(d, [1e-5, 0.6], 0.0, 0.0, on_singular="nan")
    assert res.singular.tolist() == [True, False] and res.condition[0] > SINGULAR_CONDITION
    assert res.condition[1] == pytest.approx(float(balanced_condition(res.K_M[1])), rel=1e-12)
    with pytest.warns(PmStiffWarning, match="outside the design's z_range"):
        for method in ("analytic", "pinocchio"):
            with pytest.raises(SingularPoseError, match="balanced cond"):
                stiffness(d, 1e-5, 0, 0, method=method)
        with pytest.raises(SingularPoseError):
            stiffness(d, np.full(SMALL_BATCH, 1e-5), 0, 0)            # the compiled path
        with pytest.raises(SingularPoseError):
            deformation(d, 1e-5, 0, 0, np.ones(6))
        K = stiffness(d, np.full(SMALL_BATCH + 1, 1e-5), 0, 0, on_invalid="nan")
        assert np.isnan(K).all()


@pytest.mark.slow
@pytest.mark.parametrize("call", ["stiffness", "stiffness_big", "pinocchio", "evaluate",
                                  "deformation", "kappa_big", "fea"])
def test_collapsed_upr_limb_is_named_on_every_path(call):
    d = Design(l1=0.5, l2=0.4)
    z, b = 0.3, 0.0
    for g in (GAMMA0, np.radians(36.87)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PmStiffWarning)
            with pytest.raises(UnreachablePoseError, match=r"limb 1 \(UPR\)"):
                if call == "stiffness":
                    stiffness(d, z, b, g)
                elif call == "stiffness_big":
                    stiffness(d, np.full(SMALL_BATCH, z), b, g)
                elif call == "pinocchio":
                    stiffness(d, z, b, g, method="pinocchio")
                elif call == "evaluate":
                    evaluate(d, z, b, g)
                elif call == "deformation":
                    deformation(d, z, b, g, np.ones(6))
                elif call == "kappa_big":
                    stiffness_index(d, np.full(2 * SMALL_BATCH, z), b, g, np.ones(6))
                else:
                    from pmstiff import fea
                    fea.deformation(d, z, b, g, np.ones(6))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmStiffWarning)
        res = evaluate(d, z, b, [GAMMA0, 0.3], on_unreachable="nan")
    assert res.reachable.tolist() == [False, True] and np.isfinite(res.K_M[1]).all()


@pytest.mark.parametrize("z", [1e200, 1e308, 1e4, -0.1, 0.0, np.nan, np.inf])
def test_absurd_heights_refused(z):
    for method in ("analytic", "pinocchio"):
        with pytest.raises(InputError, match="pose z"):
            stiffness(Design(), z, 0, 0, method=method)
    with pytest.raises(InputError, match="pose z"):
        stiffness_index(Design(), np.full(100, z), 0, 0, np.ones(6))


@pytest.mark.parametrize("fields, match", [
    ({"l1": 1e308}, "'l1' = 1e+308 m"), ({"l1": 1e-300, "l2": 1e-300}, "'l1' = 1e-300 m"),
    ({"d": 2e3}, "'d'"), ({"E": 1e308}, "'E'"), ({"G": 1e-3}, "'G'"), ({"h": 1e9}, "'h'"),
    ({"z_range": (0.1, 1e6)}, "'z_range'"), ({"l1": True}, "'l1' = True"),
    ({"l1": "0.25"}, "'l1' = '0.25'"), ({"l1": 0.25 + 0j}, "'l1'"), ({"l1": None}, "'l1'"),
    ({"nu": np.bool_(True)}, "'nu' = True"), ({"l1": np.array([0.2])}, "'l1'"), ({"name": 3}, "'name'"), ({"l1": np.nan}, "'l1' = nan"),
])
def test_bad_design_fields(fields, match):
    with pytest.raises(DesignError, match=match.replace("(", r"\(").replace("+", r"\+")):
        Design(**fields)


def test_any_real_number_type_is_a_design_field():
    d = Design(l1=np.float32(0.25), l2=np.int64(1) * 0.4, E=np.int64(210_000_000_000), nu=np.float16(0.33))
    assert type(d.l1) is float and d.l1 == 0.25 and type(d.E) is float and d.E == 210e9
    assert Design(l=1).l == 1.0 and type(Design(l=1).l) is float
    assert Design(l1=np.float32(0.25)) == Design(l1=0.25)
    import decimal
    import fractions
    assert Design(l1=np.array(0.25), l2=decimal.Decimal("0.4"), l3=fractions.Fraction(1, 5),
                  z_range=np.array([0.45, 0.75])) == Design()


def test_suspicious_designs_warn():
    with pytest.warns(PmStiffWarning, match=r"l1 = 250.0 m is over 100 m.*not mm"):
        Design(l1=250.0)
    with pytest.warns(PmStiffWarning, match=r"E = 210000.0 Pa is under 1e\+06 Pa"):
        Design(E=210000.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Design(), Design.prototype()                                  # the shipped designs are quiet


def test_design_files(tmp_path):
    for bad, match in ((None, "expected a path"), (tmp_path, "is a folder"), ("", "expected a path"),
                       (3, "expected a path"), (tmp_path / "nope.toml", "does not exist")):
        with pytest.raises(DesignError, match=match):
            Design.from_toml(bad)


@pytest.mark.parametrize("wrench, match", [
    ([1e-300, 0, 0, 0, 0, 0], "Fx = 1e-300 N"), ([0, 0, 0, 0, 0, 1e101], r"Mz = 1e\+101 N·m"),
    ([1j, 0, 0, 0, 0, 0], "complex"), (np.ones(6) * (1 + 0j), "complex"), (["1"] * 6, "str"),
    ([True] * 6, "bool"), ([None] * 6, "expected 6 real numbers"), ([1, 2, 3], "shape"),
    ([1, 2, 3, 4, 5, np.inf], "finite"), ("abcdef", "expected 6 real numbers"),
    ([[1, 2, 3, 4, 5, 6], [1, 2]], "expected 6 real numbers"), (np.zeros(6), "non-zero"),
])
def test_bad_wrenches(wrench, match):
    for n in (1, 2 * SMALL_BATCH):
        with pytest.raises(InputError, match=match):
            stiffness_index(Design(), np.full(n, 0.6), 0, 0, wrench)
        with pytest.raises(InputError, match=match):
            deformation(Design(), np.full(n, 0.6), 0, 0, wrench)


def test_extreme_but_accepted_wrenches_give_finite_results():
    for scale in (1e-100, 1e100):
        w = np.full(6, scale)
        for n in (1, 2 * SMALL_BATCH):
            k = stiffness_index(Design(), np.full(n, 0.6), 0.1, 0.1, w)
            D = deformation(Design(), np.full(n, 0.6), 0.1, 0.1, w)
            assert np.isfinite(k).all() and np.isfinite(D).all()
            ref = stiffness_index(Design(), 0.6, 0.1, 0.1, np.ones(6)) / scale**2   # κ ∝ 1/|W|²
            assert k[0] == pytest.approx(float(ref), rel=1e-12)


@pytest.mark.parametrize("n", [3, 2 * SMALL_BATCH + 1])
def test_mismatched_batch_shapes(n):
    with pytest.raises(InputError, match="broadcastable"):
        deformation(Design(), np.full(n, 0.6), 0, 0, np.ones((2, 6)))
    with pytest.raises(InputError, match="broadcastable"):
        stiffness_index(Design(), np.full(n, 0.6), 0, 0, np.ones((2, 6)))
    with pytest.raises(InputError, match="broadcastable"):
        stiffness(Design(), np.full(n, 0.6), np.zeros(2), 0)


@pytest.mark.parametrize("manip", [None, "Design()", 3, object()])
def test_not_a_manipulator(manip):
    for f in (lambda: stiffness(manip, 0.6, 0, 0), lambda: evaluate(manip, 0.6, 0, 0),
              lambda: stiffness_index(manip, 0.6, 0, 0, np.ones(6))):
        with pytest.raises(InputError, match="expected a pmstiff.Design or a pmstiff.Manipulator"):
            f()


def test_machine_functions_check_their_arguments(tmp_path):
    from pmstiff.machines.upr_pru import beam_compliance as compliance
    from pmstiff.machines.upr_pru import kinematics, urdf
    for f in (lambda: kinematics.assemble(None, 0.6, 0, 0), lambda: kinematics.tool_tip("x", 0.6, 0, 0),
              lambda: urdf.generate(None), lambda: compliance.beam_compliance(3, [0, 0, 1], [0, 0, 0], 0)):
        with pytest.raises(InputError, match="expected a pmstiff.Design"):
            f()
    for kw in ({"count": -1}, {"count": 2, "seed": -1}, {"count": 2, "margin": np.nan}, {"count": 1.5}):
        with pytest.raises(InputError):
            kinematics.random_reachable_poses(Design(), **kw)
    with pytest.raises(InputError, match="finite times"):
        kinematics.helix_poses(Design.prototype(), [0.0, np.nan])
    with pytest.raises(InputError, match="cannot write"):
        Design().to_toml(tmp_path)
    # A Manipulator still works where a Design is taken, with a DeprecationWarning at the caller's line.
    with pytest.warns(DeprecationWarning, match=r"use manip\.design") as caught:
        q = kinematics.assemble(Manipulator(), 0.6, 0.1, 0.2).q
    assert caught[0].filename == __file__
    assert np.array_equal(q, kinematics.assemble(Design(), 0.6, 0.1, 0.2).q)


def test_a_manipulator_for_a_design_is_deprecated_once_per_call_at_the_callers_line():
    """Nested public calls (deformation → κ → poses) still point the warning at the user's line."""
    from pmstiff.machines.upr_pru import workspace
    w = np.array([100.0, -50, 20, 5, 1, -2])
    with pytest.warns(DeprecationWarning) as caught:
        D = deformation(Manipulator(), 0.6, 0.2, 0.1, w)
        K = stiffness(Manipulator(), 0.6, 0.2, 0.1, method="pinocchio")
        sigma = workspace.limb_rank_margin(Manipulator(), 0.6, np.array([0.0, 0.3]))
    assert {c.filename for c in caught} == {__file__} and all(c.category is DeprecationWarning for c in caught)
    assert np.array_equal(D, deformation(Design(), 0.6, 0.2, 0.1, w))
    assert np.array_equal(K, stiffness(Design(), 0.6, 0.2, 0.1, method="pinocchio"))
    assert np.array_equal(sigma, workspace.limb_rank_margin(Design(), 0.6, np.array([0.0, 0.3])))
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)              # a Design does not warn
        deformation(Design(), 0.6, 0.2, 0.1, w)


@pytest.mark.parametrize("kw", [{"method": None}, {"method": ["analytic"]}, {"on_invalid": None},
                                {"on_invalid": "skip"}])
def test_bad_flags(kw):
    with pytest.raises(InputError):
        stiffness(Design(), 0.6, 0, 0, **kw)


@pytest.mark.parametrize("pose", [("0.6", 0, 0), (0.6, 1j, 0), (0.6, 0, True), (0.6, None, 0),
                                  (0.6, [0.1, "a"], 0)])
def test_bad_pose_types(pose):
    with pytest.raises(InputError, match="pose"):
        stiffness(Design(), *pose)


def test_no_runtime_warnings_on_bad_input():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", PmStiffWarning)
        for args in ((Design(), 1e-5, 0, 0), (Design(l1=0.5, l2=0.4), 0.3, 0, GAMMA0)):
            for method in ("analytic", "pinocchio"):
                res = evaluate(*args, method=method, on_unreachable="nan", on_singular="nan")
                assert not res.valid.any()
                assert (np.isnan(res.K_M).all())


def test_small_batches_match_the_compiled_kernel_including_near_singular():
    """The numpy path (< SMALL_BATCH poses) and the kernel agree on validity and values."""
    d = Design()
    from scipy.optimize import brentq
    b_sing = brentq(lambda b: d.l**2 - (0.6 * np.tan(b) + d.l3 * np.cos(b) - d.l4)**2, -0.8, -0.6)
    rng = np.random.default_rng(3)
    z = np.r_[rng.uniform(0.4, 0.8, 300), np.full(6, 0.6), np.geomspace(1e-6, 1e-2, 20)]
    b = np.r_[rng.uniform(-0.75, 0.75, 300), b_sing + np.array([0, 1e-12, -1e-12, 1e-6, -1e-6, 1e-3]),
              np.zeros(20)]
    g = np.r_[rng.uniform(-0.75, 0.75, 300), np.zeros(6), np.zeros(20)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmStiffWarning)
        big = stiffness(d, z, b, g, on_invalid="nan")                          # compiled
        small = np.array([stiffness(d, *p, on_invalid="nan") for p in zip(z, b, g)])   # numpy
    ok_big, ok_small = np.isfinite(big).all((1, 2)), np.isfinite(small).all((1, 2))
    assert (ok_big == ok_small).all()
    # Near the PRU singularity: 3 singular, 1 out of reach; cond ∝ 1/z² crosses 1e10 at z ≈ 3.5e-5 m.
    assert (~ok_big[300:306]).tolist() == [True, True, True, False, True, False]
    assert (~ok_big[306:]).tolist() == [True] * 8 + [False] * 12
    assert 150 < ok_big[:300].sum() < 300
    assert np.abs(big[ok_big] - small[ok_big]).max() <= 1e-10 * np.abs(small[ok_big]).max()
    w = rng.normal(size=6) * 100
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PmStiffWarning)
        kb = stiffness_index(d, z[:306], b[:306], g[:306], w, on_invalid="nan")
        ks = np.array([stiffness_index(d, *p, w, on_invalid="nan") for p in zip(z[:306], b[:306], g[:306])])
    assert (np.isfinite(kb) == np.isfinite(ks)).all()
    assert np.allclose(kb[np.isfinite(kb)], ks[np.isfinite(ks)], rtol=1e-10, atol=0)


@pytest.mark.fe
def test_fea_takes_a_manipulator():
    from tests.support import require_module
    require_module("openseespy.opensees", "pip install 'pmstiff[fea]'")
    from pmstiff import fea
    w = np.array([100.0, -50, 20, 5, 1, -2])
    with pytest.warns(DeprecationWarning, match=r"use manip\.design"):
        a = fea.deformation(Manipulator(), 0.6, 0.2, 0.1, w, elements=1)
    b = fea.deformation(Design(), 0.6, 0.2, 0.1, w, elements=1)
    assert np.array_equal(a, b)
    assert np.allclose(a, deformation(Design(), 0.6, 0.2, 0.1, w), rtol=1e-4, atol=0)
    with pytest.raises(InputError, match="broadcastable"):
        fea.deformation(Design(), [0.6, 0.6, 0.6], 0, 0, np.ones((2, 6)))
    with pytest.raises(InputError, match="expected a pmstiff.Design"):
        fea.deformation(None, 0.6, 0, 0, w)
