"""The generic viewer: member deflection shapes against closed forms, the drawn deformed
mechanism of gallery machines (limbs meet the platform, the platform moves by scale·D), the
saved page, the command line and one headless-Chromium still."""

from __future__ import annotations

import numpy as np
import pytest

import pmstiff.machines.gallery as gallery
from pmstiff import InputError
from pmstiff.cli import entry as cli
from pmstiff.core.elasticity.elastic import Material, make_section, member_compliance, member_field, section_frame
from pmstiff.core.loads.deformed import deformed_mechanism
from tests.support import require_binary
from tests.support.beams import cantilever, wrench_at
from tests.support.viewer import HINT, _children_running_meshcat, _frame_motion, _page_commands, _vertices

# Poses away from home (task coordinates, SI) and loads with every component.
CASES = {
    "6-ups": (dict(x=0.1, y=-0.05, z=2.1, rx=0.05, ry=0.1, rz=-0.08), [500.0, -300.0, -2000.0, 40.0, 300.0, -60.0]),
    "3-rps": (dict(z=0.6, rx=np.radians(5), ry=np.radians(10)), [150.0, -80.0, -1000.0, 20.0, -15.0, 10.0]),
    "delta": (dict(x=0.1, y=-0.08, z=-1.05), [200.0, 100.0, -1000.0, 5.0, -8.0, 3.0]),
}


@pytest.fixture(scope="module")
def machines():
    out = {}
    for name, (task, w) in CASES.items():
        m = gallery.build(name)
        out[name] = (m, m.assemble(task=task), np.array(w))
    return out


# -- the member's own deflection shape ---------------------------------------------------------
def test_member_field_is_the_timoshenko_cantilever_closed_form(design):
    """A solid round member, clamped at a, loaded at b: the round link's closed form (tests/support/beams.py)."""
    rng = np.random.default_rng(3)
    mat = Material.from_moduli("steel", design.E, G=design.G)
    sec = make_section({"shape": "solid_circle", "d": design.d, "shear_coefficient": design.k_shear}, "d")
    for _ in range(3):
        a = rng.normal(size=3)
        b = a + rng.normal(size=3)
        f, m = 300 * rng.normal(size=3), 40 * rng.normal(size=3)
        x, X, u, th = member_field(a, b, section_frame(a, b, rng.normal(size=3)), [(None, sec)], mat, f, m, 17)
        points, u_ref, th_ref = cantilever(design, a, b, f, m, 17)
        np.testing.assert_allclose(X, points, atol=1e-14)
        np.testing.assert_allclose(u, u_ref, rtol=1e-10, atol=1e-12 * np.abs(u_ref).max())
        np.testing.assert_allclose(th, th_ref, rtol=1e-10, atol=1e-12 * np.abs(th_ref).max())


def test_member_field_tip_is_the_compliance_of_a_stepped_rectangular_member():
    """Tip (u, θ) = C·w, C the strain-energy compliance (Gauss–Legendre, a second method), for a
    stepped member of rectangles and a tube; the field is continuous across the steps."""
    rng = np.random.default_rng(5)
    mat = Material.from_moduli("steel", 210e9, 0.3)
    rect = make_section({"shape": "solid_rectangle", "b": 0.03, "h": 0.06}, "r")
    tube = make_section({"shape": "hollow_circle", "d": 0.05, "t": 0.004}, "t")
    for segments in ([(None, rect)], [(0.3, rect), (None, tube)], [(0.2, tube), (0.35, rect), (None, tube)]):
        a = rng.normal(size=3)
        b = a + 1.2 * rng.normal(size=3) / np.sqrt(3) + np.array([1.0, 0, 0])
        R = section_frame(a, b, rng.normal(size=3))
        w = np.r_[500 * rng.normal(size=3), 50 * rng.normal(size=3)]
        C = member_compliance(a[None], b[None], b[None], R[None], segments, mat)[0]
        x, _, u, th = member_field(a, b, R, segments, mat, w[:3], w[3:], 401)
        tip = C @ w
        np.testing.assert_allclose(np.r_[u[-1], th[-1]], tip, rtol=1e-10, atol=1e-12 * np.abs(tip).max())
        assert np.abs(u[0]).max() == 0 and np.abs(th[0]).max() == 0                # clamped
        step = np.abs(np.diff(u, axis=0)).max() / np.abs(u).max()
        assert step < 0.02                                      # no jump at a segment boundary


