"""Viewer: beam deflection maths against closed forms, the meshcat scene, server hygiene
(loopback only, nothing left running) and headless-Chromium stills."""

from __future__ import annotations

import argparse
import base64
import contextlib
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
from scipy.linalg import expm

from pmstiff import Design, InputError
from pmstiff.errors import PmStiffError
from pmstiff.machines.upr_pru.beam_shape import cantilever, limb_wrenches, wrench_at
from pmstiff.machines.upr_pru.compliance import beam_compliance
from pmstiff.data import paper_tables
from pmstiff.machines.upr_pru.kinematics import helix_poses
from pmstiff.machines.upr_pru.stiffness import deformation, evaluate
from tests.conftest import require_binary

CASE3 = paper_tables()["table2_cases"][2]
POSE3 = (CASE3["z"] / 1e3, CASE3["beta"], CASE3["gamma"])
HINT = "install it: apt-get install -y --no-install-recommends chromium"


# -- beam maths ----------------------------------------------------------------------------
def test_cantilever_tip_force_closed_form(design):
    L, P = 0.67, 250.0
    EI, kGA = design.E * design.inertia, design.G * design.k_shear * design.area
    bd = cantilever(design, [0, 0, 0], [0, 0, L], [P, 0, 0], [0, 0, 0], n=31)
    x = bd.x * L
    assert bd.u[-1, 0] == pytest.approx(P * L**3 / (3 * EI) + P * L / kGA, rel=1e-12)
    assert bd.theta[-1, 1] == pytest.approx(P * L**2 / (2 * EI), rel=1e-12)        # end slope
    np.testing.assert_allclose(bd.u[:, 0], P * (L * x**2 / 2 - x**3 / 6) / EI + P * x / kGA,
                               rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(bd.u[:, 1:], 0.0, atol=1e-20)
    assert bd.u[-1, 0] == pytest.approx(3.902e-4, rel=1e-3)  # by hand: 389.0 µm bending + 1.2 µm shear
    np.testing.assert_allclose(bd.points[[0, -1]], [[0, 0, 0], [0, 0, L]], atol=1e-15)


def test_cantilever_tip_moment_axial_and_torsion(design):
    L, Mo, N, T = 0.5, 40.0, 1e4, 30.0
    EI, EA, GJ = design.E * design.inertia, design.E * design.area, design.G * design.polar_inertia
    bd = cantilever(design, [0.1, 0.2, 0.0], [0.1, 0.2 + L, 0.0], [0, N, 0], [Mo, T, 0])
    # A moment about +x turns the +y beam's tip towards +z: u = M×s·L²/2EI, θ = M·L/EI.
    np.testing.assert_allclose(bd.u[-1], [0.0, N * L / EA, Mo * L**2 / (2 * EI)], rtol=1e-12)
    np.testing.assert_allclose(bd.theta[-1], [Mo * L / EI, T * L / GJ, 0.0], rtol=1e-12)


def test_cantilever_agrees_with_strain_energy_compliance(design):
    """Tip displacement and rotation = C_beam·w (compliance.py, the Hessian of the energy)."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        B = rng.normal(size=3)
        A, o, w = B + 0.5 * rng.normal(size=3), B + rng.normal(size=3), 200 * rng.normal(size=6)
        twist = beam_compliance(design, A, B, o) @ w                   # at o, base axes
        f, m = wrench_at(w, o, A)
        bd = cantilever(design, B, A, f, m)
        np.testing.assert_allclose(bd.u[-1], twist[:3] + np.cross(twist[3:], A - o), rtol=1e-10)
        np.testing.assert_allclose(bd.theta[-1], twist[3:], rtol=1e-10)


def test_limb_shares_sum_to_the_external_wrench(design):
    D = deformation(design, *POSE3, CASE3["wrench"])
    s = evaluate(design, *POSE3)
    shares = limb_wrenches(s.W_L, s.C_L, D)
    np.testing.assert_allclose(shares.sum(0), CASE3["wrench"], rtol=1e-9, atol=1e-9)   # K_M·D_M = W_M
    assert np.abs(shares).max() > 100.0            # overconstrained: limbs carry more than W_M


def test_cantilever_rejects_bad_input(design):
    with pytest.raises(InputError, match="coincide"):
        cantilever(design, [0, 0, 1], [0, 0, 1], [1, 0, 0], [0, 0, 0])
    with pytest.raises(InputError, match="n = 1"):
        cantilever(design, [0, 0, 0], [0, 0, 1], [1, 0, 0], [0, 0, 0], n=1)


# -- scene --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def manip():
    from pmstiff.machines.upr_pru.model import Manipulator
    return Manipulator()


def _ppid(pid: str) -> int | None:
    """Parent of a live (not zombie) process, None if gone."""
    try:
        state, ppid = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[:2]
    except (OSError, ValueError):
        return None
    return None if state == "Z" else int(ppid)


def _children_running_meshcat() -> list[int]:
    """Our child processes whose command line mentions meshcat (the servers)."""
    out = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        with contextlib.suppress(OSError):
            if _ppid(pid) == os.getpid() and b"meshcat" in Path(f"/proc/{pid}/cmdline").read_bytes():
                out.append(int(pid))
    return out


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
    from pmstiff import viewer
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


def _page_commands(path) -> list[dict]:
    """The meshcat commands packed into a saved page (what the browser replays)."""
    import umsgpack
    blobs = re.findall(r"octet-binary;base64,([A-Za-z0-9+/=]+)", Path(path).read_text())
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def _vertices(obj: dict) -> np.ndarray:
    pos = obj["geometries"][0]["data"]["attributes"]["position"]
    raw = pos["array"].data if hasattr(pos["array"], "data") else pos["array"]
    return np.frombuffer(raw, dtype=np.float32).reshape(-1, pos["itemSize"]).astype(float)


def _expected_platform_joints(manip, pose, wrench, scale):
    """A_i + scale·(δ + δθ × (A_i − o)): the platform joints moved with the platform, from D_M."""
    A, _, o = manip.link_endpoints(*pose)
    D = deformation(manip, *pose, wrench)
    return A + scale * (D[:3] + np.cross(D[3:], A - o)), scale * np.linalg.norm(
        D[:3] + np.cross(D[3:], A - o), axis=-1)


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
    from pmstiff import viewer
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
    from pmstiff import viewer
    from pmstiff.machines.upr_pru.model import Manipulator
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
    from pmstiff import cli, viewer
    parser = argparse.ArgumentParser()
    viewer.register(parser.add_subparsers(dest="command", parser_class=cli._Parser))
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
    code = ("import argparse, sys; from pmstiff import viewer; p = argparse.ArgumentParser(); "
            "viewer.register(p.add_subparsers()); a = p.parse_args(sys.argv[1:]); "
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


# -- stills (headless Chromium) -----------------------------------------------------------
@pytest.fixture(scope="module")
def renders(manip, tmp_path_factory):
    import meshcat
    from PIL import Image
    from pmstiff import viewer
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
    from pmstiff import viewer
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
    from pmstiff import viewer
    img, camera, shape = renders
    target, magnified = _expected_platform_joints(manip, POSE3, CASE3["wrench"], 2000.0)
    np.testing.assert_allclose(shape.centre_lines[:, -1], target, rtol=0, atol=1e-6 * magnified.min())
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
    from pmstiff import viewer
    sec = viewer.report_section(manip, tmp_path)
    assert sec.files == [tmp_path.resolve() / "viewer_case3.png"]
    assert Image.open(sec.files[0]).size == (800, 600)
    assert "![deformed pose, case 3](viewer_case3.png)" in sec.lines
    assert "z = 600 mm, β = 30°, γ = 30°" in sec.lines[0]


def test_report_section_without_chromium(manip, tmp_path, monkeypatch):
    from pmstiff import viewer
    monkeypatch.setenv("PATH", str(tmp_path))                          # no browser on PATH
    monkeypatch.delenv("PMSTIFF_CHROMIUM", raising=False)
    sec = viewer.report_section(manip, tmp_path)
    assert sec.files == [] and "apt-get install" in sec.lines[0] and not list(tmp_path.glob("*.png"))
    with pytest.raises(viewer.BrowserNotFoundError, match="chromium"):
        viewer.still(manip, POSE3, CASE3["wrench"], png_path=tmp_path / "x.png")
