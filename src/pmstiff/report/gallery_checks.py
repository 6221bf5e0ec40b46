"""FE validation of the generic engine on every gallery machine: tables for the report and the CLI.

Linear: the OpenSees frame model built from each description (:mod:`pmstiff.fea.linear`)
against the engine's energy method (``Mechanism.deformation``) at random assembled
configurations, on every machine of :mod:`pmstiff.machines.gallery` and on variants that exercise
the rest of the format: stepped members (a hollow tube, a rectangle, then the rod) on the
3-RPS and the Tricept, and compliant joints (bearing stiffness on every passive base joint)
with compliant actuators on the 6-UPS and the Exechon. Nonlinear: the corotational model
(:mod:`pmstiff.fea.corotational`) under a load scaled up to a platform deflection of
1 % of the machine's size, where the linear model departs.

Dicts carry SI values (m, rad, N, N·m, s); Markdown tables print mm and rad.
"""

from __future__ import annotations

import time

import numpy as np
import yaml

from ..errors import ConvergenceError, InputError, PmStiffError
from ..fea.corotational import load_sweep
from ..fea.linear import DEFAULT_ELEMENTS, DEFAULT_PENALTY, deformation, penalty_study, spec_of
from ..fea.opensees import INSTALL_HINT, opensees, relative_errors
from ..machines import gallery
from .section import ReportSection, table

#: machines of the variants (docs/format.md 3.1 segments; 3.4 joint and actuator compliances)
VARIANTS = {"stepped": ("3-rps", "tricept"), "compliant": ("6-ups", "exechon")}
#: first two segments of the stepped variant (m): a tube, a rectangle; the rod takes the rest
STEPS = ({"length": 0.12, "section": {"shape": "hollow_circle", "d": 0.05, "t": 0.004}},
         {"length": 0.12, "section": {"shape": "solid_rectangle", "b": 0.04, "h": 0.025}})
BEARING = [4.0e8, 4.0e8, 9.0e8, 3.0e5, 3.0e5, float("inf")]   #: N/m, N·m/rad (assumed)
ACTUATOR = {"prismatic": 1.5e8, "revolute": 2.0e5}            #: N/m, N·m/rad (assumed)
BOUND = 1e-4


def variant(name: str, kind: str | None = None):
    """Gallery machine ``name`` as a :class:`pmstiff.Mechanism`, or its ``stepped`` or
    ``compliant`` variant (the gallery's description with the YAML's elastic data changed).

    Raises:
        InputError: unknown machine or variant.
    """

    from ..core.mechanism import Mechanism  # deferred: pinocchio
    if kind is None:
        return gallery.build(name)
    if kind not in VARIANTS:
        raise InputError(f"variant {kind!r}: expected one of {', '.join(VARIANTS)}")
    urdf_text, yaml_text = gallery.files(name)
    doc = yaml.safe_load(yaml_text)
    el = doc["elastic"]
    base = gallery.build(name)
    if kind == "stepped":
        for m in el["members"]:
            m["segments"] = [dict(s) for s in STEPS] + [{"section": m.pop("section")}]
    else:
        model = base.model
        el["joints"] = {model.names[j]: {"stiffness": list(BEARING)}
                        for j in range(1, model.njoints)
                        if model.parents[j] == 0 and model.names[j] not in base.actuators}
        el["actuators"] = {a: ACTUATOR["prismatic" if "P" in model.joints[model.getJointId(a)]
                                       .shortname()[10:11] else "revolute"]
                           for a in base.actuators}
    doc["name"] = f"{doc.get('name', name)} ({kind})"
    return Mechanism.from_texts(urdf_text, yaml.safe_dump(doc, sort_keys=False),
                                source=f"gallery {name} ({kind} variant)")


def random_configurations(mech, count: int, seed: int = 0, spread=(0.03, 0.1),
                          tries: int = 50) -> list[np.ndarray]:
    """``count`` assembled configurations near ``home``: each task coordinate moved by a
    uniform draw in ±spread (m for x, y, z; rad for rotations), or each actuator (m | rad)
    when the description names no task coordinates.

    Raises:
        ConvergenceError: fewer than ``count`` of ``tries`` draws assemble.
    """
    rng = np.random.default_rng(seed)
    home = mech.home
    if mech.task is not None:
        centre = mech.task_values(home)
    else:                                  # no task coordinates: move the actuators instead
        model = mech.model
        slides = np.array(["P" in model.joints[model.getJointId(a)].shortname()[10:11]
                           for a in mech.actuators])
        act0 = mech.actuator_values(home)
    out = []
    for _ in range(tries):
        try:
            if mech.task is not None:
                task = {c: v + rng.uniform(-1, 1) * spread[c.startswith("r")]
                        for c, v in centre.items()}
                q = mech.assemble(task=task, q0=home)
            else:
                step = np.where(slides, spread[0], spread[1]) * rng.uniform(-1, 1, len(act0))
                q = mech.assemble(actuators=act0 + step, q0=home)
            mech.deformation(q, np.ones(6))       # reject singular draws
        except PmStiffError:
            continue
        out.append(q)
        if len(out) == count:
            return out
    raise ConvergenceError(f"{mech.name}: only {len(out)} of {tries} random task values near home "
                           f"assembled; expected {count}")


