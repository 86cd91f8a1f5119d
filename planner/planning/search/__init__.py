"""The OMPL search for Ψ(s): its types, the exact motion check, roadmaps, the backend, smoothing."""
