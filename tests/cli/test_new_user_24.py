"""What a new user found in a trial of 0.3 (issue 24, item 5): one test per point, each against the API."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from pmstiff.cli import main
from pmstiff.machines import gallery
from tests.support import quiet

W = "0,0,-1000,0,0,0"


def _json(capsys, argv):
    assert main(argv + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


# -- 5.12: smaller points -------------------------------------------------------------------------------

def test_a_nan_wrench_is_named_not_finite(capsys):
    assert main(["deform", "--machine", "3-rps", "--wrench", "0,0,nan,0,0,0"]) == 2
    err = capsys.readouterr().err
    assert "Fz = nan not finite" in err and err.count("\n") == 1
    assert main(["deform", "--machine", "3-rps", "--wrench", "0,0,1,0,0"]) == 2       # still: five numbers
    assert "expected six comma-separated numbers" in capsys.readouterr().err


def test_a_negative_list_after_an_option_is_its_value(capsys):
    base = ["deform", "--machine", "3-rps", "--task", "z=650,rx=0,ry=0"]
    spaced = _json(capsys, base + ["--wrench", "-1000,0,0,0,0,0", "--gravity", "-9.81,0,0"])
    joined = _json(capsys, base + ["--wrench=-1000,0,0,0,0,0", "--gravity=-9.81,0,0"])
    assert spaced == joined and spaced["gravity_m_s2"] == [-9.81, 0.0, 0.0]
    assert spaced["wrench"]["force_N"] == [-1000.0, 0.0, 0.0]
    m = gallery.build("3-rps")
    D = m.deformation(m.home, [-1000, 0, 0, 0, 0, 0], gravity=(-9.81, 0, 0))
    assert np.allclose(spaced["deformation"]["translation_mm"], 1e3 * D[:3], rtol=1e-9, atol=0)


def test_map_help_offers_nc_only_without_machine(capsys, tmp_path):
    with pytest.raises(SystemExit):
        main(["map", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert ".nc; with --machine .png, .pdf, .svg, .csv, .npz;" in text
    # and a machine map refuses .nc before any work, as a paper map accepts it
    assert main(["map", "--machine", "3-rps", "--axes", "rx,ry", "--wrench", W, "--out", str(tmp_path / "k.nc")]) == 2
    err = capsys.readouterr().err
    assert "unknown extension '.nc', expected .png, .pdf, .svg, .csv or .npz" in err


# -- 5.3: the nonlinear difference of round-off ---------------------------------------------------------

def test_nonlinear_difference_of_round_off_prints_a_slash(capsys):
    """A vertical load on the symmetric 6-UPS at home turns nothing: its rotations are round-off."""
    argv = ["deform", "--machine", "6-ups", "--task", "x=0,y=0,z=2000,rx=0,ry=0,rz=0", "--wrench", W,
            "--nonlinear", "--elements", "1", "--steps", "1"]
    nl = _json(capsys, argv)["nonlinear"]
    m = gallery.build("6-ups")
    D = m.deformation(m.home, [0, 0, -1000, 0, 0, 0])
    assert np.abs(D[3:]).max() * m.length_scale < 1e-9 * abs(D[2])            # the rotations are round-off
    assert nl["difference_percent"][3:] == [None, None, None]
    eq = m.equilibrium(m.home, [0, 0, -1000, 0, 0, 0], steps=1, elements=1)
    assert nl["difference_percent"][2] == pytest.approx(100 * (eq.D[2] - D[2]) / abs(D[2]), abs=1e-7)    # % of δz
    assert main(argv) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("  d")]
    assert [r.split()[-1] for r in rows[3:]] == ["/", "/", "/"] and rows[2].endswith("%")


# -- 5.6: the home pose by default, a valid pose in the messages ----------------------------------------

def test_deform_and_map_default_to_home(capsys, tmp_path):
    m = gallery.build("6-ups")
    out = _json(capsys, ["deform", "--machine", "6-ups", "--wrench", W])
    D = m.deformation(m.home, [0, 0, -1000, 0, 0, 0])
    assert np.allclose(out["deformation"]["translation_mm"], 1e3 * D[:3], rtol=1e-9, atol=0)
    assert out["pose"] == {"x_mm": 0.0, "y_mm": 0.0, "z_mm": 2000.0, "rx_deg": 0.0, "ry_deg": 0.0, "rz_deg": 0.0}
    path = tmp_path / "k.csv"
    assert main(["map", "--machine", "6-ups", "--axes", "rx,ry", "--limit", "2", "--step", "2", "--wrench", W,
                 "--out", str(path)]) == 0
    assert "around the home pose (x=0,y=0,z=2000,rx=0,ry=0,rz=0)" in capsys.readouterr().out
    data = np.loadtxt(path, delimiter=",")
    centre = data[(data[:, 0] == 0) & (data[:, 1] == 0)]
    assert centre[0, 2] == pytest.approx(float(m.stiffness_index(m.home, [0, 0, -1000, 0, 0, 0])), rel=1e-9)


@pytest.mark.parametrize("name", ["6-ups", "delta", "3-rps"])
def test_the_suggested_task_is_a_regular_pose(capsys, name):
    """The example of the message assembles where it says and is not singular (x=0,y=0,z=0 is, on the 6-UPS)."""
    assert main(["deform", "--machine", name, "--task", "z=1", "--wrench", W]) == 2
    err = capsys.readouterr().err
    example = err.split("e.g. ")[1].split(" ")[0]
    m = gallery.build(name)
    out = _json(capsys, ["deform", "--machine", name, "--task", example, "--wrench", W])
    assert np.isfinite(out["kappa_per_J"]) and out["condition_K_M"] < 1e6
    assert out["pose"] == {f"{k}_{'deg' if k.startswith('r') else 'mm'}": pytest.approx(v, abs=1e-9)
                           for k, v in {k: (np.degrees(v) if k.startswith("r") else 1e3 * v)
                                        for k, v in m.task_values(m.home).items()}.items()}


# -- 5.1: the weight alone -------------------------------------------------------------------------------

@pytest.mark.parametrize("pose", [["--machine", "6-ups"], ["--z", "600", "--beta", "10", "--gamma", "0"]])
def test_self_weight_alone_prints_D_M_without_kappa(capsys, pose):
    argv = ["deform", *pose, "--wrench", "0,0,0,0,0,0", "--gravity"]
    out = _json(capsys, argv)
    if pose[0] == "--machine":
        m, q = gallery.build("6-ups"), None
        q = m.home
    else:
        from pmstiff import Design, Manipulator
        m = Manipulator(Design()).mechanism
        q = m.assemble(task={"z": 0.6, "ry": np.radians(10), "rx": 0.0})
    D = m.deformation(q, np.zeros(6), gravity=(0, 0, -9.81))
    assert np.abs(D[:3]).max() > 1e-6                                   # the weight does move the platform
    assert np.allclose(out["deformation"]["translation_mm"], 1e3 * D[:3], rtol=1e-9, atol=1e-12)
    assert np.allclose(out["deformation"]["rotation_rad"], D[3:], rtol=1e-9, atol=1e-15)
    assert out["kappa_per_J"] is None and out["gravity_m_s2"] == [0.0, 0.0, -9.81]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "kappa =" not in text and "no kappa: the wrench is zero" in text and "D_M:  dx = " in text
    # without --gravity a zero wrench is still refused, and the message says how to ask for the weight
    assert main(["deform", *pose, "--wrench", "0,0,0,0,0,0"]) == 2
    assert "add --gravity for the deflection under the machine's own weight alone" in capsys.readouterr().err


# -- 5.2: gravity on a machine with no mass --------------------------------------------------------------

def test_gravity_without_mass_prints_a_warning_line(capsys, tmp_path):
    from tests.support import machines
    urdf, yaml, _ = machines.ups6()
    (tmp_path / "m.urdf").write_text(urdf)
    (tmp_path / "m.yaml").write_text(yaml + "urdf: m.urdf\n")
    argv = ["deform", "--machine", str(tmp_path / "m.yaml"), "--wrench", W]
    assert main(argv + ["--gravity"]) == 0
    out = capsys.readouterr()
    warned = [line for line in out.err.splitlines() if line.startswith("pmstiff: warning: ")]
    assert len(warned) == 1 and "no moving mass" in warned[0]
    assert main(argv) == 0                                          # without --gravity: nothing to say
    assert quiet(capsys.readouterr().err) == ""


# -- 5.8: view --mode and a load, a scale too large -------------------------------------------------------

@pytest.mark.parametrize("pose", [["--machine", "3-rps"], ["--z", "600", "--beta", "0", "--gamma", "0"]])
def test_view_mode_refuses_a_wrench_and_says_which_modes_there_are(capsys, tmp_path, pose):
    page = tmp_path / "m.html"
    assert main(["view", *pose, "--mode", "1", "--wrench", W, "--html", str(page)]) == 2
    err = capsys.readouterr().err
    assert "view --mode animates a natural mode, which carries no load: expected no --wrench" in err
    m = gallery.build("3-rps" if pose[0] == "--machine" else "2upr-2pru")
    with pytest.raises(Exception, match=r"expected count <= \d+") as info:
        m.modes(m.home, 999)                                     # the API says how many modes there are
    n = int(re.search(r"expected count <= (\d+)", str(info.value)).group(1))
    assert len(m.modes(m.home, n).frequencies) == n
    assert main(["view", *pose, "--mode", str(n + 1), "--html", str(page)]) == 2
    err = capsys.readouterr().err
    assert f"--mode {n + 1}: " in err and f"expected a mode from 1 to {n}" in err and "count" not in err
    assert not page.exists()


def test_view_scale_too_large_warns_on_the_command_line(capsys, tmp_path, monkeypatch):
    from pmstiff.view.mechanism import LARGE_TURN
    page = tmp_path / "v.html"
    m = gallery.build("3-rps")
    sol = m.solve(m.home, [100.0] * 6)
    from pmstiff.core.loads.deformed import deformed_mechanism
    turn1 = float(np.linalg.norm(deformed_mechanism(m, m.home, np.array([100.0] * 6), 1.0, 3, solution=sol)
                                 .body_twist[:, 3:], axis=-1).max())          # the largest turn at scale 1
    for scale, warns in ((0.5 * LARGE_TURN / turn1, False), (2 * LARGE_TURN / turn1, True)):
        assert main(["view", "--machine", "3-rps", "--scale", f"{scale:.6g}", "--html", str(page)]) == 0
        err = capsys.readouterr().err
        assert ("pmstiff: warning: " in err) is warns, err
        if warns:
            assert f"the largest drawn turn is {2 * LARGE_TURN:.2g} rad" in err and "expected a smaller scale" in err
    # serving: the warning comes before the server waits for Ctrl-C, not after it
    import pmstiff.cli.view as cli_view
    seen, sleep = {}, cli_view.time.sleep

    def stop(seconds):
        if seconds != 0.5:                                       # not the serving loop's wait
            return sleep(seconds)
        seen["err"] = capsys.readouterr().err
        raise KeyboardInterrupt                                   # Ctrl-C
    monkeypatch.setattr(cli_view.time, "sleep", stop)
    assert main(["view", "--machine", "3-rps", "--scale", f"{2 * LARGE_TURN / turn1:.6g}"]) == 0
    assert "pmstiff: warning: " in seen["err"] and "pmstiff: warning: " not in capsys.readouterr().err


# -- 5.12: modes about an axis, the JSON's schema and units ---------------------------------------------

def test_modes_say_about_and_the_axis(capsys):
    from pmstiff.core.spatial.screws import direction_words, twist_words
    assert direction_words([0.722, -0.692, 0.0]) == "(0.72, −0.69, 0)" and direction_words([0, 0.999, 0.045]) == "+y"
    assert twist_words([0, 0, 0, 0.722, -0.692, 0], 1.0) == "rotation about (0.72, −0.69, 0)"
    assert twist_words([0, 0, -1, 0.0, 0.3, 0], 1.0) == "mostly translation along −z with rotation about +y"
    out = _json(capsys, ["modes", "--machine", "3-rps", "--task", "z=650,rx=5,ry=-3"])
    m = gallery.build("3-rps")
    q = m.assemble(task={"z": 0.65, "rx": np.radians(5), "ry": np.radians(-3)})
    modes = m.modes(q, 6)
    assert out["schema"] == "pmstiff.modes/1" and out["pose"] == pytest.approx({"z_mm": 650, "rx_deg": 5, "ry_deg": -3})
    kinds = set()
    for r, s in zip(out["modes"], modes.shapes):
        part = s[3:] if r["kind"] == "rotation" else s[:3]
        d = part / np.linalg.norm(part)
        d = d if d @ np.asarray(r["direction"]) > 0 else -d
        prep = "about" if r["kind"] == "rotation" else "along"
        axis = r["words"].split(f"{prep} ")[1]
        if np.abs(d).max() >= 0.996:
            assert axis == ("+" if d[np.argmax(np.abs(d))] > 0 else "−") + "xyz"[np.argmax(np.abs(d))]
        else:
            got = [float(v.replace("−", "-")) for v in axis.strip("()").split(", ")]
            assert np.allclose(got, d, atol=0.005 + 1e-12)
        kinds.add(r["words"].split(" (")[0].split(" ")[0] + " " + prep)
    assert kinds == {"rotation about", "translation along"}


# -- 5.10: the limit load in N and N·m, the mode in words ------------------------------------------------

def _vector(text: str) -> np.ndarray:
    return np.array([float(v.replace("−", "-")) for v in text.strip("()").split(", ")])


def test_a_limit_load_is_printed_in_newtons_with_its_mode_in_words(capsys):
    m = gallery.build("3-rps")
    w = 10 * np.array([2e4, -1e4, -5e4, 2e3, 1e3, 0.0])             # past the 3-RPS's limit load
    argv = ["deform", "--machine", "3-rps", "--wrench", ",".join(f"{v:g}" for v in w),
            "--nonlinear", "--elements", "1", "--steps", "5"]
    nl = _json(capsys, argv)["nonlinear"]
    eq = m.equilibrium(m.home, w, steps=5, elements=1)
    assert eq.limit and 0 < eq.load_factor < 1
    assert nl["limit_load"]["force_N"] == pytest.approx(eq.load_factor * w[:3], rel=1e-12)
    assert nl["limit_load"]["moment_Nm"] == pytest.approx(eq.load_factor * w[3:], rel=1e-12, abs=1e-12)
    assert nl["limit_mode"] == pytest.approx(eq.limit_mode.tolist(), rel=1e-12, abs=1e-12)
    assert main(argv) == 0
    text = capsys.readouterr().out
    line = next(x for x in text.splitlines() if x.startswith("  limit load F = ("))
    force = _vector(line.split("F = ")[1].split(" N,")[0])
    assert np.allclose(force, eq.load_factor * w[:3], rtol=1e-3)
    # the words: the larger part of the mode (rotation × the machine's size against translation) and both axes
    v, r = eq.limit_mode[:3], eq.limit_mode[3:] * m.length_scale
    big, small = ("rotation about ", "translation along ") if r @ r > v @ v else ("translation along ", "rotation about ")
    words = line.split("the platform's motion there: ")[1]
    assert words.startswith(f"mostly {big}") and f" with {small}" in words
    first = _vector(words.split(big)[1].split(" with")[0])
    part = eq.limit_mode[3:] if big.startswith("rotation") else eq.limit_mode[:3]
    assert np.allclose(first, part / np.linalg.norm(part), atol=0.005 + 1e-12)


def test_full_load_has_no_limit_keys(capsys):
    nl = _json(capsys, ["deform", "--machine", "3-rps", "--wrench", W, "--nonlinear", "--elements", "1",
                        "--steps", "1"])["nonlinear"]
    assert nl["load_factor"] == 1.0 and (nl["limit_load"], nl["limit_mode"], nl["limit_mode_words"]) == (None,) * 3


# -- 5.5: map --machine shows its progress ---------------------------------------------------------------

def test_map_machine_progress_bar_follows_the_rules(capsys, tmp_path):
    argv = ["map", "--machine", "3-rps", "--axes", "rx,ry", "--limit", "4", "--step", "1", "--wrench", W,
            "--out", str(tmp_path / "k.csv")]
    assert main(argv + ["--progress"]) == 0                  # stderr is not a terminal here: --progress forces it
    err = capsys.readouterr().err.replace("\r", "\n")
    assert "κ map: assembling 3-RPS" in err and "κ map: stiffness of 3-RPS" in err and "81/81" in err
    for extra in ([], ["--quiet"]):                          # not a terminal; --quiet: never
        assert main(argv + extra) == 0
        assert quiet(capsys.readouterr().err) == ""
    # the assembly's waves report every pose once, in order
    from pmstiff.core.kinematics.assembly import assemble_grid
    m = gallery.build("3-rps")
    seen = []
    centre = m.task_values(m.home)
    qs, where = assemble_grid(m.linkage, centre, ("rx", "ry"), np.radians([-2.0, 0, 2]), np.radians([-1.0, 1]),
                              on_wave=lambda done, n: seen.append((done, n)))
    assert seen[-1] == (6, 6) and all(b[0] > a[0] for a, b in zip(seen, seen[1:])) and len(qs) == 6
    ref, _ = assemble_grid(m.linkage, centre, ("rx", "ry"), np.radians([-2.0, 0, 2]), np.radians([-1.0, 1]))
    assert np.array_equal(qs, ref)                               # the callback changes nothing
