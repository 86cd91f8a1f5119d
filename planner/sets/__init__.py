"""Layer 3: collision-free and feasible Ψ sets (coal world, batched checker, certified scan)."""
