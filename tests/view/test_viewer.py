"""Viewer: the meshcat scene and server hygiene (loopback only, nothing left running); the beam
maths are in tests/test_beam_shape.py, the Chromium stills in tests/test_stills.py."""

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
from pmstiff.errors import PmStiffError
from pmstiff.machines.upr_pru.beam_shape import limb_wrenches, wrench_at
from pmstiff.machines.upr_pru.compliance import beam_compliance
from pmstiff.machines.upr_pru.kinematics import helix_poses
from pmstiff.machines.upr_pru.stiffness import deformation, evaluate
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


@pytest.mark.parametrize("pose, wrench", POSES_LOADS)
def test_deformed_shape_limbs_meet_the_deformed_platform(manip, pose, wrench):
    """The limbs' drawn ends are the platform's joints moved with D_M, at any magnification;
    the passive motions reproduce D_M, leave the actuators still and agree with Pinocchio."""
    from pmstiff.machines.upr_pru.beam_shape import deformed_shape
    s, D = evaluate(manip, *pose), deformation(manip, *pose, wrench)
    A, B, o = manip.link_endpoints(*pose)
    for scale in (1.0, 2000.0, 1e5):
        shape = deformed_shape(manip, *pose, D, s.W_L, s.C_L, scale)
        target, magnified = _expected_platform_joints(manip, pose, wrench, scale)
        np.testing.assert_allclose(shape.deflection, magnified, rtol=1e-12)
        gap = np.linalg.norm(shape.centre_lines[:, -1] - target, axis=-1)
        assert (gap <= 1e-6 * magnified).all(), (scale, gap / magnified)
        moved = shape.platform[:3, :3] @ A.T + shape.platform[:3, 3, None]     # the platform's map
        np.testing.assert_allclose(moved.T, target, rtol=0, atol=1e-9 * magnified.max())
        for k, frame in enumerate(manip.to_frames):                # the joint bodies at A_i
            joint = manip.model.frames[manip.model.getFrameId(frame)].parentJoint
            gap = np.linalg.norm(shape.moved(A[k], joint) - target[k])
            assert gap <= 1e-6 * magnified[k]
    assert shape.residual.max() < 1e-12
    # The locked actuators do not move (upr: p is third, pru: p is first).
    actuated = shape.dq[[0, 1, 2, 3], [2, 2, 0, 0]]
    assert np.abs(actuated).max() <= 1e-9 * np.abs(shape.dq).max()
    assert np.abs(shape.dq).max() > 1e-7                            # a real motion, not zero
    # Beam twist t_k = C_beam·w_k (compliance.py), and D_M − t_k is a passive motion: reciprocal
    # to the limb's wrenches, W_kᵀ·(D_M − t_k) = 0.
    w = limb_wrenches(s.W_L, s.C_L, D)
    for k in range(4):
        t = beam_compliance(manip.design, A[k], B[k], o) @ w[k]
        np.testing.assert_allclose(shape.beam_twist[k], t, rtol=1e-9, atol=1e-12 * np.abs(t).max())
        assert np.abs(s.W_L[k].T @ (D - t)).max() <= 1e-9 * np.abs(s.W_L[k].T @ D).max()
    # Bodies before the beam: their twists are Pinocchio's, by central differences of the
    # forward kinematics at q ± ε·dq (independent of limb_jacobians).
    model, q, eps = manip.model, manip.configuration(*pose), 1e-2
    v = np.zeros(model.nv)
    v[manip._limb_columns.ravel()] = eps * shape.dq.ravel()
    d0, dp, dm = model.createData(), model.createData(), model.createData()
    pin.forwardKinematics(model, d0, q)
    pin.forwardKinematics(model, dp, pin.integrate(model, q, v))
    pin.forwardKinematics(model, dm, pin.integrate(model, q, -v))
    for name in ("upr1_u2", "upr2_p", "pru3_r", "pru4_r"):
        j = model.getJointId(name)
        twist = (pin.log6(dp.oMi[j] * d0.oMi[j].inverse()).vector
                 - pin.log6(dm.oMi[j] * d0.oMi[j].inverse()).vector) / (2 * eps)   # at O
        twist_o = np.r_[twist[:3] + np.cross(twist[3:], o), twist[3:]]
        np.testing.assert_allclose(twist_o, shape.body_twist[j], rtol=0, atol=1e-8 * np.abs(shape.dq).max())


def test_deformed_shape_refuses_a_non_finite_magnification(manip):
    from pmstiff.machines.upr_pru.beam_shape import deformed_shape
    s, D = evaluate(manip, *POSE3), deformation(manip, *POSE3, CASE3["wrench"])
    with pytest.raises(InputError, match="scale = 1e.308: the magnified deformation is not finite"):
        deformed_shape(manip, *POSE3, D, s.W_L, s.C_L, 1e308)
    with pytest.raises(InputError, match="scale = -1"):
        deformed_shape(manip, *POSE3, D, s.W_L, s.C_L, -1.0)
    other = evaluate(manip, 0.5, 0.1, 0.1)                               # limbs of another pose
    with pytest.raises(PmStiffError, match="residual"):
        deformed_shape(manip, *POSE3, D, other.W_L, other.C_L)


