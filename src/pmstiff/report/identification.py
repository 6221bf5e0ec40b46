"""The report's identification section: the gallery 3-RPS's actuator stiffnesses fitted to synthetic
measurements (docs/identify.md), with how sure each one is and what the records cannot separate."""

from __future__ import annotations

import numpy as np

from ..identification import identify, predict, records, with_values
from ..io.markdown import ReportSection, table
from ..machines import gallery

#: The "real" machine's actuator stiffnesses (N/m) against the described 1e7 N/m, and the noise (m).
TRUE = (1.2e7, 0.9e7, 1.05e7)
NOISE = 10e-6


def identification_section(seed: int = 0, poses: int = 30) -> ReportSection:
    """Fit the gallery 3-RPS's three actuator stiffnesses (described 1e7 N/m) to ``poses`` records of a
    "real" machine with :data:`TRUE` values, three targets measured with :data:`NOISE` Gaussian noise (the
    engine of the real description as the plant; tests/fea/test_identify_fe.py uses the FE model)."""
    m = gallery.build("3-rps", actuator_stiffness=1.0e7)
    names = [f"actuator:leg{i}_p" for i in (1, 2, 3)]
    real = with_values(m, names, list(TRUE))
    rng = np.random.default_rng(seed)
    task = {"z": rng.uniform(0.6, 0.7, poses), "rx": rng.uniform(-0.1, 0.1, poses),
            "ry": rng.uniform(-0.1, 0.1, poses)}
    wrench = np.zeros((poses, 6))
    wrench[:, 2] = -3.0e4
    wrench[:, 3:5] = rng.uniform(-3.0e3, 3.0e3, (poses, 2))
    targets = [[0.2, 0.0, 0.0], [-0.1, 0.17, 0.0], [-0.1, -0.17, 0.05]]
    plan = records(m, task=task, wrench=wrench, targets=targets)
    measured = predict(real, plan) + rng.normal(scale=NOISE, size=(poses, len(targets), 3))
    fit = identify(m, plan.with_measurements(measured), names, noise=NOISE)
    rows = [(p, f"{s:.4g}", f"{t:.4g}", f"{e:.5g}", f"{100 * sd / e:.2f} %", f"{100 * (e / t - 1):+.2f} %")
            for p, s, t, e, sd in zip(fit.parameters, fit.start, TRUE, fit.estimate, fit.std_error)]
    sec = ReportSection("Identification: the elastic parameters from measurements")
    sec.lines += [f"The gallery 3-RPS as described has actuators of 1e7 N/m; a \"real\" one has {', '.join(f'{t:g}' for t in TRUE)} "
                  f"N/m. {poses} poses (z 600–700 mm, rx and ry ±0.1 rad), each under 30 kN along −z and moments "
                  f"up to 3 kN·m, three platform targets measured loaded minus unloaded with {1e6 * NOISE:g} µm "
                  "Gaussian noise; `pmstiff.identify` fits the three stiffnesses (docs/identify.md):", ""]
    sec.lines += table(("parameter", "described (N/m)", "true (N/m)", "estimate (N/m)", "σ", "error"), rows)
    sec.lines += ["", fit.verdict[0].upper() + fit.verdict[1:] + ".", ""]
    worst = max(abs(e / t - 1) for e, t in zip(fit.estimate, TRUE))
    sec.summary.append(f"identification (3-RPS actuators, {1e6 * NOISE:g} µm noise): largest error "
                       f"{100 * worst:.2f} %, residual {1e6 * fit.rms:.3g} µm")
    return sec
