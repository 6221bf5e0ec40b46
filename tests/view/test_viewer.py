"""The paper machine's viewer, a thin layer on the generic one: its scene against the paper's own
model, its heading, bad input, server hygiene (loopback only, nothing left running), the helix and the
command line. The generic scene is tested in test_viewer_generic.py, the link's deflected shape in
tests/machines/test_upr_pru_beams.py, the Chromium stills in test_stills.py."""

from __future__ import annotations

import argparse
import base64
import os
import re
import selectors
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pmstiff import Design, InputError
from pmstiff.machines.upr_pru.kinematics import helix_poses
from pmstiff.machines.upr_pru.stiffness import deformation, evaluate
from tests.support.beams import limb_shares, wrench_at
from tests.support.viewer import (
    CASE3,
    POSE3,
    _children_running_meshcat,
    _expected_platform_joints,
    _page_commands,
    _ppid,
    _vertices,
)


# -- scene --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def manip():
    from pmstiff.machines.upr_pru.model import Manipulator
    return Manipulator()


def _listening(pid: int) -> set[tuple[str, int]]:
    """(address, port) of the TCP sockets in LISTEN owned by ``pid`` (IPv4 and IPv6)."""
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        link = os.readlink(f"/proc/{pid}/fd/{fd}")
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for row in Path(table).read_text().splitlines()[1:]:
            cols = row.split()
            if cols[3] == "0A" and cols[9] in inodes:
                addr, port = cols[1].split(":")
                raw = bytes.fromhex(addr)
                ip = (socket.inet_ntop(socket.AF_INET, raw[::-1]) if len(raw) == 4 else
                      socket.inet_ntop(socket.AF_INET6, b"".join(raw[i:i + 4][::-1] for i in range(0, 16, 4))))
                found.add((ip, int(port, 16)))
    return found


def _external_address() -> str | None:
    try:
        out = subprocess.run(["ip", "-4", "-o", "addr"], capture_output=True, text=True, timeout=5).stdout
        addrs = re.findall(r"inet (\d+\.\d+\.\d+\.\d+)", out)
    except (OSError, subprocess.SubprocessError):
        addrs = [socket.gethostbyname(socket.gethostname())]
    return next((a for a in addrs if not a.startswith("127.")), None)


def test_live_server_listens_on_loopback_only_and_stops(manip):
    import urllib.request

    from pmstiff.view import paper as viewer
    with viewer.show(manip, POSE3, CASE3["wrench"]) as v:
        pid = v.server.proc.pid
        web = int(re.match(r"http://127\.0\.0\.1:(\d+)/static/$", v.url).group(1))
        zmq = int(re.match(r"tcp://127\.0\.0\.1:(\d+)$", v.server.zmq_url).group(1))
        assert _listening(pid) == {("127.0.0.1", web), ("127.0.0.1", zmq)}
        with urllib.request.urlopen(v.url, timeout=10) as page:
            assert page.status == 200 and b"MeshCat" in page.read()
        external = _external_address()
        if external is not None:               # only where the machine has such an address
            for port in (web, zmq):
                with pytest.raises(OSError):
                    socket.create_connection((external, port), timeout=2).close()
        assert _children_running_meshcat() == [pid]
    assert v.closed and v.vis is None and not Path(f"/proc/{pid}").exists()
    assert _children_running_meshcat() == []
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", web), timeout=2).close()


POSES_LOADS = [(POSE3, CASE3["wrench"]),
               ((0.55, 0.1, -0.3), [0.0, 0.0, -500.0, 10.0, 0.0, 0.0]),
               ((0.70, -0.4, 0.2), [300.0, -50.0, 20.0, 0.0, 5.0, -7.0]),
               ((0.48, 0.6, 0.65), [-40.0, 80.0, 0.0, 0.0, 0.0, 30.0])]


def _prototype_case():
    """The helix prototype (not the default design) at its helix pose t = 5 s."""
    _, z, b, g = helix_poses(Design.prototype(), np.array([5.0]))
    return Design.prototype(), (float(z[0]), float(b[0]), float(g[0])), [20.0, -10.0, -50.0, 1.0, 0.5, -0.2]


CASES = [(Design(), pose, w, scale) for (pose, w), scale in zip(POSES_LOADS, (2000.0, 1.0, 1e5, 500.0))] \
    + [(*_prototype_case(), 2000.0)]


