"""Sweeps of any gallery machine through the generic engine: designs as generator parameters.

:func:`gallery_evaluator` turns a gallery machine into an :class:`~pmstiff.explore.sweep.Evaluator`:
a design is that machine's ``Params`` (``pmstiff.machines.gallery.params(name, ...)``), the sweep's
heights are the task coordinate ``z`` and its (β, γ) grid the machine's two rotational task
coordinates (for a 3-RPS ``rx`` and ``ry``), the other task coordinates held at the machine's
home pose. A machine without two rotational task coordinates but with x and y (the Delta, the
Tricept) is swept over heights × an (x, y) grid of offsets from its home pose, in m
(``sweep(..., step_m=, limit_m=)``; dimensions ``x`` and ``y``). Every pose is assembled by
the engine's batched assembly (Gauss–Newton on a wave of poses at once, each starting from
its nearest solved neighbour; some 1e4 poses a second). A pose that does not assemble counts
as unreachable, one whose K_M is singular as singular.

    from pmstiff import gallery
    from pmstiff.explore import sweep
    from pmstiff.explore.gallery_sweep import gallery_evaluator
    designs = [gallery.params("3-rps", d=d) for d in (0.03, 0.05)]
    ds = sweep(designs, [0.6, 0.7], wrench, step_deg=10, limit_deg=20, evaluator=gallery_evaluator("3-rps"))
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np

from ..checks import flag
from ..core.kinematics.assembly import assemble_grid
from ..core.mechanism import Mechanism
from ..errors import InputError
from ..machines import gallery
from .sweep import Evaluator

_ROTATIONS = ("rx", "ry", "rz")
_PLANE = ("x", "y")


def _grid(name: str, mech, angles) -> tuple[tuple[str, str], bool]:
    """(the two task coordinates of the grid, whether they are angles)."""
    task = list(mech.task_coordinates)
    rot = [c for c in task if c in _ROTATIONS]
    if angles is None:
        angles = tuple(rot[:2]) if len(rot) >= 2 else _PLANE
    if not isinstance(angles, (list, tuple)) or not all(isinstance(a, str) for a in angles):
        # a bare string would iterate into letters: "rx" read as ('r', 'x')
        raise InputError(f"gallery machine {name!r}: angles = {angles!r}; expected a pair of task coordinate "
                         f"names such as {tuple(rot[:2]) if len(rot) >= 2 else _PLANE!r}, not one string")
    angles = tuple(angles)
    if "z" in task and len(angles) == 2 and len(set(angles)) == 2:
        if set(angles) <= set(rot):
            return angles, True
        if set(angles) == set(_PLANE) and set(_PLANE) <= set(task):
            return angles, False
    raise InputError(f"gallery machine {name!r} (task coordinates {task}): a sweep over heights z needs z and "
                     f"a grid of two of rx, ry, rz, or of x and y, among them; got angles = {angles!r}")


def gallery_evaluator(name: str, angles: tuple[str, str] | None = None, frequency: bool = False,
                      masses: str = "") -> Evaluator:
    """The sweep evaluator of gallery machine ``name``.

    Args:
        frequency: also the lowest natural frequency (Hz) at each valid pose
            (:meth:`pmstiff.Mechanism.modes`, one eigen solve per pose), the dataset's ``frequency``.
        masses: YAML text appended to the machine's sidecar for the modes, e.g. a ``payload`` key
            (docs/format.md 3.7) added to the generator's assumed masses (steel members, a steel plate).
        angles: the two task coordinates of the sweep's grid: two of rx, ry, rz (they stand for
            the dataset's β and γ, in deg) or x and y (the dataset's ``x`` and ``y``, offsets
            from the home pose in m). Default: the machine's first two rotational task
            coordinates, or x and y if it has fewer than two.

    Raises:
        InputError: unknown machine, ``angles`` not a pair of names (a bare string too) or a grid its
            task coordinates do not have, ``frequency`` not True or False.
    """
    module = gallery.machine(name)
    frequency = flag(frequency, "frequency")
    angles, rotational = _grid(name, gallery.build(name), angles)

    def evaluate(design, z, beta, gamma, wrench):
        values = _values(design, name)
        values.pop("name", None)                     # a design's label, not a generator parameter
        if masses:
            urdf, yaml = gallery.files(name, **values)
            mech = Mechanism.from_texts(urdf, yaml + "\n" + masses)
        else:
            mech = gallery.build(name, **values)
        home = module.home_task(gallery.params(name, **values))
        shape = (len(z), len(beta), len(gamma))
        kappa, cause = np.full(shape, np.nan), np.ones(shape, np.int8)
        ct, cr = np.full(len(z), np.nan), np.full(len(z), np.nan)
        freq = np.full(shape, np.nan)
        for i, zi in enumerate(z):
            centre = dict(home, z=float(zi))
            a, b = (beta, gamma) if rotational else (home[angles[0]] + beta, home[angles[1]] + gamma)
            qs, where = assemble_grid(mech.linkage, centre, angles, a, b)
            if not len(qs):
                continue
            K = mech.stiffness(qs, on_invalid="nan")
            ok = np.isfinite(K).all((-1, -2))
            C = np.linalg.inv(np.where(ok[:, None, None], K, np.eye(6)))
            D = np.einsum("nij,j->ni", C, wrench)
            k_vals = np.where(ok, 1.0 / np.einsum("ni,i->n", D, wrench), np.nan)
            for n, ((j, k), v, good) in enumerate(zip(where, k_vals, ok)):
                kappa[i, j, k], cause[i, j, k] = (v, 0) if good else (np.nan, 2)
                if frequency and good:
                    freq[i, j, k] = mech.modes(qs[n], 1).frequencies[0]
            if ok.any():
                sym = (C[ok] + np.swapaxes(C[ok], -1, -2)) / 2
                ct[i] = float(np.linalg.eigvalsh(sym[:, :3, :3])[:, -1].max())
                cr[i] = float(np.linalg.eigvalsh(sym[:, 3:, 3:])[:, -1].max())
        return (kappa, cause, ct, cr, freq) if frequency else (kappa, cause, ct, cr)

    def fields(design) -> dict:
        return {k: (float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else
                    None if v is None else str(v)) for k, v in _values(design, name).items()}

    def digest(design) -> str:
        # the parameters only; an unset one as the text "None", as digests have always been written
        values = {k: "None" if v is None else v for k, v in fields(design).items() if k != "name"}
        key = sorted(values.items()) + ([masses] if masses else [])
        return hashlib.sha256(repr(key).encode()).hexdigest()[:12]

    if rotational:
        return Evaluator(f"gallery:{name} ({angles[0]}, {angles[1]} as beta, gamma)", evaluate, fields, digest)
    return Evaluator(f"gallery:{name} ({angles[0]}, {angles[1]} offsets from home)", evaluate, fields, digest,
                     axes=angles, axis_unit="m", positive_heights=False)


def _values(design, name: str) -> dict:
    """A design's generator parameters as a dict (a ``gallery.params`` record or a mapping).

    Raises:
        InputError: anything else."""
    if dataclasses.is_dataclass(design) and not isinstance(design, type):
        return dataclasses.asdict(design)
    if isinstance(design, dict):
        return dict(design)
    raise InputError(f"design {design!r:.60}: expected the generator parameters of {name!r} as a dict or "
                     f"pmstiff.gallery.params({name!r}, ...)")
