"""``pmstiff view --mode K``: the mode's motion against Pinocchio and the Rayleigh quotient, the saved
page's animation tracks against the mode shape, the command line and a headless-Chromium still."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import pmstiff.machines.gallery as gallery
from pmstiff import InputError
from pmstiff.cli import entry as cli
from pmstiff.core.modes.natural import mode_motion
from tests.support import require_binary
from tests.support.viewer import HINT, _children_running_meshcat, _frame_motion, _page_commands, _vertices

TASK = dict(z=0.6, rx=np.radians(5), ry=np.radians(10))


@pytest.fixture(scope="module")
def rps():
    m = gallery.build("3-rps")
    q = m.assemble(task=TASK)
    return m, q, m.modes(q, 3)


def test_mode_motion_is_the_mode(rps):
    """Each mode's motion: its platform twist is what Pinocchio's Jacobian·dq plus the carrying
    members' deflections give at o, and its strain energy is ω²/2 (mass-normalised shape)."""
    m, q, modes = rps
    for k in range(3):
        sol = mode_motion(m, q, modes, k)
        np.testing.assert_array_equal(sol.D, modes.shapes[k])
        v = _frame_motion(m, q, sol, m.platform_frame)
        np.testing.assert_allclose(v, modes.shapes[k][:3], rtol=0, atol=1e-9 * np.abs(modes.shapes[k][:3]).max())
        assert 2 * sol.energy == pytest.approx((2 * np.pi * modes.frequencies[k]) ** 2, rel=1e-9)
    with pytest.raises(InputError, match="mode 3: expected 0 <= k < 3"):
        mode_motion(m, q, modes, 3)


def test_saved_page_animates_the_mode_shape(rps, tmp_path):
    from pmstiff.view import modes as viewer_modes
    m, q, modes = rps
    v = viewer_modes.animate(m, q, 2, html=tmp_path / "m.html", frames=12)
    assert v.closed and _children_running_meshcat() == []
    page = (tmp_path / "m.html").read_text()
    assert f"mode 2: {modes.frequencies[1]:.5g} Hz" in page and "http://127.0.0.1" not in page
    cmds = _page_commands(tmp_path / "m.html")
    anim = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anim) == 1
    clips = {a["path"]: {t["name"]: t["keys"] for t in a["clip"]["tracks"]} for a in anim[0]["animations"]}
    s, o = v.info["s"], v.info["unit"].origin
    np.testing.assert_allclose(s, v.info["scale"] * np.sin(2 * np.pi * np.arange(13) / 12), atol=1e-15)
    # The platform's node: o + s·δ, turned by atan(s·|δθ|) about δθ, stretched by √(1 + s²|δθ|²) across it.
    delta, dtheta = modes.shapes[1][:3], modes.shapes[1][3:]
    tracks = clips["/meshcat/pmstiff/mode/platform"]
    assert [k["time"] for k in tracks[".position"]] == list(range(13))
    T = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in cmds if c["type"] == "set_transform"}
    obj = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    verts = _vertices(obj["/meshcat/pmstiff/mode/platform/mesh"])          # relative to o
    child = T["/meshcat/pmstiff/mode/platform/mesh"]
    X0 = verts + o
    moved = 0
    for sk, pos, quat, scale in zip(s, tracks[".position"], tracks[".quaternion"], tracks[".scale"]):
        d = np.array(pos["value"]) - o
        np.testing.assert_allclose(d, sk * delta, rtol=0, atol=1e-12)
        if abs(sk) > 0.1 * v.info["scale"]:
            cos = d @ delta / (np.linalg.norm(d) * np.linalg.norm(delta))
            assert cos == pytest.approx(np.sign(sk), abs=1e-12)         # along the mode shape
            moved += 1
        # The frame's pose and scale, through the mesh's node: every vertex at X + s·(δ + δθ × (X − o)).
        x, y, z, w = quat["value"]
        R = Rotation.from_quat([x, y, z, w]).as_matrix()
        M = np.eye(4)
        M[:3, :3], M[:3, 3] = R * np.array(scale["value"]), pos["value"]
        M = M @ child
        np.testing.assert_allclose(verts @ M[:3, :3].T + M[:3, 3], X0 + sk * (delta + np.cross(dtheta, X0 - o)),
                                   rtol=0, atol=1e-12)
    assert moved >= 8
    # The static (not playing) pose is the peak.
    M = T["/meshcat/pmstiff/mode/platform"] @ child
    peak = v.info["scale"]
    np.testing.assert_allclose(verts @ M[:3, :3].T + M[:3, 3], X0 + peak * (delta + np.cross(dtheta, X0 - o)),
                               rtol=0, atol=1e-12)
    # Each member's tip sphere swings by s·(Jacobian·dq + carrying deflections) of its `to` frame.
    sol = mode_motion(m, q, modes, 1)
    joints = {p: keys for p, keys in clips.items() if "/mode/joints/" in p}
    for mem in m.members:
        X = m.placement(q, mem.to_frame).translation
        u = _frame_motion(m, q, sol, mem.to_frame)
        path = next(p for p, keys in joints.items() if np.linalg.norm(np.array(keys[".position"][0]["value"]) - X) < 1e-9)
        for sk, key in zip(s, joints[path][".position"]):
            np.testing.assert_allclose(key["value"], X + sk * u, rtol=0, atol=1e-9 * np.linalg.norm(X))


