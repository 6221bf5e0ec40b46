"""Headless-Chromium stills of the meshcat scene: pictures of what the scene says."""

from __future__ import annotations

import numpy as np
import pytest

from tests.support import require_binary
from tests.support.viewer import CASE3, HINT, POSE3, _expected_platform_joints

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def manip():
    from pmstiff.machines.upr_pru.model import Manipulator
    return Manipulator()


# -- stills (headless Chromium) -----------------------------------------------------------
@pytest.fixture(scope="module")
def renders(manip, tmp_path_factory):
    import meshcat
    from PIL import Image

    from pmstiff.view import paper as viewer
    require_binary("chromium", HINT)
    tmp = tmp_path_factory.mktemp("stills")
    server = viewer.Server()
    try:
        vis = meshcat.Visualizer(zmq_url=server.zmq_url)
        (tmp / "empty.html").write_text(vis.static_html())
        vis.window.zmq_socket.close(linger=0)
    finally:
        server.close()
    viewer.render_png(tmp / "empty.html", tmp / "empty.png")
    with viewer.show(manip, POSE3, CASE3["wrench"], 2000.0) as v:
        v.save(tmp / "s2000.html", controls=False)
        camera, shape = v.info["camera"], v.info["shape"]
    viewer.render_png(tmp / "s2000.html", tmp / "s2000.png")
    viewer.still(manip, POSE3, CASE3["wrench"], 0.0, tmp / "s0.png")
    img = {k: np.asarray(Image.open(tmp / f"{k}.png").convert("RGB"), dtype=int)
           for k in ("empty", "s0", "s2000")}
    return img, camera, shape


def test_still_is_a_picture_of_the_scene(renders):
    img, _, _ = renders
    for key in ("s0", "s2000"):
        assert img[key].shape == (600, 800, 3)
        assert len(np.unique(img[key].reshape(-1, 3), axis=0)) > 200      # not one colour
        changed = (np.abs(img[key] - img["empty"]).sum(-1) > 30).mean()
        assert changed > 0.05, f"{key}: only {changed:.1%} of the pixels differ from the empty scene"


def test_scale_moves_the_platform_in_the_picture(renders, manip):
    img, camera, _ = renders
    from pmstiff.view import paper as viewer
    A, _, o = manip.link_endpoints(*POSE3)
    px = viewer.project(camera, np.vstack([A, o]))                    # the platform's corners
    c0, r0 = np.floor(px.min(0)).astype(int)
    c1, r1 = np.ceil(px.max(0)).astype(int)
    assert 0 <= c0 < c1 <= 800 and 0 <= r0 < r1 <= 600 and (c1 - c0) * (r1 - r0) > 2000
    diff = np.abs(img["s2000"] - img["s0"]).sum(-1) > 30
    inside = diff[r0:r1, c0:c1].mean()
    assert inside > 0.15, f"only {inside:.1%} of the platform region changed with the scale"
    assert diff[520:, 680:].mean() == 0.0                             # background corner: same camera


def test_still_shows_limbs_meeting_the_deformed_platform(renders, manip):
    """In Chromium's picture, each limb's drawn end (= its platform joint on the deformed
    platform) is covered by the red beam or the orange joint, where the scale moved it."""
    from pmstiff.view import paper as viewer
    img, camera, shape = renders
    target, magnified = _expected_platform_joints(manip, POSE3, CASE3["wrench"], 2000.0)
    tips = np.array([shape.members1[name][-1] for name in ("upr1", "upr2", "pru3", "pru4")])
    np.testing.assert_allclose(tips, target, rtol=0, atol=1e-6 * magnified.min())
    A, _, _ = manip.link_endpoints(*POSE3)
    px = np.round(viewer.project(camera, target)).astype(int)
    moved = np.linalg.norm(viewer.project(camera, A) - viewer.project(camera, target), axis=-1)
    assert moved.min() > 5                                               # visibly moved, in pixels
    for c, r in px:
        patch = img["s2000"][r - 1:r + 2, c - 1:c + 2].reshape(-1, 3)
        warm = (patch[:, 0] > patch[:, 1] + 20) & (patch[:, 0] > patch[:, 2] + 20)     # background: grey-blue
        assert warm.mean() > 0.5, (c, r, patch)
        empty = img["empty"][r - 1:r + 2, c - 1:c + 2].reshape(-1, 3)
        assert not ((empty[:, 0] > empty[:, 1] + 20) & (empty[:, 0] > empty[:, 2] + 20)).any()


def test_report_section_embeds_the_still(manip, tmp_path, renders):
    from PIL import Image

    from pmstiff.report.views import report_section
    sec = report_section(manip, tmp_path)
    assert sec.files == [tmp_path.resolve() / "viewer_case3.png"]
    assert Image.open(sec.files[0]).size == (800, 600)
    assert "![deformed pose, case 3](viewer_case3.png)" in sec.lines
    assert "z = 600 mm, β = 30°, γ = 30°" in sec.lines[0]


def test_report_section_without_chromium(manip, tmp_path, monkeypatch):
    from pmstiff.report.views import report_section
    from pmstiff.view import paper as viewer
    monkeypatch.setenv("PATH", str(tmp_path))                          # no browser on PATH
    monkeypatch.delenv("PMSTIFF_CHROMIUM", raising=False)
    sec = report_section(manip, tmp_path)
    assert sec.files == [] and "apt-get install" in sec.lines[0] and not list(tmp_path.glob("*.png"))
    with pytest.raises(viewer.BrowserNotFoundError, match="chromium"):
        viewer.still(manip, POSE3, CASE3["wrench"], png_path=tmp_path / "x.png")
