"""From Ψ(s) to a timed trajectory: the joint path q(s), toppra, the trajectory, the final check."""