def compare(mech, count: int = 3, seed: int = 0, elements: int | None = None) -> dict:
    """FE against the engine at ``count`` random configurations, random loads (±100 N, N·m).

    Returns:
        ``{"name", "poses", "error", "errors" (count,), "time_fe", "time_engine" (s per pose),
        "fe" (count, 6), "engine" (count, 6), "penalty_coefficient" c}``: the joint penalty's
        error ≈ c/penalty, measured at penalties 1e3 and 1e4 on the first pose; errors are the larger of the translation and
        rotation relative errors (:func:`pmstiff.fea.relative_errors`, translation relative
        to max(‖δt‖, ℓ·‖δθ‖), ℓ the machine's length scale).

    Raises:
        ImportError: openseespy missing. ConvergenceError: no configurations. DesignError.
    """
    elements = DEFAULT_ELEMENTS if elements is None else elements
    qs = random_configurations(mech, count, seed)
    w = np.random.default_rng([seed, 7]).uniform(-100.0, 100.0, (count, 6))
    fe, en, tf, te = [], [], [], []
    for q, wk in zip(qs, w):
        t0 = time.perf_counter()
        en.append(mech.deformation(q, wk))
        t1 = time.perf_counter()
        fe.append(deformation(mech, q, wk, elements=elements))
        tf.append(time.perf_counter() - t1)
        te.append(t1 - t0)
    errs = np.array([max(relative_errors(a, b, length=mech.length_scale)) for a, b in zip(fe, en)])
    study = penalty_study(spec_of(mech), qs[0], w[0], en[0], penalties=(1e3, 1e4),
                          elements=elements, length=mech.length_scale)
    return {"name": mech.name, "poses": count, "error": float(errs.max()), "errors": errs,
            "time_fe": float(np.median(tf)), "time_engine": float(np.median(te)),
            "fe": np.array(fe), "engine": np.array(en), "penalty_coefficient": study["coefficient"]}


def gallery_table(count: int = 3, seed: int = 0, machines=None, variants: bool = True) -> list[dict]:
    """:func:`compare` on every gallery machine (or ``machines``) and, with ``variants``, on
    the stepped and compliant variants of :data:`VARIANTS`. Each row adds ``machine`` and
    ``variant`` (None for the gallery's own description).

    Raises:
        see :func:`compare`.
    """
    names = gallery.names() if machines is None else tuple(machines)
    jobs = [(n, None) for n in names]
    if variants:
        jobs += [(n, kind) for kind, ns in VARIANTS.items() for n in ns if n in names]
    rows = []
    for n, kind in jobs:
        rows.append({"machine": n, "variant": kind, **compare(variant(n, kind), count, seed)})
    return rows


def gallery_lines(rows: list[dict]) -> tuple[list[str], list[str]]:
    """Markdown lines and one summary line of a :func:`gallery_table`."""
    lines = [f"The OpenSees frame model built from each machine's description "
             f"(ElasticTimoshenkoBeam members, {DEFAULT_ELEMENTS} elements each and one at least "
             "per segment; rigid parts by rigidLink; every joint a zeroLength element releasing "
             f"its free motions, penalty {DEFAULT_PENALTY:.0e} × the stiffest member on the others; "
             "bearing and actuator compliances as springs) against the energy method, at random "
             "assembled configurations near home with random loads (±100 N, ±100 N·m at o). "
             "Error: the larger of ‖ΔD‖/‖D‖ for translation (relative to max(‖δt‖, ℓ‖δθ‖)) and "
             "rotation.", ""]
    body = [(r["machine"], r.get("label") or r["variant"] or "gallery", r["poses"], f"{r['error']:.1e}",
             f"{BOUND:.0e}", f"{r['penalty_coefficient']:.2g}", f"{1e3 * r['time_engine']:.1f}",
             f"{1e3 * r['time_fe']:.1f}") for r in rows]
    lines += table(("machine", "description", "poses", "largest error", "bound",
                     "penalty error c (≈ c/penalty)", "engine ms/pose", "FE ms/pose"), body)
    if any(r.get("variant") for r in rows):          # a table of one description file has none
        lines += ["", "Variants: *stepped* members (a tube d 50 × t 4 mm for 120 mm, a 40 × 25 mm "
                  "rectangle for 120 mm, then the rod); *compliant*: bearing stiffness "
                  "(4e8, 4e8, 9e8 N/m; 3e5, 3e5 N·m/rad, rigid about z) on every passive base joint "
                  "and actuators of 1.5e8 N/m (2e5 N·m/rad), values assumed."]
    worst = max(r["error"] for r in rows)
    ok = "within" if worst <= BOUND else "OUTSIDE"
    summary = [f"FE vs engine on {len(rows)} machines and variants: largest relative error "
               f"{worst:.1e} ({ok} the {BOUND:.0e} bound)"]
    return lines, summary


