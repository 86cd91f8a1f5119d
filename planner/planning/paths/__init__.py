"""Cartesian tool paths T(s): the abstract path, the curves and their spec."""