@pytest.mark.parametrize("design, pose, wrench, scale", CASES, ids=[f"table1-{k}" for k in range(4)] + ["prototype"])
def test_thin_layer_draws_the_pose_the_paper_model_deforms(design, pose, wrench, scale, tmp_path):
    """The thin layer's scene (the design's mechanism at (z, β, γ) in the generic viewer) against the
    paper's own model: the limbs run from B_i to A_i of the closed-form kinematics, the drawn limb ends
    and the joints at A_i are the platform joints moved by the closed-form-backed D_M, the platform
    moves rigidly by it, the limb arrows are the closed-form shares at A_i; the heading names the design.
    Any magnification (1 to 1e5): the scale is the one given, and the limbs still meet the platform."""
    from pmstiff.machines.upr_pru.model import Manipulator
    from pmstiff.view import paper as viewer
    manip = Manipulator(design)
    if design == Design():
        v = viewer.show(manip, pose, wrench, scale, html=tmp_path / "p.html", member_wrenches=True)
    else:                                          # a Design still works, deprecated
        with pytest.warns(DeprecationWarning) as caught:
            v = viewer.show(design, pose, wrench, scale, html=tmp_path / "p.html", limb_wrenches=True)
        assert "use pmstiff.Manipulator(design)" in str(caught[0].message) and caught[0].filename == __file__
        # and 0.3's keyword, which warns too, at the caller's line
        assert [(str(w.message), w.filename) for w in caught if "limb_wrenches" in str(w.message)] == [(
            "pmstiff.view.paper.show(..., limb_wrenches=) is deprecated since pmstiff 0.4 and goes in 0.5: use "
            "show(..., member_wrenches=)", __file__)]
    assert v.closed and _children_running_meshcat() == []
    dm, info = v.info["shape"], v.info
    heading = (f"2UPR–2PRU ({design.name}): z = {1e3 * pose[0]:.6g} mm, β = {np.degrees(pose[1]):.6g}°, "
               f"γ = {np.degrees(pose[2]):.6g}°")
    assert info["title"] == info["legend"][0] == heading and info["scale"] == scale
    assert info["legend"][1].startswith(f"× {scale:g}: displacements")
    D = deformation(design, *pose, wrench)
    np.testing.assert_allclose(dm.D, D, rtol=0, atol=1e-9 * np.abs(D).max())
    A, B, o = manip.link_endpoints(*pose)
    np.testing.assert_allclose(dm.origin, o, atol=1e-12)
    np.testing.assert_allclose(dm.origin1, o + scale * D[:3], atol=1e-9 * scale * np.abs(D[:3]).max())
    target, magnified = _expected_platform_joints(manip, pose, wrench, scale)
    assert dm.members == ("upr1", "upr2", "pru3", "pru4")
    for k, name in enumerate(dm.members):
        np.testing.assert_allclose(dm.members0[name][[0, -1]], [B[k], A[k]], atol=1e-12)
        assert np.linalg.norm(dm.members1[name][-1] - target[k]) <= 1e-6 * magnified[k]
        at_A = np.flatnonzero(np.linalg.norm(dm.joints0 - A[k], axis=-1) <= 1e-9)
        # The UPR's P (its origin at the assembled length) and R; the PRU's U (two axes).
        assert [dm.joint_names[j] for j in at_A] == [f"{name}_{j}" for j in (("p", "r") if k < 2 else ("u1", "u2"))]
        assert (np.linalg.norm(dm.joints1[at_A] - target[k], axis=-1) <= 1e-6 * magnified[k]).all()
    rigid = dm.platform0 + scale * (D[:3] + np.cross(D[3:], dm.platform0 - o))
    assert np.abs(dm.platform1 - rigid).max() <= 1e-6 * magnified.max()
    assert all(np.linalg.norm(dm.platform0 - a, axis=-1).min() <= 1e-12 for a in A)   # A_i on the platform
    # The limb arrows: the closed-form shares W_L·C_L⁻¹·W_Lᵀ·D_M moved to A_i, drawn at the drawn A_i.
    s = evaluate(manip.design, *pose)
    at_A = wrench_at(limb_shares(s.W_L, s.C_L, D), o, A)
    largest = max(np.linalg.norm(np.asarray(wrench[:3], float)), np.linalg.norm(at_A[:, :3], axis=-1).max())
    assert info["force_m_per_N"] == pytest.approx(0.35 * dm.size / largest, rel=1e-9)
    for k, name in enumerate(dm.members):
        for part, cols, per in (("force", slice(0, 3), info["force_m_per_N"]),
                                ("moment", slice(3, 6), info["moment_m_per_Nm"])):
            start, end = info["arrows"][f"members/{name}/{part}"]
            assert np.linalg.norm(start - target[k]) <= 1e-6 * magnified[k]
            np.testing.assert_allclose(end - start, at_A[k, cols] * per, rtol=0,
                                       atol=1e-9 * np.abs(at_A[k, cols]).max() * per)


