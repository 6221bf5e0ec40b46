"""A machine pmstiff does not ship, from docs/format.md alone: a planar 3-RPR, checked against its
closed form in plane, and its singular pose (legs through the centre) refused on every path."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from pmstiff import ConvergenceError, Mechanism, PmStiffWarning, SingularPoseError
from pmstiff.cli.entry import main
from tests.support import planar_rpr, requires_opensees

PLANE = [0, 1, 5]                                  # x, y, rz of K_M


@pytest.fixture(scope="module")
def rpr(tmp_path_factory):
    return Mechanism.load(planar_rpr.write(tmp_path_factory.mktemp("rpr")))


@pytest.mark.parametrize("pose", [(0.0, 0.0, 0.0), (0.08, -0.05, 0.2), (-0.12, 0.1, -0.35), (0.02, 0.11, 0.44)])
def test_in_plane_stiffness_is_the_two_force_member_closed_form(rpr, pose):
    x, y, rz = pose
    q = rpr.assemble(task={"x": x, "y": y, "rz": rz})
    ref = planar_rpr.in_plane_stiffness(x, y, rz)
    for method in ("energy", "limbs"):
        K = rpr.stiffness(q, method=method)
        assert np.abs(K[np.ix_(PLANE, PLANE)] - ref).max() <= 1e-11 * np.abs(ref).max(), method
    assert rpr.mobility(q).free == 3 and rpr.mobility(q).locked == 0


@requires_opensees
def test_the_singular_pose_is_refused_by_engine_fe_and_cli(rpr, tmp_path, capsys):
    import pmstiff.fea
    q = rpr.assemble(task={"x": 0.0, "y": 0.0, "rz": np.radians(-60.0)})   # every leg through the centre
    assert rpr.mobility(q).locked > 0
    with pytest.raises(SingularPoseError, match="keeps a mobility") as engine:
        rpr.stiffness(q)
    assert "of the batch" not in str(engine.value)
    with pytest.raises(SingularPoseError, match="planar 3-RPR: this configuration: the locked mechanism keeps"):
        pmstiff.fea.deformation(rpr, q, np.ones(6))
    with pytest.raises(SingularPoseError, match="configuration 1 of the batch"):
        pmstiff.fea.deformation(rpr, np.stack([rpr.home, q]), np.ones(6))
    yaml = planar_rpr.write(tmp_path)
    assert main(["deform", "--machine", str(yaml), "--task", "x=0,y=0,rz=-60", "--wrench", "1,0,0,0,0,0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--task x=0,y=0,rz=-60 (mm, deg) is a singular pose" in err[0]


def test_submodules_are_attributes_of_the_package():
    src = Path(__file__).resolve().parents[2] / "src"
    out = subprocess.run([sys.executable, "-c", "import pmstiff; print(pmstiff.fea.deformation.__name__, "
                          "pmstiff.gallery.names()[0]); pmstiff.nothing"], capture_output=True, text=True,
                         env={"PYTHONPATH": str(src), "PATH": "/usr/bin:/bin"})
    assert out.stdout.split() == ["deformation", "2upr-2pru"]
    assert "AttributeError: module 'pmstiff' has no attribute 'nothing'" in out.stderr


def test_task_coordinates_that_do_not_fix_the_platform_warn_once(tmp_path):
    """[x, y, z] on the planar 3-RPR: the loops hold z, and rz is set by nothing (the assembly returned some rz,
    without a word). The first task assembly says both, once; the machine's own [x, y, rz] says nothing."""
    path = planar_rpr.write(tmp_path)
    path.write_text(path.read_text().replace("coordinates: [x, y, rz]", "coordinates: [x, y, z]"))
    m = Mechanism.load(path)
    with pytest.warns(PmStiffWarning, match=r"\['x', 'y', 'z'\] do not fix the platform at home: the loops hold z "
                                            r"fixed and they leave 1 of the platform's 3 degrees of freedom unfixed"):
        m.assemble(task={"x": 0.01, "y": 0.0, "z": 0.0})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m.assemble(task={"x": 0.02, "y": 0.0, "z": 0.0})                      # once per mechanism
        (tmp_path / "good").mkdir()
        good = Mechanism.load(planar_rpr.write(tmp_path / "good"))
        good.assemble(task={"x": 0.01, "y": 0.0, "rz": 0.0})


def test_welds_on_a_geometry_off_the_plane_say_why_the_loops_stay_open(tmp_path):
    """A pin 1e-10 m out of the plane: the 6d welds cannot close to 1e-12; the error says the rows are dependent
    (the welds over-constrain the machine) and points to the planar geometry."""
    path = planar_rpr.write(tmp_path)
    urdf = path.with_suffix(".urdf")
    text = urdf.read_text()
    i = text.index(' 0" rpy="0 0 ', text.index('name="leg2_r"'))
    urdf.write_text(text[:i] + ' 1e-10" rpy="0 0 ' + text[i + len(' 0" rpy="0 0 '):])
    with pytest.raises(ConvergenceError, match=r"closure residual 1e-10 .*the rows are dependent there \(rank \d+ "
                                               r"of 12\): an overconstrained machine .*exactly planar"):
        assert Mechanism.load(path).home is None          # never reached: home raises
