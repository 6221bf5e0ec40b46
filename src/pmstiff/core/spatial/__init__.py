"""Spatial algebra: twists and wrenches, their transport, unit screws, reciprocal complements, load checks."""