def test_bad_input_is_refused_before_any_server_or_file(manip, tmp_path):
    from pmstiff.errors import UnreachablePoseError
    from pmstiff.view import paper as viewer
    page = tmp_path / "x.html"
    for kwargs, error, message in (
            (dict(scale=1e308), InputError, r"scale = 1e\+308: the magnified deformation is not finite"),
            (dict(scale=-1.0), InputError, "scale = -1"),
            (dict(scale=None), InputError, "scale = None"),
            (dict(pose=(0.6, 0.1)), InputError, "pose = "),
            (dict(pose=(0.6, np.radians(60), 0.0)), UnreachablePoseError, "out of reach"),
            (dict(wrench=[1.0, 2.0]), InputError, "wrench"),
            (dict(wrench=np.zeros(6)), InputError, "wrench is zero")):
        args = dict(pose=POSE3, wrench=CASE3["wrench"], scale=2000.0) | kwargs
        with pytest.raises(error, match=message):
            viewer.show(manip, args["pose"], args["wrench"], args["scale"], html=page, member_wrenches=True)
    assert not list(tmp_path.iterdir()) and _children_running_meshcat() == []


def test_scene_geometry_numbers(manip, tmp_path):
    """The saved page, as the browser replays it: each limb's drawn beam runs from B_i (on its locked
    actuator) to its platform joint, both where the deformed platform puts them; the ghost is the
    undeformed mechanism; the platform's mesh is the ghost's moved by D_M; the load arrow ends at o."""
    from pmstiff.view import paper as viewer
    scale = 2000.0
    v = viewer.show(manip, POSE3, CASE3["wrench"], scale, html=tmp_path / "s.html", member_wrenches=True)
    assert v.closed and _children_running_meshcat() == [] and v.url == (tmp_path / "s.html").as_uri()
    page = (tmp_path / "s.html").read_text()
    assert "MeshCat.Viewer" in page and "arrow 1 m ≙" in page and "http://127.0.0.1" not in page
    heading = "2UPR–2PRU (Table 1 (paper)): z = 600 mm, β = 30°, γ = 30°"
    assert f"<title>{heading} — pmstiff</title>" in page and v.info["legend"][0] == heading
    assert "× 2000: displacements" in page
    cmds = _page_commands(tmp_path / "s.html")
    T = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in cmds if c["type"] == "set_transform"}
    obj = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    assert all(np.isfinite(M).all() for M in T.values())
    assert all(np.isfinite(_vertices(ob)).all() for ob in obj.values()
               if ob.get("geometries") and "attributes" in ob["geometries"][0].get("data", {}))
    target, magnified = _expected_platform_joints(manip, POSE3, CASE3["wrench"], scale)
    A, B, o = manip.link_endpoints(*POSE3)
    spheres = np.array([M[:3, 3] for path, M in T.items() if path.startswith("/meshcat/pmstiff/deformed/joints/")])
    for k, limb in enumerate(("upr1", "upr2", "pru3", "pru4")):
        path = f"/meshcat/pmstiff/deformed/members/{limb}"
        tip = T[path][:3, 3] + _vertices(obj[path])[-10:].mean(0)        # the tube's last ring (10 sides)
        start = T[path][:3, 3] + _vertices(obj[path])[:10].mean(0)
        assert np.linalg.norm(tip - target[k]) <= 1e-6 * magnified[k]
        assert np.linalg.norm(spheres - target[k], axis=-1).min() <= 1e-6 * magnified[k]   # its joint, drawn
        np.testing.assert_allclose(start, B[k], atol=1e-7)               # B_i: on the locked actuator
        assert magnified[k] > 0.02                                        # visibly moved: > 20 mm
        ghost = f"/meshcat/pmstiff/undeformed/members/{limb}"
        np.testing.assert_allclose(T[ghost][:3, 3] + _vertices(obj[ghost])[-10:].mean(0), A[k], atol=1e-6)
    # The deformed platform's mesh is the ghost's moved by X ↦ X + scale·(δ + δθ × (X − o)).
    D = deformation(manip.design, *POSE3, CASE3["wrench"])
    ghost = _vertices(obj["/meshcat/pmstiff/undeformed/platform"]) + T["/meshcat/pmstiff/undeformed/platform"][:3, 3]
    drawn = _vertices(obj["/meshcat/pmstiff/deformed/platform"]) + T["/meshcat/pmstiff/deformed/platform"][:3, 3]
    assert len(ghost) == len(drawn) >= 5 and all(np.linalg.norm(ghost - a, axis=-1).min() < 1e-6 for a in A)
    np.testing.assert_allclose(drawn, ghost + scale * (D[:3] + np.cross(D[3:], ghost - o)), atol=1e-6)
    # The load's force arrow points at the drawn o; the limb arrows share its scale.
    start, end = v.info["arrows"]["force"]
    F = np.asarray(CASE3["wrench"][:3], float)
    np.testing.assert_allclose(end, o + scale * D[:3], atol=1e-9)
    np.testing.assert_allclose(end - start, F * v.info["force_m_per_N"], rtol=1e-12)
    np.testing.assert_allclose(T["/meshcat/pmstiff/arrows/force"][:3, 1], F / np.linalg.norm(F), atol=1e-12)
    assert obj["/meshcat/pmstiff/arrows/force/shaft"]["materials"][0]["depthTest"] is False
    assert all(f"/meshcat/pmstiff/arrows/members/{limb}/force/shaft" in obj for limb in ("upr1", "pru4"))


