"""``identify``: elastic parameters fitted to measured displacements, with what the data cannot tell.

The parameters are fitted in logarithms (so they stay positive, and the sensitivity matrix is unit-free:
∂(measurement / noise) / ∂(log value)) by scipy's ``least_squares`` on the exact derivatives of
:class:`~pmstiff.identification.sensitivity.Sensitivity`. Directions of the log-parameters that the
records do not determine — an exact null space of the scaled sensitivity matrix (singular value below
1e-8 of the largest), or a relative standard error above 100 % — are held at their start (or where a first
fit carried them out of the records' sight) and reported in words; the fit runs in the remaining subspace. With ``nonlinear=True`` the prediction is the engine's
nonlinear equilibrium per record, fitted by rounds that hold its offset from the linear model
(:mod:`pmstiff.identification.nonlinear`).
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import least_squares
from scipy.special import chdtri

from ..atomic import atomic_path
from ..core.description.sidecar import load_yaml
from ..errors import InputError, PmStiffWarning, SingularPoseError
from .divergence import SLIP, check_far, diverged, measured_scale
from .nonlinear import refit
from .parameters import fitted_yaml, parse_parameters
from .prediction import model_options, observation, predict
from .records import Records
from .sensitivity import Sensitivity

__all__ = ["Identification", "identify", "predict", "solve", "Problem", "observation", "RANK_RTOL", "ADEQUACY"]

RANK_RTOL = 1e-8          # singular value / largest under which a direction is exactly undetermined
SHARE_EXACT = 1e-3        # component in an exact null direction that makes a parameter undetermined
SHARE_WEAK = 0.1          # component in a weak direction (relative σ > 100 %) that does
FAR_STIFFER = 100.0       # an undetermined estimate this many times its start: fitted out of the records' sight
FAR_OFF = 1000.0          # a determined estimate this many times (or this share of) its start, not fitting: not the machine
ADEQUACY = 0.999          # chi-square quantile of the weighted residual above which the model misses something


@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify` (L parameters, N records).

    Attributes:
        parameters: ``(L,)`` labels; ``units``: their units.
        start, estimate, std_error: ``(L,)`` SI values; ``std_error`` is ``inf`` where not determined.
        determined: ``(L,)`` whether each parameter is determined by the records on its own.
        correlation: ``(L, L)`` of the log-estimates (NaN rows for undetermined parameters).
        prediction, prediction_start: ``(N, rows)`` what the fitted and the described model predict.
        residual: ``(N, rows)`` measured − predicted per record (targets' x, y, z in turn, m; then the
            rotation, rad); ``record_rms`` ``(N,)`` m of the translations; ``rms`` all translations (m).
        noise: the stated σ (m) or None; ``noise_used`` the σ the errors use (stated, else estimated).
        rms_ratio: rms / stated noise (None without one); ``adequate``: the weighted residual within the
            chi-square 99.9 % quantile (None without a stated noise).
        singular_values: ``(L,)`` of the scaled sensitivity matrix ∂(y/σ)/∂log v at the estimate;
            ``condition`` σ₁/σ_L (inf when rank deficient); ``observability`` O1–O5 (SPEC).
        undetermined: sentences naming what the records cannot tell.
        yaml_text, urdf_text: the fitted description; :attr:`mechanism` builds it; :meth:`write` writes it.
        described: the machine as described; ``specs`` the parsed parameters.
        nfev: model evaluations of the solver; ``status``: its message.
        model: "linear" or "nonlinear" (the engine's equilibrium per record); ``rounds``: the nonlinear fit's
            rounds (0 for the linear model).
    """

    parameters: tuple[str, ...]
    units: tuple[str, ...]
    start: np.ndarray
    estimate: np.ndarray
    std_error: np.ndarray
    determined: np.ndarray
    correlation: np.ndarray
    prediction: np.ndarray
    prediction_start: np.ndarray
    residual: np.ndarray
    record_rms: np.ndarray
    rms: float
    noise: float | None
    noise_used: float
    rms_ratio: float | None
    adequate: bool | None
    singular_values: np.ndarray
    condition: float
    observability: dict
    undetermined: tuple[str, ...]
    nfev: int
    status: str
    described: object = field(repr=False, compare=False)
    specs: tuple = field(repr=False, compare=False)
    model: str = "linear"
    rounds: int = 0

    @functools.cached_property
    def yaml_text(self) -> str:
        """The fitted sidecar's YAML text (the described one with the estimates; comments not kept)."""
        return fitted_yaml(self.described, self.specs, self.estimate)

    @property
    def urdf_text(self) -> str:
        return self.described.description.urdf_text

    @property
    def source(self) -> str:
        return self.described.description.source

    @functools.cached_property
    def mechanism(self):
        """The fitted :class:`pmstiff.Mechanism` (built on first use)."""
        from ..core.mechanism import Mechanism  # deferred: pinocchio
        return Mechanism.from_texts(self.urdf_text, self.yaml_text, source=f"{self.source} (fitted)")

    @property
    def verdict(self) -> str:
        """One paragraph: what is determined, and whether the residual matches the noise."""
        out = list(self.undetermined) or ["every parameter is determined by the records"]
        if self.adequate is False:
            out.append(f"the residual RMS {self.rms * 1e6:.3g} µm is {self.rms_ratio:.3g}× the stated noise "
                       f"{self.noise * 1e6:.3g} µm: the model misses a compliance (or the noise is understated)")
        elif self.adequate:
            out.append(f"the residual RMS {self.rms * 1e6:.3g} µm matches the stated noise {self.noise * 1e6:.3g} µm "
                       f"(ratio {self.rms_ratio:.3g})")
        return "; ".join(out)

    def table(self) -> str:
        """A text table: parameter, start, estimate ± σ (relative), then the verdict."""
        lines = [f"{'parameter':<32} {'start':>12} {'estimate':>12} {'sigma':>10}  unit"]
        for k, name in enumerate(self.parameters):
            rel = self.std_error[k] / self.estimate[k]
            sig = "not det." if not np.isfinite(rel) else f"{rel:.2%}"
            lines.append(f"{name:<32} {self.start[k]:>12.5g} {self.estimate[k]:>12.5g} {sig:>10}  {self.units[k]}")
        return "\n".join(lines + ["", self.verdict])

    def write(self, path: str | Path) -> tuple[Path, Path]:
        """Write the fitted sidecar to ``path`` and its URDF beside it (``<stem>.urdf``, named by the YAML's
        ``urdf`` key), both whole or neither. Returns (yaml_path, urdf_path). Raises: InputError."""
        if not isinstance(path, (str, Path)) or not str(path):
            raise InputError(f"write({path!r:.60}): expected the path of the fitted YAML (a .yaml file)")
        path = Path(path)
        if path.suffix.lower() == ".urdf":
            raise InputError(f"write({str(path)!r}): expected the YAML's path; the URDF is written beside it "
                             "(<stem>.urdf)")
        urdf_path = path.with_suffix(".urdf")
        data = load_yaml(self.yaml_text, self.source)
        data["urdf"] = urdf_path.name
        header = self.yaml_text.split("\n", 1)[0]
        text = header + "\n" + yaml.safe_dump(data, sort_keys=False, width=120, default_flow_style=None)
        # The URDF lands first: should the YAML then fail, no sidecar names a missing URDF.
        with atomic_path(path) as ty, atomic_path(urdf_path) as tu:
            tu.write_text(self.urdf_text, encoding="utf-8", newline="\n")
            ty.write_text(text, encoding="utf-8", newline="\n")
        return path, urdf_path


