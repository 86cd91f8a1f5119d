"""Benchmark-only code: the 7-D comparison baselines, suites and metrics (not in the wheel)."""
