"""The tool point (docs/format.md 2.4): where on the platform the machine works, and the results carried there.

Every result of the stiffness model is at o, the platform frame's origin, base axes, linear first. The
tool sits on the platform body, so a twist at o carries to the tool by v_t = v_o + ω × r and a wrench at
the tool to o by m_o = m_t + r × f, with r = p_tool − p_o (base axes, m) at the configuration
(:func:`pmstiff.core.spatial.screws.twist_shift_matrix`). Without a ``tool`` key the tool is o itself.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
from scipy.spatial.transform import Rotation

from ...errors import InputError, PmStiffWarning
from ..description.elastic_spec import LONG_M
from ..spatial.screws import shift_twist, shift_wrench, twist_shift_matrix

#: The points a result can be asked at: ``"o"`` (the platform frame's origin) or ``"tool"``.
AT = ("o", "tool")
#: A tool offset farther from o than this many machine sizes, or than :data:`LONG_M` (m), looks like mm.
FAR = 100.0


def check_at(at) -> str:
    """``at`` as given, if it is one of :data:`AT`.

    Raises:
        InputError: anything else.
    """
    if not isinstance(at, str) or at not in AT:
        raise InputError(f"at = {at!r}: expected 'o' (the platform frame's origin) or 'tool' (the tool point "
                         "of the YAML's `tool` key, o without one)")
    return at


def check(mech) -> None:
    """A ``tool.frame`` must ride on the platform's body (the carrying is rigid-body).

    Raises:
        InputError: naming the file, the key and both frames' bodies.

    Warns:
        PmStiffWarning: a ``tool.offset`` over :data:`FAR` machine sizes or over :data:`LONG_M` (m) from o
            (mm typed for m), a ``tool.rpy`` angle past 2π (degrees typed for radians).
    """
    tool = mech.description.tool
    if tool is None:
        return
    if tool.frame is None:
        _check_units(mech, tool)
        return
    model = mech.model
    jt = model.frames[mech.frame_id(tool.frame)].parentJoint
    jp = model.frames[mech.frame_id(mech.platform_frame)].parentJoint
    if jt != jp:
        raise InputError(f"{mech.description.source}: key tool.frame: frame {tool.frame!r} moves with joint "
                         f"{model.names[jt]!r}, the platform {mech.platform_frame!r} with {model.names[jp]!r}; "
                         "expected a frame fixed to the platform's body")


def _check_units(mech, tool) -> None:
    where = mech.description.source
    far = float(np.linalg.norm(tool.offset))
    limit = min(FAR * mech.length_scale, LONG_M)
    if far > limit:
        # stacklevel 5: here, check, Mechanism.__init__, from_texts | load, the user's call
        warnings.warn(f"{where}: key tool.offset: {list(tool.offset)} is {far:g} m from the platform frame's "
                      f"origin, over {limit:.3g} m ({FAR:g} machine sizes of {mech.length_scale:.3g} m, at most "
                      f"{LONG_M:g} m): tool.offset is in m (in mm?)", PmStiffWarning, stacklevel=5)
    turns = [a for a in tool.rpy if abs(a) > 2 * np.pi]
    if turns:
        warnings.warn(f"{where}: key tool.rpy: {list(tool.rpy)} has {turns[0]:g} rad, past 2π: tool.rpy is in "
                      "rad (in degrees?)", PmStiffWarning, stacklevel=5)


def local_pose(mech) -> tuple[np.ndarray, np.ndarray]:
    """The tool's pose in the platform frame: position ``(3,)`` (m) and rotation ``(3, 3)``."""
    tool = mech.description.tool
    if tool is None:
        return np.zeros(3), np.eye(3)
    if tool.frame is None:
        return np.array(tool.offset, float), Rotation.from_euler("xyz", tool.rpy).as_matrix()
    model = mech.model
    oMp = model.frames[mech.frame_id(mech.platform_frame)].placement
    oMt = model.frames[mech.frame_id(tool.frame)].placement
    pMt = oMp.actInv(oMt)                              # both in their common parent joint's frame
    return np.array(pMt.translation), np.array(pMt.rotation)


def pose(mech, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tool position ``(N, 3)`` (m), rotation ``(N, 3, 3)`` and r = p_tool − p_o ``(N, 3)`` (m, base axes)
    at configurations ``qs`` ``(N, nq)``; NaN rows where ``qs`` is not finite.

    Raises:
        InputError: no ``platform`` frame.
    """
    if mech.platform_frame is None:
        raise InputError(f"{mech.description.source}: no key platform; expected `platform: FRAME` to place a tool")
    qs = np.asarray(qs, float).reshape(-1, mech.model.nq)
    ok = np.isfinite(qs).all(1)
    safe = np.where(ok[:, None], qs, mech.start)
    fb = mech.frame_batch(safe, (mech.frame_id(mech.platform_frame),), jacobians=False)
    p_o, R_o = fb.p[:, 0], fb.R[:, 0]
    offset, R_local = local_pose(mech)
    r = np.einsum("nij,j->ni", R_o, offset)
    p, R = p_o + r, R_o @ R_local
    nan = ~ok
    p[nan], R[nan], r[nan] = np.nan, np.nan, np.nan
    return p, R, r


def lever(mech, q) -> np.ndarray:
    """r = p_tool − p_o, ``(3,)`` or ``(N, 3)`` (m, base axes) at ``q`` ``(nq,)`` or ``(N, nq)``."""
    q = np.asarray(q, float)
    r = pose(mech, q)[2]
    return r[0] if q.ndim == 1 else r


def wrench_to_o(mech, q, wrench) -> np.ndarray:
    """A wrench at the tool (N, N·m, base axes) as the same load at o: (f; m_t + r × f)."""
    return shift_wrench(wrench, -lever(mech, q))


def twist_to_tool(mech, q, twist) -> np.ndarray:
    """A (small) twist at o as the tool's: (v + ω × r; ω), m | rad."""
    return shift_twist(twist, lever(mech, q))


def stiffness_to_tool(mech, q, K) -> np.ndarray:
    """K at o ``(…, 6, 6)`` as K at the tool, T⁻ᵀ·K·T⁻¹ (N/m, N, N·m/rad)."""
    Ti = twist_shift_matrix(-lever(mech, q))                       # T(r)⁻¹ = T(−r)
    return np.swapaxes(Ti, -1, -2) @ K @ Ti


def compliance_to_tool(mech, q, C) -> np.ndarray:
    """C at o ``(…, 6, 6)`` as C at the tool, T·C·Tᵀ (m/N, 1/N, rad/(N·m))."""
    T = twist_shift_matrix(lever(mech, q))
    return T @ C @ np.swapaxes(T, -1, -2)


def checked(mech, q, on_invalid: str) -> np.ndarray:
    """``q`` checked as the stiffness methods check it (assembled; NaN rows with ``on_invalid="nan"``)."""
    return mech.check_q(q, batch=True, assembled=True, on_invalid=on_invalid)


def modes_to_tool(mech, q, modes):
    """:class:`pmstiff.core.modes.mode_record.Modes` with its shapes (platform twists at o) as the tool's twists,
    ``at="tool"``; the rest of the record as it is."""
    return dataclasses.replace(modes, shapes=shift_twist(modes.shapes, lever(mech, q)), at="tool")