# -- the drawn deformed mechanism -----------------------------------------------------------------
@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.parametrize("scale", [1.0, 3e4])
def test_members_meet_the_joints_and_the_platform(machines, name, scale):
    m, q, w = machines[name]
    dm = deformed_mechanism(m, q, w, scale)
    D = m.deformation(q, w)                                  # K_M⁻¹·W, not Solution.D
    o = dm.origin
    np.testing.assert_allclose(dm.origin1 - o, scale * D[:3], rtol=1e-9, atol=1e-9 * scale * np.abs(D[:3]).max())
    np.testing.assert_allclose(dm.D, D, rtol=1e-9, atol=1e-9 * np.abs(D).max())
    # The platform's points move rigidly with D: X + scale·(δ + δθ × (X − o)).
    rigid = lambda X: X + scale * (D[:3] + np.cross(D[3:], X - o))
    mag_p = np.linalg.norm(rigid(dm.platform0) - dm.platform0, axis=-1)
    assert (np.linalg.norm(dm.platform1 - rigid(dm.platform0), axis=-1) <= 1e-6 * mag_p).all()
    tol = 1e-9 * m.length_scale
    met = {"joint": 0, "platform": 0}
    for mem in m.members:
        line0, line1 = dm.members0[mem.name], dm.members1[mem.name]
        tip0, tip1 = line0[-1], line1[-1]
        deflection = np.linalg.norm(tip1 - tip0)
        assert deflection > 0
        # The drawn tip is the `to` frame moved by Pinocchio's Jacobian·dq + the member twists.
        sol = m.solve(q, w)
        np.testing.assert_allclose(tip1 - tip0, scale * _frame_motion(m, q, sol, mem.to_frame),
                                   rtol=0, atol=1e-6 * deflection)
        assert np.linalg.norm(line1[0] - dm.frame(mem.from_frame)[1]) <= 1e-6 * max(
            deflection, np.linalg.norm(line1[0] - line0[0]))
        for k in np.flatnonzero(np.linalg.norm(dm.joints0 - tip0, axis=-1) <= tol):
            assert np.linalg.norm(dm.joints1[k] - tip1) <= 1e-6 * deflection, dm.joint_names[k]
            met["joint"] += 1
        for X in dm.platform0[np.linalg.norm(dm.platform0 - tip0, axis=-1) <= tol]:
            assert np.linalg.norm(rigid(X) - tip1) <= 1e-6 * deflection
            met["platform"] += 1
    legs = {"6-ups": 6, "3-rps": 3, "delta": 6}[name]            # every leg ends on the platform
    assert met["platform"] == legs and met["joint"] >= 1, met
    # Closures hold in the drawing (both frames drawn at one point).
    for c in m.closures:
        (a0, a1), (_, b1) = dm.frame(c.frame1), dm.frame(c.frame2)
        assert np.linalg.norm(a1 - b1) <= 1e-6 * np.linalg.norm(a1 - a0)


def _compliant(kind):
    if kind == "flexible platform":
        from tests.machines.test_compliance_machines import _flex_machine
        return _flex_machine(True)[:2]
    from pmstiff.machines.upr_pru.catalogue import Compliances
    from pmstiff.machines.upr_pru.model import Manipulator
    from pmstiff.report.idealisation import compliant_mechanism
    return compliant_mechanism(Manipulator(), (0.6, 0.45, -0.3), Compliances(), joints=True, actuators=True)


