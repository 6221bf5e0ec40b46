"""Finite-element models in OpenSees (optional ``fea`` extra), independent of the stiffness model.

``pmstiff.fea.deformation(mechanism, q, wrench)`` builds the frame model of any
:class:`~pmstiff.core.mechanism.Mechanism` from its description; with a
:class:`~pmstiff.machines.upr_pru.design.Design` and a pose (z, β, γ) it builds the paper's
2UPR–2PRU the same way. The modules, bottom up: :mod:`~pmstiff.fea.spec` (what a frame is made
of), :mod:`~pmstiff.fea.layout` (members, rigid parts and joint releases at a configuration),
:mod:`~pmstiff.fea.opensees` (openseespy, option checks, error measure), :mod:`~pmstiff.fea.linear`
(the linear model), :mod:`~pmstiff.fea.stepping` (load steps), :mod:`~pmstiff.fea.corotational`
(large deformation, any mechanism), :mod:`~pmstiff.fea.paper` (the 2UPR–2PRU's Design and poses through
the linear and corotational models; :mod:`~pmstiff.fea.paper_nonlinear` is the old name of its nonlinear
half), :mod:`~pmstiff.fea.deform` (the entry point above), :mod:`~pmstiff.fea.modes` (natural frequencies by ``eigen``). OpenSees is imported on
first use.
"""

from __future__ import annotations

from .deform import cantilever_tip, convergence_study, deformation
from .modes import modes
from .opensees import DEFAULT_PENALTY, INSTALL_HINT, check_options, new_model, opensees, perpendicular, relative_errors

__all__ = ["deformation", "modes", "convergence_study", "cantilever_tip", "relative_errors", "opensees", "new_model",
           "perpendicular", "check_options", "DEFAULT_PENALTY", "INSTALL_HINT"]
