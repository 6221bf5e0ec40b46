"""The generic core: knows descriptions, Pinocchio models and elasticity, names no machine."""
