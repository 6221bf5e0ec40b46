"""The redundantly actuated 2UPR–2PRU manipulator of the reference paper (Chai et al.).

Its design, closed-form kinematics (paper Eqs. 1–5), unit screws, limb compliances
(Eqs. 11, 16), the compiled batch kernel, the URDF generator and the workspace study.
"""

from pathlib import Path as _Path

from ...kernel_cache import tie as _tie

# The kernels of kernel.py and batch.py call one another: their cache is kept or dropped together.
_tie("upr_pru", [_Path(__file__).parent / m for m in ("kernel.py", "batch.py", "stiffness.py", "workspace.py")])
