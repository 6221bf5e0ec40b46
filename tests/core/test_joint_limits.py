"""Assembly does not enforce URDF joint limits but says so: one PmStiffWarning naming the joint, its
value and its limits, checked against the 3-RPS's closed-form inverse kinematics."""

import re
import warnings
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from pmstiff import gallery
from pmstiff.core.kinematics.cautions import warn_limits
from pmstiff.errors import PmStiffWarning
from pmstiff.machines import rps


@pytest.fixture(scope="module")
def machine():
    return gallery.build("3-rps")


def limits(m, joint):
    j = m.model.joints[m.model.getJointId(joint)]
    return m.model.lowerPositionLimit[j.idx_q], m.model.upperPositionLimit[j.idx_q]


def test_a_pose_past_the_stroke_warns_with_the_leg_and_its_closed_form_length(machine):
    pose = {"z": 1.6, "rx": 0.2, "ry": 0.0}
    lengths = rps.inverse_kinematics(rps.Params(), pose)           # closed form, m
    upper = np.array([limits(machine, f"leg{i}_p")[1] for i in (1, 2, 3)])
    assert (lengths > upper).any()
    with pytest.warns(PmStiffWarning, match="URDF limits") as got:
        q = machine.assemble(task=pose)
    assert len(got) == 1
    text = str(got[0].message)
    leg, value = re.search(r"joint (leg\d_p) at ([-0-9.e+]+) m", text).groups()
    k = int(leg[3]) - 1
    assert lengths[k] > upper[k]
    assert float(value) == pytest.approx(lengths[k], rel=1e-5)
    assert float(value) == pytest.approx(machine.actuator_values(q)[k], rel=1e-5)
    assert got[0].filename == __file__                              # points at the caller's line


def test_poses_within_the_strokes_stay_silent_and_a_batch_warns_once_with_its_count(machine):
    z = np.linspace(0.5, 1.6, 12)
    pose = {"z": z, "rx": np.zeros_like(z), "ry": np.zeros_like(z)}
    lengths = rps.inverse_kinematics(rps.Params(), pose)            # (12, 3) closed form, m
    upper = np.array([limits(machine, f"leg{i}_p")[1] for i in (1, 2, 3)])
    lower = np.array([limits(machine, f"leg{i}_p")[0] for i in (1, 2, 3)])
    outside = int(((lengths > upper) | (lengths < lower)).any(1).sum())
    assert 0 < outside < len(z)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PmStiffWarning)
        machine.assemble(task={k: v[~((lengths > upper) | (lengths < lower)).any(1)] for k, v in pose.items()})
        machine.assemble(task=machine.task_values(machine.home))
    with pytest.warns(PmStiffWarning) as got:
        machine.assemble(task=pose)
    assert len(got) == 1 and f"of {len(z)} ({outside} past a limit)" in str(got[0].message)


URDF = """<robot name="t"><link name="base"/><link name="a"/><link name="b"/><link name="c"/>
<joint name="r" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
<limit lower="-0.5" upper="0.5" effort="0" velocity="0"/></joint>
<joint name="p" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="1 0 0"/>
<limit lower="0.1" upper="0.2" effort="0" velocity="0"/></joint>
<joint name="free" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/>
<limit effort="0" velocity="0"/></joint></robot>"""


@pytest.mark.parametrize("q, joint", [((0.4, 0.15, 7.0), None),                  # within; no bounds on "free"
                                      ((0.4 + 2 * np.pi, 0.15, 0.0), None),      # another turn of 0.4 rad
                                      ((0.7, 0.15, 0.0), "r"), ((-0.4 - 2 * np.pi + 2.0, 0.15, 0.0), "r"),
                                      ((0.0, 0.25, 0.0), "p"), ((0.0, 0.05, 0.0), "p")])
def test_revolute_limits_count_every_turn_and_a_limit_without_bounds_is_none(q, joint):
    mech = SimpleNamespace(model=pin.buildModelFromXML(URDF), name="t")
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        warn_limits(mech, np.array(q))
    if joint is None:
        assert got == []
    else:
        assert len(got) == 1 and f"joint {joint} at" in str(got[0].message)
