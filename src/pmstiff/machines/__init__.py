"""Machines built on the generic core; each knows its own geometry and closed forms."""
