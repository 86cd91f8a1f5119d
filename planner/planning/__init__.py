"""Layer 4: Cartesian paths, feasibility maps, the (s, Ψ) search, reach motions, timing."""
