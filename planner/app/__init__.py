"""Layer 5: scene YAML, the plan pipeline, outputs, plots and the command line."""