def gallery_section(count: int = 3, seed: int = 0):
    """The report section (:class:`pmstiff.io.markdown.ReportSection`) with the table of every machine.

    With openseespy missing, a section that says so and gives the install hint.
    """
    try:
        opensees()
    except ImportError as exc:
        return ReportSection("FE check of every gallery machine (skipped)", [f"Skipped: {exc}"],
                       [f"gallery FE check skipped: openseespy missing ({INSTALL_HINT})"])
    lines, summary = gallery_lines(gallery_table(count, seed))
    return ReportSection("Finite-element check of every gallery machine (OpenSees)", lines, summary)


def nonlinear_study(mech, q=None, wrench=None, target: float = 0.01, factors=None,
                    elements: int = 4) -> dict:
    """The corotational FE against the linear model as the load grows, for any machine.

    The load is ``wrench`` (default a fixed mixed direction) scaled so that the linear
    deformation at factor 1 moves the platform by ``target`` × the machine's length scale
    (translation, or ℓ × rotation, whichever is larger).

    Returns:
        the :func:`pmstiff.fea.corotational.load_sweep` dict plus ``wrench`` (6,) (N,
        N·m, factor 1), ``q`` and ``length`` (m).

    Raises:
        ImportError: openseespy missing. PmStiffError: from the engine or the layout.
    """
    q = mech.home if q is None else np.asarray(q, float)
    w = np.array([0.6, -0.3, 1.0, 0.1, 0.2, -0.05]) if wrench is None else np.asarray(wrench, float)
    L = mech.length_scale
    D = mech.deformation(q, w)
    size = max(np.linalg.norm(D[:3]), L * np.linalg.norm(D[3:]))
    w = w * target * L / size
    factors = np.logspace(-2, 0, 9) if factors is None else factors
    out = load_sweep(mech, q, w, factors=factors, elements=elements, reference=D * target * L / size)
    return {**out, "wrench": w, "q": q, "length": L}


def nonlinear_lines(name: str, study: dict) -> list[str]:
    """Markdown lines of a :func:`nonlinear_study`."""
    w, th = study["wrench"], study["thresholds"]
    lines = [f"{name}: corotational FE (forceBeamColumn members, pins that turn with their "
             f"bodies) under the dead load F = ({', '.join(f'{v:.4g}' for v in w[:3])}) N, "
             f"M = ({', '.join(f'{v:.4g}' for v in w[3:])}) N·m at factor 1 (linear platform "
             f"deflection 1 % of ℓ = {study['length']:.3g} m), against the linear model.", ""]
    lines += table(("load factor", "translation error", "rotation error"),
                    [(f"{lam:.3g}", f"{100 * a:.3f} %", f"{100 * b:.3f} %") for lam, a, b in
                     zip(study["factors"], study["err_translation"], study["err_rotation"])])

    def say(v):
        return "never (within the sweep)" if v is None else f"at load factor {v:.3g}"
    lines += ["", f"The linear model's error passes 1 % {say(th[0.01])} and 5 % {say(th[0.05])}"
              + ("" if study["converged"] else
                 f"; the Newton solve stopped at factor {study['reached']:.3g}") + "."]
    return lines


def machine_lines(name: str, count: int = 3, seed: int = 0, fea: bool = True,
                  nonlinear: bool = False) -> list[tuple[str, list[str]]]:
    """(title, lines) of the CLI's ``validate --machine NAME|all|FILE.yaml``: the linear table
    of the machine (every machine; a description file) and its variants, and with
    ``nonlinear`` the load sweep(s).

    Raises:
        InputError: ``name`` is neither a gallery id, ``all``, nor a description file.
    """
    if name == "all" or name in gallery.names():
        names = gallery.names() if name == "all" else (name,)
        mechs = {n: None for n in names}
        rows = (lambda: gallery_table(count, seed, machines=names)) if fea else None
    else:
        mech = gallery.resolve(name)
        mechs = {mech.name: mech}
        rows = (lambda: [{"machine": mech.name, "variant": None, "label": "description file",
                          **compare(mech, count, seed)}]) if fea else None
    out = []
    if rows is not None:
        what = "every gallery machine" if name == "all" else next(iter(mechs))
        out.append((f"Finite-element check of {what} (OpenSees)", gallery_lines(rows())[0]))
    for n, mech in mechs.items() if nonlinear else ():
        out.append((f"Large deformation of {n}: corotational FE against the linear model",
                    nonlinear_lines(n, nonlinear_study(mech or variant(n)))))
    return out
