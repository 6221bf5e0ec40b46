"""A sweep of bad input: every command and option class ends in exit 2 with one error line
(or exit 0 with finite output), and the API raises the PmStiffError family, never a
numpy/OS error, a silent NaN or an all-NaN matrix."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from pmstiff import (Design, DesignError, InputError, Manipulator, PmStiffError, SingularPoseError,
                     UnreachablePoseError)
from pmstiff.cli import main
from pmstiff.core.conditioning import SINGULAR_CONDITION, balanced_condition
from pmstiff.errors import PmStiffWarning
from pmstiff.machines.upr_pru import stiffness as st
from pmstiff.machines.upr_pru.stiffness import (SMALL_BATCH, deformation, evaluate, stiffness,
                                                stiffness_index)

POSE = ["--z", "600", "--beta", "10", "--gamma", "5"]
W = ["--wrench", "100,100,100,100,100,100"]
GAMMA0 = np.arcsin(0.6)        # Design(l1=0.5, l2=0.4) at z = 0.3, beta = 0: A1 on B1


@pytest.fixture
def files(tmp_path, monkeypatch):
    """A working folder with the awkward paths of the sweep."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "f").write_text("a file\n")
    (tmp_path / "DIR.png").mkdir()
    (tmp_path / "DIR.html").mkdir()
    (tmp_path / "somedir").mkdir()
    (tmp_path / "bad.toml").write_text("l1 = = 3\n")
    (tmp_path / "binary.toml").write_bytes(b"\xff\xfe\x00garbage")
    (tmp_path / "huge.toml").write_text("l1 = 1e308\n")
    (tmp_path / "tiny.toml").write_text("l1 = 1e-300\nl2 = 1e-300\n")
    (tmp_path / "bool.toml").write_text("l1 = true\n")
    (tmp_path / "text.toml").write_text('l1 = "x"\n')
    (tmp_path / "unknown.toml").write_text("length = 1.0\n")
    (tmp_path / "nan.toml").write_text("E = nan\n")
    Design(l1=0.5, l2=0.4).to_toml(tmp_path / "collapse.toml")
    (tmp_path / "designs.toml").write_text('[[design]]\nname = "a"\n\n[[design]]\nl = 0.62\n')
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    yield tmp_path
    ro.chmod(0o755)


# Root ignores permission bits; /proc refuses new files to everyone.
READ_ONLY = "ro/x.png" if os.geteuid() != 0 else "/proc/x.png"

