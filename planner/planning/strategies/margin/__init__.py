"""The margin objective: cheap candidate, coarse estimate, bottleneck programme, witness bounds."""
