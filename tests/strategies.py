"""Hypothesis strategies for reachable poses of the built-in designs."""

from __future__ import annotations

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

from pmstiff import Design
from pmstiff.machines.upr_pru.kinematics import assemble


@st.composite
def reachable_pose(draw, design: Design = Design(), margin: float = 1e-4):
    """(z, β, γ) in the design's ranges, reachable, with every Eq. 4 radicand above
    ``margin``·l² (away from the PRU singularity)."""
    z = draw(st.floats(*design.z_range))
    b = draw(st.floats(-design.beta_limit, design.beta_limit))
    g = draw(st.floats(-design.gamma_limit, design.gamma_limit))
    asm = assemble(design, z, b, g, on_unreachable="nan")
    assume(bool(asm.reachable) and float(np.min(asm.margin)) > margin * design.l**2)
    return z, b, g