BAD = [
    # pose values and singular / unreachable poses (deform)
    (["deform", "--z", "0.01", "--beta", "0", "--gamma", "0", *W], "singular"),
    (["deform", "--z", "1e308", "--beta", "0", "--gamma", "0", *W], "z <= 1e+06 mm"),
    (["deform", "--z", "1e200", "--beta", "0", "--gamma", "0", *W], "z = 1e+200 mm"),
    (["deform", "--z", "nan", "--beta", "0", "--gamma", "0", *W], "finite"),
    (["deform", "--z", "inf", "--beta", "0", "--gamma", "0", *W], "finite"),
    (["deform", "--z", "abc", "--beta", "0", "--gamma", "0", *W], "expected a number"),
    (["deform", "--z", "-1", "--beta", "0", "--gamma", "0", *W], "z > 0"),
    (["deform", "--z", "0", "--beta", "0", "--gamma", "0", *W], "z > 0"),
    (["deform", "--z", "600", "--beta", "90", "--gamma", "0", *W],
     "beta = 90 deg: expected |beta| < 90 deg"),
    (["deform", "--z", "600", "--beta", "0", "--gamma", "-95", *W], "gamma = -95 deg"),
    (["deform", "--z", "750", "--beta", "40", "--gamma", "0", *W], "limb 3 (PRU)"),
    (["deform", "--z", "600", "--beta", "39.98750881246467", "--gamma", "0", *W], "parallel to x"),
    (["deform", "--design", "collapse.toml", "--z", "300", "--beta", "0", "--gamma", "36.87", *W],
     "limb 1 (UPR)"),
    (["deform", "--design", "collapse.toml", "--z", "300", "--beta", "0", "--gamma", "36.87", *W,
      "--method", "pinocchio"], "limb 1 (UPR)"),
    (["deform", *POSE, *W, "--method", "fem"], "invalid choice"),
    (["deform", "--z", "600"], "required"),
    # wrenches
    (["deform", *POSE, "--wrench", "1e-300,0,0,0,0,0", "--json"], "Fx = 1e-300 N"),
    (["deform", *POSE, "--wrench", "1e308,1e308,1e308,1e308,1e308,1e308"], "1e+100"),
    (["deform", *POSE, "--wrench", "0,0,0,0,0,0"], "non-zero"),
    (["deform", *POSE, "--wrench", "1,2,3"], "six comma-separated"),
    (["deform", *POSE, "--wrench", "a,b,c,d,e,f"], "six comma-separated"),
    (["deform", *POSE, "--wrench", "1,1,1,1,1,nan"], "six comma-separated"),
    (["deform", *POSE, "--wrench", "1j,0,0,0,0,0"], "six comma-separated"),
    (["deform", *POSE, "--wrench", ""], "six comma-separated"),
    # design files
    (["deform", "--design", "somedir", *POSE, *W], "is a folder"),
    (["deform", "--design", "missing.toml", *POSE, *W], "does not exist"),
    (["deform", "--design", "bad.toml", *POSE, *W], "not valid TOML"),
    (["deform", "--design", "binary.toml", *POSE, *W], "not valid TOML"),
    (["deform", "--design", "huge.toml", *POSE, *W], "'l1' = 1e+308 m"),
    (["deform", "--design", "tiny.toml", *POSE, *W], "'l1' = 1e-300 m"),
    (["deform", "--design", "bool.toml", *POSE, *W], "'l1' = True"),
    (["deform", "--design", "text.toml", *POSE, *W], "'l1' = 'x'"),
    (["deform", "--design", "unknown.toml", *POSE, *W], "unknown field"),
    (["deform", "--design", "nan.toml", *POSE, *W], "'E' = nan"),
    (["deform", "--design", "", *POSE, *W], None),
    # map: options and output files
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "DIR.png"], "is a folder"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", ""], "expected a file name"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "noext"], "no extension"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "a.xyz"], "unknown extension '.xyz'"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "f/x.png"], "'f' is a file, not a folder"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "f/g/x.png"], "'f' is a file, not a folder"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "nowhere/x.png"], "does not exist"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", "/proc/x.png"], "cannot write"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--out", READ_ONLY], "cannot write"),
    (["map", "--z", "600", "--wrench", "1e-300,0,0,0,0,0", "--out", "m.png"], "1e-300"),
    (["map", "--z", "600", "--wrench", "1e308,0,0,0,0,0", "--out", "m.png"], "1e+308"),
    (["map", "--z", "1e308", "--wrench", "1,0,0,0,0,0", "--out", "m.png"], "z <= 1e+06 mm"),
    (["map", "--z", "nan", "--wrench", "1,0,0,0,0,0", "--out", "m.png"], "finite"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--step", "0", "--out", "m.png"], "> 0"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--step", "-1", "--out", "m.png"], "> 0"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--limit", "nan", "--out", "m.png"], "finite"),
    (["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--design", "tiny.toml", "--out", "m.png"],
     "'l1' = 1e-300 m"),
    # urdf and report output folders
    (["urdf", "--out", "f"], "is a file"),
    (["urdf", "--out", "f/sub"], "'f' is a file, not a folder"),
    (["urdf", "--out", ""], "expected a folder"),
    (["urdf", "--out", "/proc/x"], "cannot write"),
    (["urdf", "--design", "somedir"], "is a folder"),
    (["urdf", "--design", "huge.toml"], "'l1' = 1e+308 m"),
    (["report", "--out", "f"], "is a file"),
    (["report", "--out", ""], "expected a folder"),
    (["report", "--out", "/proc/x"], "cannot write"),
    (["report", "--design", "somedir", "--out", "rep"], "is a folder"),
    (["report", "--design", "tiny.toml", "--out", "rep"], "'l1' = 1e-300 m"),
    # validate options (checked before OpenSees starts)
    (["validate", "--poses", "1", "--seed", "-1"], "--seed"),
    (["validate", "--poses", "0"], "--poses"),
    (["validate", "--poses", "-3"], "--poses"),
    (["validate", "--poses", "1.5"], "whole number"),
    (["validate", "--poses", "abc"], "whole number"),
    (["validate", "--seed", "x"], "whole number"),
    (["validate", "--design", "somedir"], "is a folder"),
    # view output page
    (["view", *POSE, "--html", "a.xyz"], "unknown extension"),
    (["view", *POSE, "--html", ""], "expected a file name"),
    (["view", *POSE, "--html", "DIR.html"], "is a folder"),
    (["view", *POSE, "--html", "f/x.html"], "'f' is a file, not a folder"),
    (["view", "--design", "somedir", *POSE, "--html", "v.html"], "is a folder"),
    (["view", "--z", "0.01", "--beta", "0", "--gamma", "0", "--html", "v.html"], "singular"),
    # commands of other modules: their output paths are checked the same way
    (["sweep", "--designs", "designs.toml", "--out", "/proc/x.nc", "--quiet"], "cannot write"),
    (["sweep", "--designs", "designs.toml", "--out", "", "--quiet"], "expected a file name"),
    (["sweep", "--designs", "designs.toml", "--out", "DIR.png", "--quiet"], "is a folder"),
    (["sweep", "--designs", "designs.toml", "--out", "f/r.nc", "--quiet"], "'f' is a file"),
    (["sweep", "--designs", "somedir", "--out", "r.nc", "--quiet"], "somedir"),
    (["sweep", "--designs", "designs.toml", "--out", "r.nc", "--z", "nan", "--quiet"], None),
    (["optimize", "--out", "", "--quiet"], "expected a folder"),
    (["optimize", "--out", "f/x", "--quiet"], "'f' is a file, not a folder"),
    (["optimize", "--out", "opt", "--generations", "0", "--quiet"], None),
    (["check", "somedir"], None),
    (["check", "f"], None),
    # the top level
    (["frobnicate"], "invalid choice"),
    ([], "required"),
]