def test_helix_animation_page(tmp_path):
    import umsgpack

    from pmstiff.machines.upr_pru.model import Manipulator
    from pmstiff.view import paper as viewer
    v = viewer.animate_helix(html=tmp_path / "h.html")
    assert v.closed and v.info["frames"] == 201
    blobs = re.findall(r"octet-binary;base64,([A-Za-z0-9+/=]+)", (tmp_path / "h.html").read_text())
    cmds = [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]
    anim = [c for c in cmds if c.get("type") == "set_animation"]
    assert len(anim) == 1
    clips = {a["path"]: a["clip"] for a in anim[0]["animations"]}
    track = next(t for t in clips["/meshcat/pinocchio/visuals/platform_0"]["tracks"] if t["name"] == ".position")
    assert len(track["keys"]) == 201 and track["keys"][-1]["time"] == 200
    proto = Manipulator(Design.prototype())
    _, z, b, g = helix_poses(proto.design, np.array([0.0, 20.0]))
    data, gdata = proto.model.createData(), pin.GeometryData(proto.visual_model)
    for key, zz, bb, gg in zip((track["keys"][0], track["keys"][-1]), z, b, g):
        pin.forwardKinematics(proto.model, data, proto.configuration(zz, bb, gg))
        pin.updateGeometryPlacements(proto.model, data, proto.visual_model, gdata)
        expected = gdata.oMg[proto.visual_model.getGeometryId("platform_0")].translation
        np.testing.assert_allclose(key["value"], expected, atol=1e-12)


def test_cli_view_html(tmp_path):
    from pmstiff.cli import entry as cli
    from pmstiff.cli import view
    parser = argparse.ArgumentParser()
    view.register(parser.add_subparsers(dest="command", parser_class=cli._Parser))
    args = parser.parse_args(["view", "--z", "600", "--beta", "10", "--gamma", "-5", "--wrench",
                              "0,0,-500,0,0,0", "--scale", "500", "--html", str(tmp_path / "v.html")])
    assert args.func(args) == 0 and (tmp_path / "v.html").stat().st_size > 500_000
    assert "× 500: displacements" in (tmp_path / "v.html").read_text()
    args = parser.parse_args(["view", "--z", "600", "--beta", "10", "--gamma", "-5", "--scale", "1e308",
                              "--html", str(tmp_path / "big.html")])
    with pytest.raises(InputError, match=r"scale = 1e\+308: the magnified deformation is not finite"):
        args.func(args)
    assert not (tmp_path / "big.html").exists() and _children_running_meshcat() == []
    with pytest.raises(InputError, match="--trajectory helix"):
        args = parser.parse_args(["view", "--z", "600"])
        args.func(args)
    assert _children_running_meshcat() == []


def test_cli_view_live_stops_cleanly_on_ctrl_c():
    import pmstiff
    code = ("import argparse, sys; from pmstiff.cli import view; p = argparse.ArgumentParser(); "
            "view.register(p.add_subparsers()); a = p.parse_args(sys.argv[1:]); "
            "print('rc', a.func(a), flush=True)")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(pmstiff.__file__).parents[1]),
                                                        os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-c", code, "view", "--z", "600", "--beta", "0", "--gamma", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        text, sel, deadline = b"", selectors.DefaultSelector(), time.monotonic() + 60
        sel.register(proc.stdout, selectors.EVENT_READ)
        while b"Ctrl-C" not in text and time.monotonic() < deadline and proc.poll() is None:
            if sel.select(0.2):
                text += os.read(proc.stdout.fileno(), 4096)
        assert re.search(rb"meshcat viewer at http://127\.0\.0\.1:\d+/static/", text), text
        servers = [int(p) for p in os.listdir("/proc") if p.isdigit() and _ppid(p) == proc.pid]
        assert len(servers) == 1
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0 and b"rc 0" in out
    assert not Path(f"/proc/{servers[0]}").exists()