@pytest.mark.parametrize("kind", ["compliant joints and actuators", "flexible platform"])
def test_compliant_joints_actuators_and_flexible_platform_stay_closed(kind):
    """With compliant joints and actuators (the 2UPR–2PRU of the idealisation study) or a star of
    platform members, the drawing keeps every closure, member ends on their frames, o at scale·D."""
    m, q = _compliant(kind)
    w, scale = np.array([100.0, -60.0, 250.0, 40.0, 30.0, -20.0]), 1000.0
    dm = deformed_mechanism(m, q, w, scale)
    D = m.deformation(q, w)
    np.testing.assert_allclose(dm.origin1 - dm.origin, scale * D[:3], rtol=1e-9, atol=1e-9 * scale * np.abs(D[:3]).max())
    for c in m.closures:
        (a0, a1), (_, b1) = dm.frame(c.frame1), dm.frame(c.frame2)
        assert np.linalg.norm(a1 - b1) <= 1e-6 * np.linalg.norm(a1 - a0)
    for mem in m.members:
        (t0, t1), (_, f1) = dm.frame(mem.to_frame), dm.frame(mem.from_frame)
        line = dm.members1[mem.name]
        assert np.linalg.norm(line[-1] - t1) <= 1e-6 * np.linalg.norm(t1 - t0)
        assert np.linalg.norm(line[0] - f1) <= 1e-6 * np.linalg.norm(t1 - t0)


def test_base_joints_stay_and_rigid_links_keep_their_ends(machines):
    m, q, w = machines["delta"]
    dm = deformed_mechanism(m, q, w, 1e4)
    model = m.model
    for k, name in enumerate(dm.joint_names):
        if model.parents[model.getJointId(name)] == 0:
            np.testing.assert_allclose(dm.joints1[k], dm.joints0[k], atol=1e-12)     # on the base
    # Each drawn link starts at a drawn joint point (links are joint-to-point segments).
    for seg0, seg1 in zip(dm.links0, dm.links1):
        k = np.argmin(np.linalg.norm(dm.joints0 - seg0[0], axis=-1))
        assert np.linalg.norm(dm.joints0[k] - seg0[0]) < 1e-12
        assert np.linalg.norm(dm.joints1[k] - seg1[0]) <= 1e-9 * dm.size
    assert len(dm.links0) > 0 and len(dm.platform_faces) >= 1 and len(dm.base_faces) >= 1


def test_non_finite_magnification_is_refused_before_writing(machines, tmp_path):
    from pmstiff.view import mechanism as viewer_generic
    m, q, w = machines["3-rps"]
    with pytest.raises(InputError, match=r"scale = 1e\+308: the magnified deformation is not finite"):
        viewer_generic.show(m, q, w, 1e308, html=tmp_path / "big.html")
    with pytest.raises(InputError, match="scale = -1"):
        deformed_mechanism(m, q, w, -1.0)
    with pytest.raises(InputError, match="wrench is zero"):
        viewer_generic.show(m, q, np.zeros(6), html=tmp_path / "zero.html")
    assert not list(tmp_path.iterdir()) and _children_running_meshcat() == []


def test_saved_page_draws_the_scene_data(machines, tmp_path):
    from pmstiff.view import mechanism as viewer_generic
    m, q, w = machines["6-ups"]
    v = viewer_generic.show(m, q, w, 2e4, html=tmp_path / "u.html")
    assert v.closed and _children_running_meshcat() == []
    page = (tmp_path / "u.html").read_text()
    heading = "6-UPS Gough-Stewart platform: x = 100 mm, y = -50 mm, z = 2100 mm, rx = 2.86479°"
    assert v.info["title"].startswith(heading) and f"<title>{v.info['title']} — pmstiff</title>" in page
    assert "× 20000: displacements" in page and "http://127.0.0.1" not in page
    cmds = _page_commands(tmp_path / "u.html")
    T = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in cmds if c["type"] == "set_transform"}
    obj = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    dm = v.info["shape"]
    for name in dm.members:
        for state, lines in (("deformed", dm.members1), ("undeformed", dm.members0)):
            path = f"/meshcat/pmstiff/{state}/members/{name}"
            tip = T[path][:3, 3] + _vertices(obj[path])[-10:].mean(0)     # the tube's last ring
            assert np.linalg.norm(tip - lines[name][-1]) < 1e-6
    drawn = _vertices(obj["/meshcat/pmstiff/deformed/platform"]) + T["/meshcat/pmstiff/deformed/platform"][:3, 3]
    np.testing.assert_allclose(drawn, dm.platform1, atol=1e-6)                  # float32 vertices
    assert obj["/meshcat/pmstiff/arrows/force/shaft"]["materials"][0]["depthTest"] is False


