"""The redundantly actuated 2UPR–2PRU manipulator of the reference paper (Chai et al.).

Its design, closed-form kinematics (paper Eqs. 1–5), unit screws, limb compliances
(Eqs. 11, 16), the compiled batch kernel, the URDF generator and the workspace study.
"""
