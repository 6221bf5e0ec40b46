"""Shared by the viewer tests: the paper's case 3, the platform joints moved by D_M, the meshcat
processes a test left behind, the commands packed into a saved page, and a frame's first-order motion
from Pinocchio's Jacobian and the members' deflections."""

from __future__ import annotations

import base64
import contextlib
import os
import re
from pathlib import Path

import numpy as np
import pinocchio as pin

from pmstiff.core.kinematics.model import carried_by_member, is_carried
from pmstiff.data import paper_tables
from pmstiff.machines.upr_pru.stiffness import deformation

CASE3 = paper_tables()["table2_cases"][2]
POSE3 = (CASE3["z"] / 1e3, CASE3["beta"], CASE3["gamma"])
HINT = "install it: apt-get install -y --no-install-recommends chromium"


def _expected_platform_joints(manip, pose, wrench, scale):
    """A_i + scale·(δ + δθ × (A_i − o)): the platform joints moved with the platform, from D_M."""
    A, _, o = manip.link_endpoints(*pose)
    D = deformation(manip.design, *pose, wrench)
    return A + scale * (D[:3] + np.cross(D[3:], A - o)), scale * np.linalg.norm(
        D[:3] + np.cross(D[3:], A - o), axis=-1)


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


def _page_commands(path) -> list[dict]:
    """The meshcat commands packed into a saved page (what the browser replays)."""
    import umsgpack
    blobs = re.findall(r"octet-binary;base64,([A-Za-z0-9+/=]+)", Path(path).read_text())
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def _vertices(obj: dict) -> np.ndarray:
    pos = obj["geometries"][0]["data"]["attributes"]["position"]
    raw = pos["array"].data if hasattr(pos["array"], "data") else pos["array"]
    return np.frombuffer(raw, dtype=np.float32).reshape(-1, pos["itemSize"]).astype(float)


def _frame_motion(m, q, sol, frame):
    """Linear motion of a frame's origin from Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian times
    dq, plus the deflection twists of the members that carry it (docs/format.md 3.1)."""
    model, data = m.model, m.model.createData()
    fid = model.getFrameId(frame)
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    pin.updateFramePlacements(model, data)
    v, p = J[:3] @ sol.dq, data.oMf[fid].translation
    for mem in m.members:
        fa, fb = model.getFrameId(mem.from_frame), model.getFrameId(mem.to_frame)
        if is_carried(model, carried_by_member(model, fa, fb, 1e-9 * m.length_scale), fid):
            t = sol.member_twists[mem.name]
            v = v + t[:3] + np.cross(t[3:], p - data.oMf[fb].translation)
    return v