def test_member_wrenches_drawn_at_their_ends_are_the_statics_of_the_6_ups(machines, tmp_path):
    """The 6-UPS is statically determinate: its six leg forces t solve G·t = W, G the legs' unit lines
    through the S centres (at o) — statics alone, no stiffness. Each drawn member wrench is t_k along
    its leg with no moment at the S centre, drawn from the member's drawn tip on the load's scale."""
    from pmstiff.view import mechanism as viewer_generic
    m, q, w = machines["6-ups"]
    v = viewer_generic.show(m, q, w, 2e4, html=tmp_path / "w.html", member_wrenches=True)
    dm, info = v.info["shape"], v.info
    o = dm.origin
    ends = {mem.name: (dm.frame(mem.from_frame)[0], dm.frame(mem.to_frame)[0]) for mem in m.members}
    e = {k: (b - a) / np.linalg.norm(b - a) for k, (a, b) in ends.items()}
    G = np.array([np.r_[e[k], np.cross(ends[k][1] - o, e[k])] for k in ends]).T
    t = np.linalg.solve(G, w)
    assert (t < 0).sum() >= 3                                           # legs in compression under −z
    largest = max(np.linalg.norm(w[:3]), np.abs(t).max())
    assert info["force_m_per_N"] == pytest.approx(0.35 * dm.size / largest, rel=1e-12)
    total = np.zeros(6)
    for k, name in enumerate(ends):
        carried = dm.member_wrenches[name]
        np.testing.assert_allclose(carried, np.r_[t[k] * e[name], 0, 0, 0], rtol=0, atol=1e-9 * np.abs(t).max())
        total += wrench_at(carried, ends[name][1], o)
        start, end = info["arrows"][f"members/{name}/force"]
        np.testing.assert_allclose(start, dm.members1[name][-1], atol=1e-12)          # at the drawn tip
        np.testing.assert_allclose(end - start, carried[:3] * info["force_m_per_N"], rtol=1e-12, atol=1e-12)
        assert f"members/{name}/moment" not in info["arrows"]             # no moment: no arrow
    np.testing.assert_allclose(total, w, rtol=0, atol=1e-9 * np.abs(w).max())
    assert "green / violet: force / moment each member carries, at its far (to) end" in info["legend"]
    cmds = _page_commands(tmp_path / "w.html")
    T = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in cmds if c["type"] == "set_transform"}
    for name in ends:                                  # the page draws them: at the tip, along the force
        M = T[f"/meshcat/pmstiff/arrows/members/{name}/force"]
        np.testing.assert_allclose(M[:3, 3], dm.members1[name][-1], atol=1e-9)
        np.testing.assert_allclose(M[:3, 1], np.sign(t[list(ends).index(name)]) * e[name], atol=1e-9)
    assert v.closed and _children_running_meshcat() == []


def test_live_viewer_on_loopback_stops_and_auto_scale(machines):
    import re

    from pmstiff.core.loads.deformed import auto_scale
    from pmstiff.view import mechanism as viewer_generic
    m, q, w = machines["3-rps"]
    with viewer_generic.show(m, q, w) as v:
        pid = v.server.proc.pid
        assert re.match(r"http://127\.0\.0\.1:\d+/static/$", v.url) and _children_running_meshcat() == [pid]
        dm = v.info["shape"]
    assert v.closed and _children_running_meshcat() == []
    # Automatic scale: the largest drawn motion near 10 % of the size (rounded down to 1-2-5),
    # or a drawn turn near 0.2 rad; and linear in the load (1e80 times the load, 1e-80 the scale).
    moved = max(np.abs(dm.joints1 - dm.joints0).max(), np.abs(dm.frames1 - dm.frames0).max()) / dm.size
    turn = dm.scale * np.linalg.norm(dm.body_twist[:, 3:], axis=-1).max()
    assert moved <= 0.1 and turn <= 0.2 and max(moved / 0.1, turn / 0.2) > 0.39
    assert auto_scale(m, q, 1e80 * w) == pytest.approx(1e-80 * dm.scale, rel=1e-9)


