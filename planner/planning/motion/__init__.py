"""Free motions in joint space: the 7-D checker, OMPL, the timed free motion, reach goals."""
