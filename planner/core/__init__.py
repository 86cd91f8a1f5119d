"""Layer 1, no robotics: interval sets on the circle, sinusoid inequalities, pose helpers."""
