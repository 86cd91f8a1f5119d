"""The score of a Ψ(s): the objective, the margin per state and its compiled kernels."""
