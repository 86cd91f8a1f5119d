"""Tests of planner.sets.collision (a package so that basenames may repeat elsewhere)."""
