"""Import toppra without the matplotlib.pyplot that it imports only for its plot helpers."""

from __future__ import annotations

from types import ModuleType

from planner.core.deferred import deferred


def import_toppra() -> ModuleType:
    """Import toppra (and its algorithm, constraint and parametrizer modules) and return it.

    toppra imports matplotlib.pyplot at import time (~0.5 s, half of importing toppra) for its
    plot helpers only; pyplot is deferred until one of them is called.
    """
    with deferred("matplotlib.pyplot"):
        import toppra
        import toppra.algorithm
        import toppra.constraint
        import toppra.parametrizer
    return toppra
