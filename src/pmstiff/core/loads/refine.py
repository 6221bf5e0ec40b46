"""Springs per member until the nonlinear answer stops changing (docs/loads.md 5).

The nonlinear statics (:mod:`pmstiff.core.loads.nonlinear`) cut each member into ``n`` springs in a row.
One spring keeps the member's stiff axis on its `from` body: it does not turn with the member's own
bending, so under a moment or a large axial load the answer is off by tens of percent (docs/loads.md
5 has the figures), with no sign of it in the solution itself. The answer converges as ``n`` grows,
about as 1/n², so the change from n/2 to n springs estimates the error.

The measure, one number for a compound answer:

- K_T: max |ΔK_ij| / √(K_ii·K_jj), so the soft directions count as much as the stiff ones;
- D: max |Δd_i| / max |d_i| with d_i = √K_ii·D_i, the displacement in the stiffness' own scale
  (translations and rotations become comparable);
- the load factor reached: |Δs| / s (a limit point that moves with the discretisation).

``elements=None`` doubles n from 1 (1, 2, 4, 8, 16) until the finer answer's estimated error, the
change of one doubling over 3 (what is left after n springs when the error goes as 1/n², as it does on
every gallery machine: the changes fall fourfold per doubling), is under :data:`TOLERANCE`; that is
:attr:`Equilibrium.error`. Two coarse chains in a row that find no equilibrium stop the search (the
load is past what the machine holds: the ConvergenceError is raised), and so does the size: no n
whose augmented tree passes :data:`MAX_NV` coordinates is tried (Pinocchio 4.1 allocates nv³ tensors in
every ``pin.Data``: 6.9 GB at the 6-UPS's nv = 597 with 16 springs). ``elements=n`` solves n/2 too (n = 1: 2) and estimates how far n
is from 2n (the change n/2 → n over 4, or 1 → 2 measured). A :class:`PmStiffWarning` says when the
cap is reached unconverged or the pinned n is further than the tolerance from 2n.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from ...errors import ConvergenceError, InputError, PmStiffWarning

TOLERANCE = 5e-3                     # the estimated discretisation error the default meets
SEQUENCE = (1, 2, 4, 8, 16)          # springs per member tried by elements=None
MAX_ELEMENTS = 64
RESOLUTION = 1e-10                   # displacement differences below this (× length, or rad) are round-off
MAX_NV = 330                         # the automatic refinement's largest augmented tree (coordinates): Pinocchio
                                     # 4.1's Data holds nv³ tensors, 1 GB and 1.5 s to create at nv = 330
LIMIT_NV = 600                       # the largest at all (a pinned n): 6.9 GB of Data; 900 would be 23 GB


def check_size(name: str, n: int, nv: int, members: int) -> None:
    """Refuse an augmented tree that Pinocchio 4.1 could not hold: a ``pin.Data`` of it needs 4·nv³ doubles.

    Raises:
        InputError: ``nv`` above :data:`LIMIT_NV`, naming the springs per member and the memory it would take.
    """
    if nv > LIMIT_NV:
        per = max(1, (LIMIT_NV - (nv - 6 * n * members)) // (6 * max(members, 1)))   # each piece adds 6
        raise InputError(f"{name}: elements = {n} springs per member make a tree of {nv} coordinates, whose Pinocchio "
                         f"Data would need {4 * 8 * nv**3 / 1e9:.3g} GB (nv³ tensors in Pinocchio 4.1); expected at "
                         f"most {LIMIT_NV} coordinates: elements <= {per} here, or elements=None (docs/loads.md 5)")


def check_elements(elements) -> int | None:
    """``elements`` as given: None (automatic) or a whole number 1…64.

    Raises:
        InputError: anything else.
    """
    if elements is None:
        return None
    if isinstance(elements, bool) or not isinstance(elements, (int, np.integer)) or \
            not 1 <= elements <= MAX_ELEMENTS:
        raise InputError(f"elements = {elements!r}: expected None (refined until converged, docs/loads.md 5) "
                         f"or a whole number of springs per member, 1 to {MAX_ELEMENTS}")
    return int(elements)


def change(a, b, scale: float = 1.0) -> float:
    """The measure of the module docstring between two :class:`Equilibrium` results (b the finer);
    ``scale`` (m) is the machine's length, for the solver's resolution of the translations."""
    sa, sb = a.load_factor, b.load_factor
    ds = abs(sa - sb) / max(sa, sb, 1e-300)
    if a.limit or b.limit or ds > 1e-12:
        return float(ds)
    K = b.K_T
    d = np.sqrt(np.abs(np.diag(K)))
    dK = np.abs(a.K_T - K).max() / np.abs(np.outer(d, d)).max() if not d.all() else \
        (np.abs(a.K_T - K) / np.outer(d, d)).max()
    diff = np.abs(a.D - b.D)
    diff[np.r_[[scale] * 3, [1.0] * 3] * RESOLUTION > diff] = 0.0     # below the solver's resolution
    xb = np.abs(d * b.D).max()
    dD = (d * diff).max() / xb if xb > 0 else 0.0
    return float(max(dK, dD))


def refined(solve, elements, name: str, has_members: bool, scale: float = 1.0, estimate: bool = True,
            stacklevel: int = 4, size=None):
    """The :class:`Equilibrium` that ``solve(n)`` gives at the chosen springs per member.

    ``solve(n)`` returns the equilibrium with n springs per member (raising as it does); ``scale`` (m)
    is the machine's length; ``size(n)`` the augmented tree's coordinates with n (the automatic
    refinement stops below :data:`MAX_NV`). A machine without members needs no refinement (its springs are joints
    and actuators): n = 1, error 0.
    """
    n = check_elements(elements)
    if not has_members:
        return dataclasses.replace(solve(1), elements=1, error=0.0)
    if n is not None:
        out = solve(n)
        if not estimate:
            return dataclasses.replace(out, elements=n, error=None)
        other = solve(max(n // 2, 1) if n > 1 else 2)
        est = change(out, other, scale) if n == 1 else change(other, out, scale) / 4
        if est > TOLERANCE:
            warnings.warn(f"{name}: with elements={n} springs per member the nonlinear answer is an estimated "
                          f"{est:.2%} from {2 * n} springs (tolerance {TOLERANCE:.1%}); use elements=None to refine "
                          "until converged (docs/loads.md 5)", PmStiffWarning, stacklevel=stacklevel)
        return dataclasses.replace(out, elements=n, error=est)
    last, failure, step, best = None, None, None, None
    sequence = [k for k in SEQUENCE if k <= 2 or size is None or size(k) <= MAX_NV]
    for n in sequence:
        try:
            out = solve(n)
        except ConvergenceError as exc:          # a coarse chain may stall where a finer one finds the limit
            if failure is not None and last is None:
                raise                            # twice in a row: the load is past what the machine holds
            last, failure, step = None, exc, None
            continue
        if last is not None:
            step = change(last, out, scale)
            if step / 3 < TOLERANCE:
                return dataclasses.replace(out, elements=n, error=step / 3)
        last = best = dataclasses.replace(out, elements=n, error=None if step is None else step / 3)
    if best is None:
        raise failure
    n = sequence[-1]
    cap = "" if n == SEQUENCE[-1] else f" (more would pass {MAX_NV} coordinates, the size this refinement stops at)"
    if last is None or step is None:              # the finest failed, or had nothing to compare with
        warnings.warn(f"{name}: the nonlinear equilibrium with {best.elements} springs per member is the finest "
                      f"that converged and compared (up to {n}{cap}), so its discretisation error cannot be "
                      "estimated (Equilibrium.error is None; docs/loads.md 5)", PmStiffWarning, stacklevel=stacklevel)
        return dataclasses.replace(best, error=None)
    warnings.warn(f"{name}: with {n} springs per member{cap} the nonlinear answer's estimated error is "
                  f"{step / 3:.2%} (it changed by {step:.2%} from {n // 2}; tolerance {TOLERANCE:.1%}): "
                  "Equilibrium.error (docs/loads.md 5)", PmStiffWarning, stacklevel=stacklevel)
    return best