def test_cli_view_machine_file_and_gallery_name(tmp_path, capsys):
    urdf, yaml_path = gallery.write("3-rps", tmp_path)
    out = tmp_path / "v.html"
    assert cli.main(["view", "--machine", str(yaml_path), "--task", "z=600,rx=5,ry=10", "--wrench",
                     "0,0,-1000,0,0,0", "--scale", "500", "--html", str(out)]) == 0
    assert "3-RPS: z = 600 mm, rx = 5°, ry = 10°" in out.read_text() and "× 500: displacements" in out.read_text()
    out2 = tmp_path / "d.html"
    assert cli.main(["view", "--machine", "delta", "--member-wrenches", "--html", str(out2)]) == 0
    assert out2.stat().st_size > 10_000 and "force / moment each member carries, at its far (to) end" in out2.read_text()
    capsys.readouterr()
    out3 = tmp_path / "old.html"                           # 0.3's flag name: the same page, and one warning line
    assert cli.main(["view", "--machine", "delta", "--limb-wrenches", "--html", str(out3)]) == 0
    assert capsys.readouterr().err.strip() == ("pmstiff: warning: --limb-wrenches is deprecated since pmstiff 0.4 "
                                               "and goes in 0.5: use --member-wrenches")
    assert "force / moment each member carries, at its far (to) end" in out3.read_text()
    out3.unlink()
    for argv, message in (
            (["--machine", str(yaml_path), "--task", "z=600", "--html", str(tmp_path / "a.html")], "expected a value for each"),
            (["--machine", str(yaml_path), "--z", "600", "--html", str(tmp_path / "b.html")], "--z belongs"),
            (["--task", "z=600", "--html", str(tmp_path / "c.html")], "--task needs --machine"),
            (["--machine", "3-rps", "--scale", "1e308", "--html", str(tmp_path / "e.html")], "not finite"),
            (["--machine", "3-rps", "--mode", "1", "--member-wrenches", "--html", str(tmp_path / "f.html")],
             "expected no --member-wrenches")):
        assert cli.main(["view", *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("pmstiff: error: ") and message in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([urdf.name, yaml_path.name, "v.html", "d.html"])
    assert _children_running_meshcat() == []


# -- a still (headless Chromium) ------------------------------------------------------------------
@pytest.mark.browser
def test_still_shows_the_deformed_platform(machines, tmp_path):
    from PIL import Image

    from pmstiff.view import mechanism as viewer_generic
    from pmstiff.view.scene import project
    require_binary("chromium", HINT)
    m, q, w = machines["3-rps"]
    with viewer_generic.show(m, q, w, 300.0) as v:
        page = v.save(tmp_path / "s.html", controls=False)
        dm, camera = v.info["shape"], v.info["camera"]
    from pmstiff.view.stills import render_png
    img = np.asarray(Image.open(render_png(page, tmp_path / "s.png")).convert("RGB"), dtype=int)
    assert img.shape == (600, 800, 3) and len(np.unique(img.reshape(-1, 3), axis=0)) > 200
    # Pixels inside the drawn (deformed) platform triangle are orange (the background is grey-blue).
    centre = dm.platform1[dm.platform_faces].mean(1)                 # triangle centroids
    inner = [0.6 * dm.platform1[f] + 0.4 * c for f, c in zip(dm.platform_faces, centre)]
    px = np.round(project(camera, np.vstack(inner))).astype(int)
    warm = [(lambda p: (p[:, 0] > p[:, 1] + 20) & (p[:, 0] > p[:, 2] + 20))(
        img[r - 1:r + 2, c - 1:c + 2].reshape(-1, 3)).mean() for c, r in px]
    assert np.mean(warm) > 0.6, (px, warm)
    corner = img[560:, 700:].reshape(-1, 3)                           # background: not warm
    assert not ((corner[:, 0] > corner[:, 1] + 20) & (corner[:, 0] > corner[:, 2] + 20)).any()
