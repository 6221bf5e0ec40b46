"""0.4's calling convention (q first, the load, then keyword-only options) and the shims that keep 0.3's
spellings working for one release with a DeprecationWarning naming the new one (pmstiff.deprecation)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from pmstiff import Mechanism, gallery
from pmstiff.deprecation import MOVED

W = np.array([10.0, -20.0, -1000.0, 5.0, 0.0, 2.0])


@pytest.fixture(scope="module")
def rps():
    return gallery.build("3-rps")


def test_options_by_position_still_work_and_say_the_keyword(rps):
    q = rps.home
    with pytest.warns(DeprecationWarning, match=r"on_invalid, method by position .* use stiffness\(\.\.\., "
                                                 r"on_invalid=\.\.\., method=\.\.\.\)"):
        K_old = rps.stiffness(q, "raise", "energy")
    np.testing.assert_array_equal(K_old, rps.stiffness(q, method="energy", on_invalid="raise"))
    with pytest.warns(DeprecationWarning, match="gravity by position"):
        D_old = rps.deformation(q, W, "raise", "auto", (0.0, 0.0, -9.81))
    np.testing.assert_array_equal(D_old, rps.deformation(q, W, gravity=(0.0, 0.0, -9.81)))
    with pytest.warns(DeprecationWarning, match="gravity, steps, elements by position"):
        eq_old = rps.equilibrium(q, W, None, 2, 1)
    eq = rps.equilibrium(q, W, steps=2, elements=1)
    np.testing.assert_array_equal(eq_old.D, eq.D)
    with pytest.warns(DeprecationWarning, match="gravity by position"):
        rps.solve(q, W, None)


def test_the_shim_refuses_more_options_than_0_3_had_and_keeps_warnings_at_the_caller(rps):
    with pytest.raises(TypeError, match=r"stiffness\(\) takes at most 2 options by position"):
        rps.stiffness(rps.home, "raise", "energy", "o")
    # the method's own warnings still name the caller's line, with or without the shim's
    with pytest.warns(Warning) as caught:
        rps.deformation(rps.home, W, "raise", "auto", (0.0, 0.0, -9810.0))
    assert {w.filename for w in caught} == {__file__}
    assert {w.category.__name__ for w in caught} == {"DeprecationWarning", "PmStiffWarning"}


def test_one_keyword_order_everywhere():
    import inspect
    order = ("method", "on_invalid", "gravity", "elements", "at")
    for name in ("stiffness", "compliance", "deformation", "stiffness_index", "solve", "equilibrium",
                 "tangent_stiffness", "path_error", "modes"):
        params = inspect.signature(inspect.unwrap(getattr(Mechanism, name))).parameters.values()
        kw = [p.name for p in params if p.kind is p.KEYWORD_ONLY and p.name in order]
        assert kw == sorted(kw, key=order.index), (name, kw)
        assert not [p.name for p in params if p.kind is not p.KEYWORD_ONLY and p.name in order], name


def test_load_takes_the_yaml_first(tmp_path):
    urdf, yaml = gallery.write("3-rps", tmp_path)
    a = Mechanism.load(yaml)
    b = Mechanism.load(yaml, urdf=urdf)
    with pytest.warns(DeprecationWarning, match=r"Mechanism.load\(urdf, yaml\) is deprecated .* use "
                                                 r"Mechanism.load\('.*3-rps.yaml', urdf='.*3-rps.urdf'\)"):
        c = Mechanism.load(urdf, yaml)
    for m in (b, c):
        np.testing.assert_array_equal(m.stiffness(m.home), a.stiffness(a.home))


def test_renamed_attributes_and_the_q_first_placement(rps):
    with pytest.warns(DeprecationWarning, match="joint_compliances .* use Mechanism.joint_stiffness"):
        old = rps.joint_compliances
    assert old.keys() == rps.joint_stiffness.keys()
    with pytest.warns(DeprecationWarning, match=r"placement\(frame, q\) .* use placement\(q, frame\)"):
        M_old = rps.placement("platform", rps.home)
    np.testing.assert_array_equal(M_old.homogeneous, rps.placement(rps.home, "platform").homogeneous)


@pytest.mark.parametrize("old", sorted(MOVED))
def test_a_0_3_module_path_still_imports_and_names_its_new_home(old):
    """Every module that 0.4 moved (core's flat modules into subpackages, and the renamed fea and paper
    machine modules): the 0.3 path still gives the same objects, after one DeprecationWarning naming the
    new path. Where a 0.4 package took the old module's name, its names resolve from the package."""
    import importlib
    import sys
    new = importlib.import_module(f"pmstiff.{MOVED[old]}")
    public = sorted(n for n in vars(new) if not n.startswith("_") and getattr(vars(new)[n], "__module__", None)
                    == new.__name__)
    assert public, new.__name__
    name = public[0]
    if hasattr(sys.modules.get(f"pmstiff.{old}"), "__path__"):                                   # a 0.4 package of that name: forget a name it handed out
        vars(sys.modules[f"pmstiff.{old}"]).pop(name, None)
    else:
        sys.modules.pop(f"pmstiff.{old}", None)
    with pytest.warns(DeprecationWarning, match=rf"pmstiff\.{re.escape(old)}\b.* use pmstiff\.{re.escape(MOVED[old])}"):
        module = importlib.import_module(f"pmstiff.{old}")
        got = getattr(module, name)
    assert got is getattr(new, name)


def test_the_moved_module_warning_points_at_the_import_line(tmp_path):
    """The warning names the user's file and line (not the import system's), so Python's default filter
    shows it in a user's script."""
    import subprocess
    import sys
    script = tmp_path / "old_user.py"
    script.write_text("import warnings\nwarnings.simplefilter('always')\nfrom pmstiff.core.milling import Cut\n")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, check=True)
    assert f"{script}:3: DeprecationWarning: the module pmstiff.core.milling" in out.stderr


def test_the_mechanism_shows_its_api_and_holds_its_linkage(rps):
    """Mechanism holds a Linkage (as Pinocchio pairs Model and Data) instead of being one: the layout the
    algorithms read is on ``m.linkage`` only, and the kinematics a user asks for answer on both."""
    from pmstiff.core.kinematics.linkage import Linkage
    from pmstiff.core.mechanism import KINEMATICS
    public = {n for n in dir(rps) if not n.startswith("_")}
    layout = {"kin_frames", "closure_index", "support_mask", "tree_layout", "frame_batch", "v_scale", "unit_blocks",
              "actuator_v", "task_index", "start", "data"}
    assert isinstance(rps.linkage, Linkage) and not isinstance(rps, Linkage)
    assert not public & layout and layout <= set(dir(rps.linkage))
    assert set(KINEMATICS) <= public and {"assemble", "placement", "home", "model", "mobility"} <= set(KINEMATICS)
    np.testing.assert_array_equal(rps.home, rps.linkage.home)
    assert rps.assemble == rps.linkage.assemble and rps.model is rps.linkage.model
    assert "Close the loops" in Mechanism.assemble.__doc__          # the linkage's docs, on the mechanism
