"""``deform --gravity`` and ``deform --nonlinear``: the machine under its weight and large loads
(docs/loads.md), for the 2UPR–2PRU (through its ``Manipulator(design).mechanism``) and ``--machine``.

Command-line units: gravity in m/s² (base axes), D_M in mm and rad. What each option adds to the
``deform --json`` document (``pmstiff.deform/1``): ``"gravity_m_s2"`` (three numbers) with
``--gravity``, ``"nonlinear"`` (see :func:`nonlinear_document`) with ``--nonlinear``.
"""

from __future__ import annotations

import numpy as np

from ..core.spatial.screws import twist_words
from ..errors import InputError
from ..report.section import percent_differences
from .args import parse_wrench

#: ``--gravity`` without a value: standard gravity along the base's −z (m/s²).
STANDARD_GRAVITY = (0.0, 0.0, -9.81)
#: Springs per member of ``--nonlinear`` unless ``--elements`` says otherwise: None, refined until the
#: estimated error is under 0.5 % (``Mechanism.equilibrium``, docs/loads.md 5).
DEFAULT_ELEMENTS = None
DEFAULT_STEPS = 10
_TO_CLI = np.array([1e3, 1e3, 1e3, 1.0, 1.0, 1.0])


def add_arguments(p) -> None:
    """``--gravity[=gx,gy,gz]``, ``--nonlinear``, ``--elements N``, ``--steps N`` on ``deform``."""
    p.add_argument("--gravity", nargs="?", const="standard", metavar="GX,GY,GZ",
                   help="include the machine's own weight (masses of docs/format.md 3.7): standard gravity "
                   "9.81 m/s² along the base's -z, or the given vector in m/s², base axes (default: off); with a "
                   "zero --wrench, the weight alone")
    p.add_argument("--nonlinear", action="store_true",
                   help="also solve the geometrically nonlinear equilibrium and print it beside the linear D_M")
    p.add_argument("--elements", metavar="N", help="with --nonlinear: springs per member (default: refined until "
                   "the estimated error is under 0.5 %%; a pinned N warns when it is further than that from 2N)")
    p.add_argument("--steps", metavar="N", help=f"with --nonlinear: load steps (default {DEFAULT_STEPS})")


def parse_gravity(text: str | None) -> np.ndarray | None:
    """``None`` (off), ``"standard"`` or ``"gx,gy,gz"`` (m/s²) → ``(3,)`` or None.

    Raises:
        InputError: not three comma-separated finite numbers.
    """
    if text is None:
        return None
    if text == "standard":
        return np.array(STANDARD_GRAVITY)
    try:
        g = np.array([float(v) for v in text.split(",")])
    except ValueError:
        g = None
    if g is None or g.shape != (3,) or not np.isfinite(g).all():
        raise InputError(f"--gravity={text}: expected three comma-separated finite numbers gx,gy,gz "
                         "(m/s², base axes), e.g. --gravity=0,0,-9.81, or --gravity alone for that")
    return g


def wrench_of(text: str, gravity) -> np.ndarray:
    """``deform``'s ``--wrench`` (N, N·m): non-zero unless ``gravity`` (m/s², or None) is on, where a zero
    wrench asks for the weight alone (D_M, no κ).

    Raises:
        InputError: malformed, or zero without ``--gravity``.
    """
    w = parse_wrench(text)
    if gravity is None and not w.any():
        raise InputError(f"--wrench {text}: expected a non-zero load (the stiffness index kappa = "
                         "1/(W_M^T C_M W_M) needs one); add --gravity for the deflection under the machine's "
                         "own weight alone")
    return w


def _whole(text: str | None, flag: str, default: int | None, limit: int) -> int | None:
    if text is None:
        return default
    try:
        n = int(text)
    except ValueError:
        n = 0
    if not 1 <= n <= limit:
        raise InputError(f"{flag} {text}: expected a whole number from 1 to {limit}")
    return n


def options(args) -> tuple[np.ndarray | None, tuple[int | None, int] | None]:
    """``(gravity (3,) or None, (elements or None, steps) or None)`` of the command line.

    Raises:
        InputError: bad values, or ``--elements`` / ``--steps`` without ``--nonlinear``.
    """
    gravity = parse_gravity(getattr(args, "gravity", None))
    if not getattr(args, "nonlinear", False):
        given = [f"--{n}" for n in ("elements", "steps") if getattr(args, n, None) is not None]
        if given:
            raise InputError(f"{', '.join(given)}: options of --nonlinear (add --nonlinear)")
        return gravity, None
    from ..core.loads.nonlinear import MAX_STEPS  # deferred: numba, which a linear deform does not need
    return gravity, (_whole(args.elements, "--elements", DEFAULT_ELEMENTS, 64),
                     _whole(args.steps, "--steps", DEFAULT_STEPS, MAX_STEPS))


def active(args) -> bool:
    """Whether ``deform`` goes through the loads of docs/loads.md (``--gravity`` or ``--nonlinear``)."""
    return getattr(args, "gravity", None) is not None or bool(getattr(args, "nonlinear", False))