def _noise(value, what: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not (
            np.isfinite(value) and value > 0):
        raise InputError(f"{what} = {value!r}: expected a positive standard deviation (m; rad for rotations) or None")
    return float(value)


class Problem:
    """The weighted least-squares problem of one record set (shared by identify and design_experiment)."""

    def __init__(self, m, recs: Records, params, noise: float | None, rotation_noise: float | None):
        self.m, self.params = m, params
        self.sens = Sensitivity(m, recs.q, params)
        self.O = observation(m, recs.q, recs)
        T = recs.targets.shape[1]
        sigma_t = 1.0 if noise is None else noise
        sigma_r = rotation_noise if rotation_noise is not None else sigma_t / m.length_scale
        self.sigma = np.array([sigma_t] * 3 * T + ([sigma_r] * 3 if recs.rotation is not None else []))
        self.translation = np.arange(len(self.sigma)) < 3 * T
        self.wrench = recs.wrench
        self.start = np.log([p.start for p in params])
        self.offset = 0.0          # ``(N, rows)`` added to the linear prediction (the nonlinear fit's rounds)

    def predict(self, logv, derivative: bool = True):
        """(y ``(N, rows)`` the linear prediction plus ``offset``, ∂y/∂log v ``(N, rows, L)`` of the linear
        model or None)."""
        with np.errstate(over="ignore"):             # a value sent to inf is a rigid part: the compliance is 0
            v = np.exp(logv)
        D, dD = self.sens.deflection(v, self.wrench, derivative)
        y = np.einsum("nrj,nj->nr", self.O, D) + self.offset
        return y, (None if dD is None else np.einsum("nrj,njl->nrl", self.O, dD))

    def scaled_jacobian(self, logv) -> np.ndarray:
        """``(N·rows, L)`` ∂(y/σ)/∂log v."""
        J = self.predict(logv)[1] / self.sigma[None, :, None]
        return J.reshape(-1, J.shape[-1])


def identify(m, records: Records, parameters, noise: float | None = None, *,
             rotation_noise: float | None = None, nonlinear: bool = False,
             elements: int | None = None) -> Identification:
    """Fit elastic parameters of ``m`` to measured displacements (docs/identify.md).

    Args:
        m: the :class:`pmstiff.Mechanism` as described (its values are the start).
        records: :class:`~pmstiff.identification.records.Records` with measured displacements (loaded minus
            unloaded, so the linear model D = C_M·w applies).
        parameters: names (docs/identify.md; :func:`~pmstiff.identification.parameters.parse_parameters`),
            lists of names sharing one value, or ``{label: names}``.
        noise: the measurements' standard deviation (m), or None to estimate it from the residual.
        rotation_noise: σ of measured rotations (rad); default ``noise`` / the machine's size.
        nonlinear: predict each record by the engine's geometrically nonlinear equilibrium under its wrench
            from the unloaded pose (:meth:`pmstiff.Mechanism.equilibrium`, weight not included, as in the
            linear model) instead of D = C_M·w: for loads whose deflection departs from linear by a share
            comparable with the noise over the deflection (docs/identify.md 4). Costs some equilibria per
            record (:mod:`pmstiff.identification.nonlinear`).
        elements: the nonlinear model's springs per member; None: refined at the described values, then kept.

    Returns:
        :class:`Identification`.

    Raises:
        InputError: unknown parameter, records without measurements, too few measurements for the
            parameters, bad noise, ``nonlinear`` or ``elements``. SingularPoseError: a record's pose where K_M is singular.
        ConvergenceError: the fit diverged (parameters sent to 0 or inf: measurements in mm, say, or of the
            wrong sign, which ask for a negative compliance: :mod:`pmstiff.identification.divergence`);
            (nonlinear) a record's load passes a limit point.

    Warns:
        PmStiffWarning: (nonlinear) the rounds did not settle; a ``rotation_noise`` for records without rotations.
    """
    params = parse_parameters(m, parameters)
    if not isinstance(records, Records):
        raise InputError(f"records = {type(records).__name__}: expected pmstiff.identification.Records "
                         "(records(...) or read_records(...))")
    if records.displacement is None:
        raise InputError("records have no measured displacement (a plan); expected measurements to fit")
    if records.q.shape[1] != m.model.nq:
        raise InputError(f"records of configurations with {records.q.shape[1]} coordinates; expected {m.model.nq}, "
                         f"records made for {m.name}")
    noise, rotation_noise = _noise(noise, "noise"), _noise(rotation_noise, "rotation_noise")
    if rotation_noise is not None and records.rotation is None:
        warnings.warn(f"rotation_noise = {rotation_noise:g} rad has no effect: the records measure no rotation",
                      PmStiffWarning, stacklevel=2)
    elements = model_options(nonlinear, elements)
    prob = Problem(m, records, params, noise, rotation_noise)
    y_meas = records.displacement.reshape(len(records), -1)
    if records.rotation is not None:
        y_meas = np.concatenate([y_meas, records.rotation], 1)
    L, M = len(params), y_meas.size
    if not np.any(records.wrench):
        raise InputError(f"every one of the {len(records)} records has a zero load: nothing loads the machine, so "
                         "the displacements say nothing of its stiffness; expected the wrench each record applied "
                         "(N, N·m at o, base axes)")
    unloaded = np.flatnonzero(~np.any(records.wrench, axis=1) & np.any(y_meas, axis=1))
    if unloaded.size:
        warnings.warn(f"records {unloaded.tolist()} have a zero load and measured displacements (up to "
                      f"{np.abs(y_meas[unloaded]).max():.3g} m | rad): the model gives them none; expected each "
                      "record's wrench, loaded minus unloaded", PmStiffWarning, stacklevel=2)
    if M < L + 1:
        raise InputError(f"{len(records)} record(s) give {M} measured numbers for {L} parameters; expected more "
                         f"measurements than parameters (at least {L + 1})")
    if nonlinear:
        return refit(m, prob, records, y_meas, noise, solve, elements)
    return solve(m, prob, y_meas, noise)


def solve(m, prob: Problem, y_meas: np.ndarray, noise: float | None) -> Identification:
    """The fit of :func:`identify` for a built :class:`Problem` and measurements ``y_meas`` ``(N, rows)``
    (m, rad), checked by the caller. A study of many noise draws on one record set reuses ``prob``."""
    params = prob.params
    L, M = len(params), y_meas.size
    sig = prob.sigma[None, :]

    def decide(logv, s, statistical):
        _, sv, Vt = np.linalg.svd(prob.scaled_jacobian(logv) / s, full_matrices=False)
        keep = sv > RANK_RTOL * max(sv[0], 1e-300)
        if statistical:
            keep &= sv >= 1.0                    # a relative σ(log v) ≤ 100 % along the direction
        return sv, Vt, keep

    def fit(B, x0):
        """Least squares from ``x0`` along the columns of B: (log v, nfev, message, scale)."""
        if not B.shape[1]:
            return x0.copy(), 0, "no parameter determined", 1.0
        fun = lambda z: ((prob.predict(x0 + B @ z, False)[0] - y_meas) / sig).ravel()
        jac = lambda z: prob.scaled_jacobian(x0 + B @ z) @ B
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            sol = least_squares(fun, np.zeros(B.shape[1]), jac=jac, method="lm" if M >= B.shape[1] else "trf",
                                xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
        s = 1.0 if noise is not None else float(np.sqrt(np.sum(sol.fun ** 2) / max(M - B.shape[1], 1))) or 1.0
        return x0 + B @ sol.x, int(sol.nfev), str(sol.message), s

    sv, Vt, keep = decide(prob.start, 1.0, noise is not None)
    try:
        logv, nfev, status, s_used = fit(Vt[keep].T, prob.start)
        sv2, Vt2, keep2 = decide(logv, s_used, True)
        if keep2.sum() != keep.sum():
            # What is determined changed at the estimate: refit along what is determined there, from the
            # estimate, so that a direction the fit carried out of the records' sight (a spring fitted so stiff
            # that no record feels it) stays where the data put it rather than biasing the others from the start.
            logv, more, status, s_used = fit(Vt2[keep2].T, logv)
            nfev += more
        y_fit = prob.predict(logv, False)[0]
        J = prob.scaled_jacobian(logv) / s_used
    except SingularPoseError as exc:          # values sent to 0 or inf, where K_M is singular
        raise diverged(prob, y_meas, f"it sent the parameters where K_M is singular ({exc})") from None
    resid = y_meas - y_fit
    _, sv, Vt = np.linalg.svd(J, full_matrices=False)
    exact = sv <= RANK_RTOL * max(sv[0], 1e-300)
    keep = ~exact & (sv >= 1.0)
    B = Vt[keep].T
    cov = B @ np.diag(1.0 / sv[keep] ** 2) @ B.T if B.shape[1] else np.zeros((L, L))
    # A parameter with any share in an exact null direction is not determined on its own (a series spring
    # that holds 3 % of the compliance still leaves its partner unknown by 3 %); in a merely weak direction
    # (relative σ over 100 %) only those with a real share.
    share_exact = np.linalg.norm(Vt[exact], axis=0) if exact.any() else np.zeros(L)
    share_weak = np.linalg.norm(Vt[~exact & ~keep], axis=0) if (~exact & ~keep).any() else np.zeros(L)
    undet = (share_exact > SHARE_EXACT) | (share_weak > SHARE_WEAK)
    start = np.array([p.start for p in params])
    with np.errstate(over="ignore"):
        est = np.exp(logv)
    far = np.flatnonzero(undet & (est > FAR_STIFFER * start))
    # a spring sent out of the records' sight is reported; one the records push past infinity is an error
    check_far(prob, y_meas, logv, far, ~undet, None if noise is None else 1.0)
    se_log = np.sqrt(np.clip(np.diag(cov), 0, None))
    std = np.where(undet, np.inf, est * se_log)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se_log, se_log)
    corr[undet] = np.nan
    corr[:, undet] = np.nan
    tr = resid[:, prob.translation]
    rms = float(np.sqrt(np.mean(tr ** 2)))
    record_rms = np.sqrt(np.mean(tr ** 2, axis=1))
    ratio = adequate = None
    if noise is not None:
        ratio = rms / noise
        chi = float(np.sum((resid / sig) ** 2))
        adequate = bool(chi <= chdtri(max(M - B.shape[1], 1), 1.0 - ADEQUACY))      # the chi-square quantile
    off = [k for k in np.flatnonzero(~undet) if not 1.0 / FAR_OFF < est[k] / start[k] < FAR_OFF]
    if off and (adequate is False or not 1.0 / SLIP < measured_scale(prob, y_meas) < SLIP):
        # a stiffness 1000× off its description that does not even explain the records, or records of another
        # scale than the machine's: their units, poses or loads, not the machine
        raise diverged(prob, y_meas, "it sent " + ", ".join(f"{params[k].label} to {est[k] / start[k]:.3g}× its "
                                                            "described value" for k in off))
    sentences = _undetermined([p.label for p in params], Vt[exact].T, Vt[~exact & ~keep].T,
                              prob.scaled_jacobian(prob.start))
    went = {params[k].label: est[k] / start[k] for k in far}
    sentences = [t for t in sentences if not any(t.startswith(f"{k} is not determined:") for k in went)]
    sentences += [f"{k} is not determined: it went to {r:.3g}× its described value, where the records no longer "
                  "feel it (far stiffer than described, by more than they can tell)" for k, r in went.items()]
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
    return Identification(tuple(p.label for p in params), tuple(p.unit for p in params),
                          np.array([p.start for p in params]), est, std, ~undet, corr, y_fit,
                          prob.predict(prob.start, False)[0], resid, record_rms, rms, noise,
                          float(s_used if noise is None else noise), ratio, adequate, sv, cond,
                          observability(sv, M), tuple(sentences), int(nfev), str(status), m, params)


def observability(sv: np.ndarray, m: int) -> dict:
    """O1–O5 of singular values σ₁ ≥ … ≥ σ_L of a scaled identification Jacobian with m rows (SPEC)."""
    sv = np.asarray(sv, float)
    L = len(sv)
    top = sv[0] if sv[0] > 0 else np.inf                 # no record loads anything: every index 0, not NaN
    with np.errstate(divide="ignore"):
        return {"O1": float(np.exp(np.mean(np.log(sv))) / np.sqrt(m)) if sv.min() > 0 else 0.0,
                "O2": float(sv[-1] / top), "O3": float(sv[-1]), "O4": float(sv[-1] ** 2 / top),
                "O5": float(1.0 / np.sum(1.0 / sv)) if sv.min() > 0 else 0.0, "L": L}


def _undetermined(labels, exact: np.ndarray, weak: np.ndarray, J0: np.ndarray) -> list[str]:
    """Sentences for the null directions ``exact`` ``(L, k)`` and the weak ones ``weak`` ``(L, k')``. The
    parameters are grouped by the null-space projector (a basis of several null directions mixes them
    arbitrarily; the projector does not)."""
    out, seen = [], set()
    loaded = np.linalg.norm(J0, axis=0)
    for Nn, share, words in ((exact, SHARE_EXACT, None), (weak, SHARE_WEAK, "its relative standard error would "
                                                                             "exceed 100 %")):
        if not Nn.shape[1]:
            continue
        P = Nn @ Nn.T
        part = np.sqrt(np.clip(np.diag(P), 0, None)) > share
        linked = np.abs(P) > share ** 2 / 10
        for j in np.flatnonzero(part):
            if j in seen:
                continue
            comp, todo = [], [int(j)]
            while todo:
                k = todo.pop()
                if k in seen:
                    continue
                seen.add(k)
                comp.append(k)
                todo += [int(i) for i in np.flatnonzero(linked[k] & part) if i not in seen]
            comp.sort()
            dim = int(round(np.trace(P[np.ix_(comp, comp)])))
            names = [labels[k] for k in comp]
            if len(comp) == 1:
                why = words or ("no record loads it" if loaded[comp[0]] <= RANK_RTOL * max(loaded.max(), 1e-300)
                                else "it cannot be told from the records")
                out.append(f"{names[0]} is not determined: {why}")
            elif len(comp) == 2 and dim == 1 and P[comp[0], comp[1]] < 0 and words is None:
                out.append(f"{names[0]} and {names[1]} appear only in series: only their series value is determined")
            else:
                out.append(f"{', '.join(names)} are not separated: the records determine only {len(comp) - dim} "
                           f"combination(s) of these {len(comp)}" + (f" ({words})" if words else ""))
    return out
