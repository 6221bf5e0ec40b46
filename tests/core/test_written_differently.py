"""One machine, two descriptions: the gallery's 3-RPS and the same machine as a user might write it.

The user's files flip a revolute axis (−x), a prismatic axis (−z, its limits and home value negated) and
one revolute of the passive spherical group (−y), turn a leg's tip frame (a fixed joint) by an arbitrary
rotation (the 3d closure there takes its position only), and list the YAML's keys in another order.
The joint values change sign where an axis flips; every physical answer at the same task pose must not
change: the assembled platform, K_M by both methods (a batch, so on the compiled pass), the deflection
under a load and under the machine's weight, and the natural frequencies.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
import yaml

from pmstiff import Mechanism
from pmstiff.machines import gallery

W = np.array([100.0, -50.0, -1000.0, 10.0, 5.0, -3.0])
G = (0.0, 0.0, -9.81)


def _edit_joint(text: str, joint: str, axis: str | None = None, rpy: str | None = None) -> str:
    i = text.index(f'<joint name="{joint}"')
    j = text.index("</joint>", i)
    block = text[i:j]
    if axis is not None:
        block = re.sub(r'<axis xyz="[^"]*"/>', f'<axis xyz="{axis}"/>', block)
        if 'type="prismatic"' in block:
            lo, hi = re.search(r'lower="([^"]*)" upper="([^"]*)"', block).groups()
            block = block.replace(f'lower="{lo}" upper="{hi}"', f'lower="{-float(hi)!r}" upper="{-float(lo)!r}"')
    if rpy is not None:
        block = re.sub(r'rpy="[^"]*"', f'rpy="{rpy}"', block)
    return text[:i] + block + text[j:]


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rps")
    gallery.write("3-rps", folder)
    urdf = (folder / "3-rps.urdf").read_text(encoding="utf-8")
    urdf = _edit_joint(urdf, "leg1_r", axis="-1.0 0.0 0.0")
    urdf = _edit_joint(urdf, "leg3_p", axis="0.0 0.0 -1.0")
    urdf = _edit_joint(urdf, "leg1_s2", axis="0.0 -1.0 0.0")
    urdf = _edit_joint(urdf, "leg2_tip_joint", rpy="0.3 -0.2 0.5")
    (folder / "user.urdf").write_text(urdf, encoding="utf-8")
    d = yaml.safe_load((folder / "3-rps.yaml").read_text(encoding="utf-8"))
    d["urdf"] = "user.urdf"
    d["home"]["leg3_p"] = -d["home"]["leg3_p"]
    d = {k: d[k] for k in reversed(list(d))}
    (folder / "user.yaml").write_text(yaml.safe_dump(d, sort_keys=False), encoding="utf-8")
    return gallery.build("3-rps"), Mechanism.load(folder / "user.yaml")


def _task(n: int = 200) -> dict:
    rng = np.random.default_rng(3)
    return {"z": 0.62 + 0.05 * rng.random(n), "rx": np.radians(10.0) * (rng.random(n) - 0.5),
            "ry": np.radians(10.0) * (rng.random(n) - 0.5)}


def test_the_joint_values_change_sign_where_an_axis_flips(pair):
    a, b = pair
    qa, qb = a.assemble(task={c: v[0] for c, v in _task().items()}), b.assemble(task={c: v[0] for c, v in _task().items()})
    for joint in ("leg1_r", "leg3_p", "leg1_s2"):
        i = a.model.joints[a.model.getJointId(joint)].idx_q
        assert abs(qa[i]) > 1e-3 and qb[i] == pytest.approx(-qa[i], rel=1e-9), joint
    i = a.model.joints[a.model.getJointId("leg2_p")].idx_q
    assert qb[i] == pytest.approx(qa[i], rel=1e-12)
    for frame in ("platform", "leg2_lower", "leg3_upper"):
        np.testing.assert_allclose(b.placement(qb, frame).translation, a.placement(qa, frame).translation, atol=1e-12)


@pytest.mark.parametrize("method", ["energy", "limbs"])
def test_stiffness_of_a_batch_does_not_change(pair, method):
    a, b = pair
    Qa, Qb = a.assemble(task=_task(), on_invalid="nan"), b.assemble(task=_task(), on_invalid="nan")
    assert not np.isnan(Qa).any() and not np.isnan(Qb).any()
    Ka, Kb = a.stiffness(Qa, method=method), b.stiffness(Qb, method=method)
    assert np.abs(Ka - Kb).max() <= 1e-11 * np.abs(Ka).max()
    np.testing.assert_allclose(b.stiffness_index(Qb, W), a.stiffness_index(Qa, W), rtol=1e-11)


def test_deflections_and_frequencies_do_not_change(pair):
    a, b = pair
    pose = {c: v[1] for c, v in _task().items()}
    qa, qb = a.assemble(task=pose), b.assemble(task=pose)
    Da, Db = a.deformation(qa, W), b.deformation(qb, W)
    assert np.abs(Da).max() > 1e-6 and np.abs(Da - Db).max() <= 1e-12 * np.abs(Da).max()
    Ga, Gb = a.deformation(qa, np.zeros(6), gravity=G), b.deformation(qb, np.zeros(6), gravity=G)
    assert np.abs(Ga).max() > 1e-8 and np.abs(Ga - Gb).max() <= 1e-9 * np.abs(Ga).max()
    np.testing.assert_allclose(b.modes(qb, 4).frequencies, a.modes(qa, 4).frequencies, rtol=1e-8)
