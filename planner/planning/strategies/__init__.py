"""One strategy per objective (length, margin, feasible) and `follow`, which picks one per path."""
