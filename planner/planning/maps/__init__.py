"""Feasible (s, Ψ) maps: arm-angle arithmetic, the maps, the sweep, connectivity, blocking."""