def test_scene_geometry_numbers(manip, tmp_path):
    """The saved page, as the browser replays it: each limb's drawn beam ends on its platform
    joint, both where the deformed platform puts them; the undeformed mechanism is a ghost."""
    from pmstiff.view import paper as viewer
    scale = 2000.0
    v = viewer.show(manip, POSE3, CASE3["wrench"], scale, html=tmp_path / "s.html", limb_wrenches=True)
    assert v.closed and _children_running_meshcat() == [] and v.url == (tmp_path / "s.html").as_uri()
    page = (tmp_path / "s.html").read_text()
    assert "MeshCat.Viewer" in page and "arrow 1 m ≙" in page and "http://127.0.0.1" not in page
    heading = "2UPR–2PRU (Table 1 (paper)): z = 600 mm, β = 30°, γ = 30°"
    assert f"<title>{heading} — pmstiff</title>" in page and v.info["legend"][0] == heading
    cmds = _page_commands(tmp_path / "s.html")
    T = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in cmds if c["type"] == "set_transform"}
    obj = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    assert all(np.isfinite(M).all() for M in T.values())
    assert all(np.isfinite(_vertices(ob)).all() for ob in obj.values()
               if ob.get("geometries") and "attributes" in ob["geometries"][0].get("data", {}))
    target, magnified = _expected_platform_joints(manip, POSE3, CASE3["wrench"], scale)
    A, B, o = manip.link_endpoints(*POSE3)
    for k, limb in enumerate(("upr1", "upr2", "pru3", "pru4")):
        path = f"/meshcat/pmstiff/centre_lines/{limb}"
        ring = _vertices(obj[path])[-10:]                          # the tube's last ring (10 sides)
        tip = T[path][:3, 3] + ring.mean(0)
        start = T[path][:3, 3] + _vertices(obj[path])[:10].mean(0)
        joint = T[f"/meshcat/deformed/visuals/{limb}_A_0"][:3, 3]   # the drawn platform joint
        assert np.linalg.norm(tip - joint) <= 1e-6 * magnified[k]
        assert np.linalg.norm(joint - target[k]) <= 1e-6 * magnified[k]
        np.testing.assert_allclose(start, B[k], atol=1e-7)         # B_i: on the locked actuator
        assert magnified[k] > 0.02                                   # visibly moved: > 20 mm
        ghost = T[f"/meshcat/pinocchio/visuals/{limb}_A_0"][:3, 3]
        np.testing.assert_allclose(ghost, A[k], atol=1e-12)
    # The deformed platform's mesh is the undeformed box moved by the map X ↦ X + scale·(δ + δθ ×
    # (X − o)) that carries A_i to the targets: map every drawn vertex back, find a box corner.
    D = deformation(manip, *POSE3, CASE3["wrench"])
    P = np.eye(3) + scale * np.cross(np.eye(3), D[3:])                  # X ↦ P·X + c, [δθ]×
    c = scale * D[:3] - (P - np.eye(3)) @ o
    drawn = _vertices(obj["/meshcat/pmstiff/platform"]) + T["/meshcat/pmstiff/platform"][:3, 3]
    back = np.linalg.solve(P, (drawn - c).T).T
    data, gdata = manip.model.createData(), pin.GeometryData(manip.visual_model)
    pin.forwardKinematics(manip.model, data, manip.configuration(*POSE3))
    pin.updateGeometryPlacements(manip.model, data, manip.visual_model, gdata)
    gid = manip.visual_model.getGeometryId("platform_0")
    ghost, half = gdata.oMg[gid], manip.visual_model.geometryObjects[gid].geometry.halfSide
    corners = (np.array(np.meshgrid(*[[-1.0, 1.0]] * 3)).reshape(3, -1).T * half) @ ghost.rotation.T \
        + ghost.translation
    nearest = np.linalg.norm(back[:, None] - corners[None], axis=-1).min(1)
    assert len(drawn) == 24 and nearest.max() < 1e-6                  # float32 vertices
    # Arrow scale: the largest of |F| and the limb forces gets 0.35 of the mechanism's size.
    s, D = evaluate(manip, *POSE3), deformation(manip, *POSE3, CASE3["wrench"])
    size = np.ptp(np.vstack([A, B, o]), axis=0).max()
    largest = max(np.linalg.norm(CASE3["wrench"][:3]), *np.linalg.norm(wrench_at(
        limb_wrenches(s.W_L, s.C_L, D), o, A)[0], axis=-1))
    assert v.info["force_m_per_N"] == pytest.approx(0.35 * size / largest, rel=1e-12)
    # The force arrow points at o and ends on the platform box's surface, drawn over the scene.
    start, end = v.info["arrows"]["arrows/force"]
    F = np.asarray(CASE3["wrench"][:3], float)
    np.testing.assert_allclose(np.cross(end - o, F), 0.0, atol=1e-12)
    assert np.dot(o - end, F) > 0 and np.linalg.norm(end - start) == pytest.approx(
        np.linalg.norm(F) * v.info["force_m_per_N"], rel=1e-12)
    local = ghost.rotation.T @ (end - ghost.translation)
    assert np.max(np.abs(local) / half) == pytest.approx(1.0, rel=1e-12)
    assert obj["/meshcat/pmstiff/arrows/force/shaft"]["materials"][0]["depthTest"] is False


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
    assert "× 500: deformation" in (tmp_path / "v.html").read_text()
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