def run(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:           # only --help / --version exit from inside
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv, match", BAD, ids=lambda v: " ".join(v) if isinstance(v, list) else "")
def test_bad_command_line_one_line_exit_2(files, argv, match, capsys):
    before = sorted(p.name for p in files.rglob("*"))
    code, out, err = run(argv, capsys)
    assert code == 2, (out, err)
    assert err.count("\n") == 1 and err.startswith("pmstiff: error: "), err
    assert "np.float64" not in err and "Traceback" not in err and "unexpected" not in err
    if match is not None:
        assert match in err, err
    assert sorted(p.name for p in files.rglob("*")) == before          # no partial output


def test_no_numpy_repr_and_cli_units_in_messages(files, capsys):
    code, _, err = run(["deform", "--z", "750", "--beta", "40", "--gamma", "0", *W], capsys)
    assert code == 2
    assert "z = 750 mm, beta = 40 deg, gamma = 0 deg" in err and " rad" not in err


def finite_json(text):
    def refuse(name):
        raise AssertionError(f"non-finite {name} in JSON")
    return json.loads(text, parse_constant=refuse)


def test_good_command_lines_finite(files, capsys):
    code, out, err = run(["deform", *POSE, *W, "--json"], capsys)
    assert code == 0 and err == ""
    doc = finite_json(out)
    assert doc["design"]["digest"] == Design().digest()
    K = np.array(doc["K_M"]["matrix"])
    C = np.array(doc["C_M"]["matrix"])
    # C_M·K_M = I in the CLI's units (D in mm and rad), and D_M = C_M·W_M.
    assert np.allclose(C @ K, np.eye(6), atol=1e-9)
    D = np.r_[doc["deformation"]["translation_mm"], doc["deformation"]["rotation_rad"]]
    assert np.allclose(C @ np.full(6, 100.0), D, rtol=1e-10, atol=0)
    assert doc["K_M"]["block_units"] == [["N/mm", "N/rad"], ["N·m/mm", "N·m/rad"]]
    code, out, err = run(["deform", *POSE, *W], capsys)
    assert code == 0 and err == "" and "K_M (blocks" in out and "C_M (blocks" in out
    assert "nan" not in out.lower() and "inf" not in out.lower()
    code, out, err = run(["map", "--z", "600", "--wrench", "1,0,0,0,0,0", "--step", "20",
                          "--out", "m.svg", "--quiet"], capsys)
    assert code == 0 and err == "" and (files / "m.svg").read_text().lstrip().startswith("<?xml")
    assert not [p for p in files.iterdir() if p.name.startswith(".m.")]    # no temporary left


def test_warnings_are_one_line_each_after_success(files, capsys):
    with pytest.warns(PmStiffWarning):
        Design(l1=250.0).to_toml("mm.toml")
    code, out, err = run(["deform", "--design", "mm.toml", "--z", "300", "--beta", "0",
                          "--gamma", "0", "--wrench", "1,0,0,0,0,0"], capsys)
    lines = err.splitlines()
    assert code == 0 and np.isfinite([float(v) for v in out.split("dx = ")[1].split()[:1]]).all()
    assert [l.split(": ")[1] for l in lines] == ["warning", "warning"]
    assert "l1 = 250.0 m is over 100 m" in lines[0]
    assert "z = 300 mm is outside the design's z_range [450 mm, 750 mm]" in lines[1]
    # An error replaces the warnings: still one line.
    code, out, err = run(["deform", "--design", "mm.toml", "--z", "300", "--beta", "0",
                          "--gamma", "0", "--wrench", "0,0,0,0,0,0"], capsys)
    assert code == 2 and err.count("\n") == 1 and err.startswith("pmstiff: error: ")


# -- the API -------------------------------------------------------------------------------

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
                    stiffness(Manipulator(d), z, b, g, method="pinocchio")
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
    from pmstiff.machines.upr_pru import compliance, kinematics, urdf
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
    # A Manipulator is a design everywhere.
    assert np.array_equal(kinematics.assemble(Manipulator(), 0.6, 0.1, 0.2).q,
                          kinematics.assemble(Design(), 0.6, 0.1, 0.2).q)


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


def test_fea_takes_a_manipulator():
    from tests.conftest import require_module
    require_module("openseespy.opensees", "pip install 'pmstiff[fea]'")
    from pmstiff import fea
    w = np.array([100.0, -50, 20, 5, 1, -2])
    a = fea.deformation(Manipulator(), 0.6, 0.2, 0.1, w, elements=1)
    b = fea.deformation(Design(), 0.6, 0.2, 0.1, w, elements=1)
    assert np.array_equal(a, b)
    assert np.allclose(a, deformation(Design(), 0.6, 0.2, 0.1, w), rtol=1e-4, atol=0)
    with pytest.raises(InputError, match="broadcastable"):
        fea.deformation(Design(), [0.6, 0.6, 0.6], 0, 0, np.ones((2, 6)))
    with pytest.raises(InputError, match="expected a pmstiff.Design"):
        fea.deformation(None, 0.6, 0, 0, w)


# -- processes: what reaches the terminal, what gets imported -------------------------------

def _python(code: str, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          env=env, timeout=300)


def test_single_pose_deform_does_not_import_numba():
    r = _python("import sys\nfrom pmstiff.cli import main\n"
                "code = main(['deform', '--z', '600', '--beta', '30', '--gamma', '30', "
                "'--wrench', '100,100,100,100,100,100'])\n"
                "import pmstiff.machines.upr_pru.stiffness as s\n"
                "s.stiffness_index(s.Design(), [0.6] * 10, 0.1, 0.1, [1] * 6)\n"
                "print(code, sorted(m for m in sys.modules if m.split('.')[0] == 'numba'))")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert r.stdout.splitlines()[-1] == "0 []"


@pytest.mark.parametrize("argv, code, lines", [
    (["validate", "--poses", "1"], 0, 0),
    (["validate", "--poses", "0"], 2, 1),
    (["validate", "--poses", "1", "--seed", "-1"], 2, 1),
])
def test_opensees_says_nothing_on_stderr(argv, code, lines):
    from tests.conftest import require_module
    require_module("openseespy.opensees", "pip install 'pmstiff[fea]'")
    r = _python("import sys\nfrom pmstiff.cli import main\n"
                "import openseespy.opensees\n"                     # loaded even before a refusal
                "sys.exit(main(sys.argv[1:]))", *argv)
    assert r.returncode == code
    assert len(r.stderr.splitlines()) == lines, r.stderr
    assert "Process 0 Terminating" not in r.stderr and "Traceback" not in r.stderr
    if code == 0:
        assert "Finite-element check" in r.stdout