def linear_cli(mech, q, w, gravity, at: str = "o") -> np.ndarray:
    """The linear D_M (mm, rad) with the weight under ``gravity`` (m/s²) or without (None), at ``at``."""
    return mech.deformation(q, w, gravity=gravity, at=at) * _TO_CLI


def nonlinear_document(mech, q, w, gravity, elements: int | None, steps: int, D_lin_cli, at: str = "o") -> dict:
    """The nonlinear equilibrium beside the linear D_M (mm, rad): ``{"elements", "estimated_error", "steps",
    "load_factor", "limit", "message", "translation_mm", "rotation_rad", "difference_percent",
    "limit_load", "limit_mode", "limit_mode_words"}``.

    ``elements``: the springs per member used (refined when ``elements`` is None); ``estimated_error``
    its estimated discretisation error (relative, ``Equilibrium.error``).

    At a limit point (``limit``) ``limit_load`` is ``{"force_N", "moment_Nm"}``, the load factor × the
    wrench (and the weight, with gravity, scales with it), ``limit_mode`` the platform's motion there
    (6 numbers at ``at``, o or the tool, base axes, m and rad, largest 1) and ``limit_mode_words`` it in words; all three
    ``null`` when the full load was reached.

    ``difference_percent``: each component's (nonlinear − linear) in % of the largest linear
    translation (first three) or rotation (last three), the linear D_M taken at the load factor
    reached (the whole load, weight included, scales with it); ``null`` for a kind whose linear
    part is round-off (:func:`pmstiff.report.section.percent_differences`).
    """
    eq = mech.equilibrium(q, w, gravity=gravity, steps=steps, elements=elements, at=at)
    D = eq.D * _TO_CLI
    lin = eq.load_factor * np.asarray(D_lin_cli, float)
    if not np.isfinite(np.concatenate([D, lin])).all():
        raise InputError("the nonlinear deformation at this pose is not a finite number: expected a regular pose")
    diff = percent_differences(lin, D, 1e3 * mech.length_scale)
    limit_load = limit_mode = words = None
    if eq.limit:
        w_lim = eq.load_factor * np.asarray(w, float)
        limit_load = {"force_N": list(map(float, w_lim[:3])), "moment_Nm": list(map(float, w_lim[3:]))}
        mode = getattr(eq, "limit_mode", None)
        if mode is not None:
            limit_mode, words = list(map(float, mode)), twist_words(mode, mech.length_scale)
    return {"elements": int(eq.elements), "estimated_error": None if eq.error is None else float(eq.error),
            "steps": steps, "load_factor": float(eq.load_factor), "limit": bool(eq.limit),
            "message": eq.message, "translation_mm": list(map(float, D[:3])), "rotation_rad": list(map(float, D[3:])),
            "difference_percent": [float(v) if np.isfinite(v) else None for v in diff],
            "limit_load": limit_load, "limit_mode": limit_mode, "limit_mode_words": words}


def limit_words(n: dict, gravity) -> str:
    """The limit load of :func:`nonlinear_document` ``n`` in N and N·m and the platform's motion there."""
    w = n["limit_load"]
    text = (f"limit load F = ({', '.join(f'{v:.4g}' for v in w['force_N'])}) N, "
            f"M = ({', '.join(f'{v:.4g}' for v in w['moment_Nm'])}) N·m at o, base axes"
            + (f", with {n['load_factor']:.4g} × the machine's weight" if gravity is not None else ""))
    if n["limit_mode_words"]:
        text += f"; the platform's motion there: {n['limit_mode_words']}"
    return text


def lines(gravity, D_lin_cli, nonlinear: dict | None) -> list[str]:
    """The text ``deform`` prints about the weight and the nonlinear solution."""
    out = []
    if gravity is not None:
        out.append(f"gravity: ({', '.join(f'{v:g}' for v in gravity)}) m/s², base axes: D_M includes the "
                   "machine's own weight (docs/format.md 3.7)")
    if nonlinear is None:
        return out
    n = nonlinear
    err = n.get("estimated_error")
    head = (f"nonlinear equilibrium ({n['elements']} springs per member"
            + (f", estimated error {100 * err:.2g} %" if err is not None else "") + f", {n['steps']} load steps): ")
    if n["limit"] and n.get("limit_load"):
        out.append(head + f"a limit point at load factor {n['load_factor']:.6g} (the tangent stiffness loses "
                   "positive definiteness there)")
        out.append("  " + limit_words(n, gravity))
    else:
        out.append(head + f"load factor reached {n['load_factor']:.6g} ({n['message']})")
    s = n["load_factor"]
    out.append("               linear" + (f" × {s:.6g}" if s < 1 else "         ") + "  nonlinear      difference "
               "(% of the largest linear translation | rotation)")
    D = n["translation_mm"] + n["rotation_rad"]
    names = ("dx (mm)", "dy (mm)", "dz (mm)", "dtheta (rad)", "dphi (rad)", "dpsi (rad)")
    for name, a, b, d in zip(names, s * np.asarray(D_lin_cli, float), D, n["difference_percent"]):
        out.append(f"  {name:<12} {a:14.6e} {b:14.6e} " + (f"{'/':>10}" if d is None else f"{d:+10.3f} %"))
    if None in n["difference_percent"]:
        out.append("  (/: the linear value of that kind is round-off, no percentage)")
    return out
