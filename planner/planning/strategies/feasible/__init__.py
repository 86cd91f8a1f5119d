"""The feasible objective: Ψ(s) by continuation, no map and no optimum."""
