"""``pmstiff view --machine ... --path``: the saved page's animation (one key frame per path point, the
machine deformed under that point's wrench) and its two tool traces against ``path_error`` called directly,
the command line, and a headless-Chromium still."""

from __future__ import annotations

import numpy as np
import pytest

import pmstiff.machines.gallery as gallery
from pmstiff import Mechanism
from pmstiff.cli import entry as cli
from pmstiff.core.loads.deformed import deformed_mechanism
from pmstiff.core.spatial.screws import shift_wrench
from tests.support import require_binary
from tests.support.viewer import HINT, _children_running_meshcat, _page_commands, _vertices

W = np.array([300.0, -200.0, -1000.0, 5.0, 6.0, 7.0])
N = 8


@pytest.fixture(scope="module")
def rps():
    g = gallery.build("3-rps")
    return Mechanism.from_texts(g.description.urdf_text, g.description.yaml_text + "tool: {offset: [0, 0, -0.12]}\n")


def helix(n: int = N) -> dict:
    t = np.linspace(0.0, 1.0, n)
    return {"z": 0.62 + 0.04 * t, "rx": 0.08 * np.sin(2 * np.pi * t), "ry": 0.08 * np.cos(2 * np.pi * t)}


def test_saved_page_animates_the_path_and_draws_both_traces(rps, tmp_path):
    from pmstiff.view.path import animate_path
    v = animate_path(rps, helix(), W, scale=200.0, html=tmp_path / "p.html")
    assert v.closed and _children_running_meshcat() == []
    e = rps.path_error(helix(), W)
    cmds = _page_commands(tmp_path / "p.html")
    obj = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    nominal = _vertices(obj["/meshcat/pmstiff/trace/nominal"])
    loaded = _vertices(obj["/meshcat/pmstiff/trace/loaded"])
    np.testing.assert_allclose(nominal, e.position, rtol=0, atol=1e-6)                 # float32 on the page
    np.testing.assert_allclose(loaded, e.position + 200.0 * e.translation, rtol=0, atol=1e-6)
    assert np.linalg.norm(loaded - nominal, axis=1).min() > 0.05                   # the load shows, × 200
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    clips = {a["path"]: {t["name"]: t["keys"] for t in a["clip"]["tracks"]} for a in anim["animations"]}
    # a joint sphere at each point: the deformed machine at that point's nominal pose under its wrench
    r = e.position - np.array([rps.placement(q, "platform").translation for q in e.q])
    w_o = shift_wrench(e.wrench, -r)
    track = clips["/meshcat/pmstiff/path/joints/0"][".position"]
    assert [k["time"] for k in track] == list(range(N))
    for k in (0, N // 2, N - 1):
        dm = deformed_mechanism(rps, e.q[k], w_o[k], 200.0, 9)
        np.testing.assert_allclose(track[k]["value"], dm.joints1[0], atol=1e-6)
    # the tool rides on the drawn platform: the loaded trace is its deformed point, X + scale·u(X)
    dm = deformed_mechanism(rps, e.q[3], w_o[3], 200.0, 9)
    o1, D = dm.origin1, dm.D
    np.testing.assert_allclose(o1 + r[3] + 200.0 * np.cross(D[3:], r[3]), e.position[3] + 200.0 * e.translation[3],
                               atol=1e-12)
    page = (tmp_path / "p.html").read_text()
    assert "along a path of 8 points" in page and "http://127.0.0.1" not in page


def test_cli_view_path(rps, tmp_path, capsys):
    path = helix()
    rows = np.column_stack([path["z"] * 1e3, np.degrees(path["rx"]), np.degrees(path["ry"])])
    csv = tmp_path / "path.csv"
    np.savetxt(csv, rows, delimiter=",", header="z,rx,ry", comments="")
    page = tmp_path / "v.html"
    assert cli.main(["view", "--machine", "3-rps", "--path", str(csv), "--wrench", "300,-200,-1000,5,6,7",
                     "--scale", "100", "--html", str(page)]) == 0
    cmds = _page_commands(page)
    obj = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    e = gallery.build("3-rps").path_error(path, W)          # no YAML tool: the tool is o
    np.testing.assert_allclose(_vertices(obj["/meshcat/pmstiff/trace/loaded"]), e.position + 100 * e.translation,
                               atol=1e-6)
    # --tool: the traces are the tool's (here the fixture's YAML tool, the same offset)
    assert cli.main(["view", "--machine", "3-rps", "--path", str(csv), "--wrench", "300,-200,-1000,5,6,7",
                     "--tool", "0,0,-120", "--scale", "100", "--html", str(page)]) == 0
    obj = {c["path"]: c["object"] for c in _page_commands(page) if c["type"] == "set_object"}
    e = rps.path_error(path, W)
    np.testing.assert_allclose(_vertices(obj["/meshcat/pmstiff/trace/nominal"]), e.position, atol=1e-6)
    far = tmp_path / "far.csv"
    far.write_text("z,ry,rx\n600,0,0\n600,85.9437,0\n", encoding="utf-8")         # the 2UPR-2PRU's ry past reach
    capsys.readouterr()
    for argv, words in ((["--machine", "2upr-2pru", "--path", str(far), "--wrench", "1,0,0,0,0,0"],
                         "path point 1 of 2 (z = 600 mm, ry = 85.9437°"),
                        (["--path", str(csv)], "view --path needs --machine"),
                        (["--machine", "3-rps", "--path", str(csv), "--mode", "1"], "expected no --mode"),
                        (["--machine", "3-rps", "--tool", "0,0,-120"], "view --tool belongs to --path"),
                        (["--machine", "3-rps", "--path", str(csv), "--tool", "0,0"], "--tool '0,0'"),
                        (["--machine", "3-rps", "--path", str(tmp_path / "none.csv"), "--wrench", "1,0,0,0,0,0"],
                         "none.csv")):
        assert cli.main(["view", *argv, "--html", str(tmp_path / "bad.html")]) == 2
        err = capsys.readouterr().err
        assert err.startswith("pmstiff: error:") and words in err, err
        assert not (tmp_path / "bad.html").exists()


@pytest.mark.browser
def test_still_of_the_path_shows_the_machine_and_the_traces(rps, tmp_path):
    """Chromium's picture of the paused page: a drawn machine, and the loaded trace's red where it runs."""
    from PIL import Image

    from pmstiff.view.path import TRACE_COLOURS, animate_path
    from pmstiff.view.scene import project
    from pmstiff.view.stills import render_png
    require_binary("chromium", HINT)
    with animate_path(rps, helix(24), W, scale=200.0, play=False) as v:
        page = v.save(tmp_path / "s.html", controls=False)
        camera, loaded = v.info["camera"], v.info["loaded"]
    img = np.asarray(Image.open(render_png(page, tmp_path / "s.png")).convert("RGB"), dtype=int)
    assert img.shape == (600, 800, 3) and len(np.unique(img.reshape(-1, 3), axis=0)) > 200
    red = np.array([(TRACE_COLOURS["loaded"] >> s) & 255 for s in (16, 8, 0)])
    px = np.round(project(camera, loaded)).astype(int)
    near = [np.abs(img[r - 2:r + 3, c - 2:c + 3].reshape(-1, 3) - red).sum(1).min() for c, r in px
            if 2 <= r < 598 and 2 <= c < 798]
    assert len(near) > 12 and np.mean(np.array(near) < 120) > 0.5, near