def test_animate_refuses_bad_input_before_any_server(rps, tmp_path):
    from pmstiff.view import modes as viewer_modes
    m, q, _ = rps
    for kwargs, message in ((dict(mode=0), "mode = 0"), (dict(mode=1, frames=2), "frames = 2"),
                            (dict(mode=1, scale=-1.0), "scale = -1"), (dict(mode=1, period=0.0), "period = 0"),
                            (dict(mode=99), r"mode = 99: 3-RPS has \d+ mode\(s\) with mass")):
        with pytest.raises(InputError, match=message):
            viewer_modes.animate(m, q, html=tmp_path / "x.html", **kwargs)
    assert not list(tmp_path.iterdir()) and _children_running_meshcat() == []


def test_cli_view_mode(tmp_path, capsys):
    out = tmp_path / "r.html"
    assert cli.main(["view", "--machine", "3-rps", "--task", "z=600,rx=5,ry=10", "--mode", "1", "--scale", "0.1",
                     "--html", str(out)]) == 0
    text = out.read_text()
    assert "<title>3-RPS: z = 600 mm, rx = 5°, ry = 10°, mode 1 — pmstiff</title>" in text and "× 0.1: the mass" in text
    paper = tmp_path / "p.html"
    assert cli.main(["view", "--z", "600", "--beta", "30", "--gamma", "30", "--mode", "1", "--html", str(paper)]) == 0
    m = gallery.build("2upr-2pru")
    f1 = m.modes(m.assemble(task=dict(z=0.6, ry=np.radians(30), rx=np.radians(30))), 1).frequencies[0]
    assert f"mode 1: {f1:.5g} Hz" in paper.read_text() and "ry = 30°, rx = 30°" in paper.read_text()
    capsys.readouterr()
    for argv, message in ((["--machine", "3-rps", "--mode", "0"], "--mode 0: expected a whole number >= 1"),
                          (["--z", "600", "--mode", "1"], "view --mode needs --z (mm), --beta and --gamma")):
        assert cli.main(["view", *argv, "--html", str(tmp_path / "bad.html")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("pmstiff: error: ") and message in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.html", "r.html"] and _children_running_meshcat() == []


@pytest.mark.browser
def test_still_shows_the_platform_at_the_peak(rps, tmp_path):
    """Chromium's picture of the paused page: the platform is drawn where the mode's peak puts it."""
    from PIL import Image

    from pmstiff.view import modes as viewer_modes
    from pmstiff.view.scene import project
    from pmstiff.view.stills import render_png
    require_binary("chromium", HINT)
    m, q, modes = rps
    with viewer_modes.animate(m, q, 1, play=False) as v:
        page = v.save(tmp_path / "s.html", controls=False)
        peak, unit, camera = v.info["shape"], v.info["unit"], v.info["camera"]
    img = np.asarray(Image.open(render_png(page, tmp_path / "s.png")).convert("RGB"), dtype=int)
    assert img.shape == (600, 800, 3) and len(np.unique(img.reshape(-1, 3), axis=0)) > 200
    warm = lambda p: (p[:, 0] > p[:, 1] + 20) & (p[:, 0] > p[:, 2] + 20)
    # The peak platform: o + scale·(δ + δθ × (X − o)) from the mode shape itself.
    o, D, s = unit.origin, modes.shapes[0], v.info["scale"]
    P = unit.platform0 + s * (D[:3] + np.cross(D[3:], unit.platform0 - o))
    np.testing.assert_allclose(peak.platform1, P, atol=1e-12)
    centre = P[unit.platform_faces].mean(1)
    inner = [0.6 * P[f] + 0.4 * c for f, c in zip(unit.platform_faces, centre)]
    px = np.round(project(camera, np.vstack(inner))).astype(int)
    assert np.mean([warm(img[r - 1:r + 2, c - 1:c + 2].reshape(-1, 3)).mean() for c, r in px]) > 0.6
    # It moved visibly: its drawn corners are pixels away from the resting ones.
    shift = np.linalg.norm(project(camera, P) - project(camera, unit.platform0), axis=-1)
    assert shift.max() > 10, shift
    assert not warm(img[560:, 700:].reshape(-1, 3)).any()              # background corner
