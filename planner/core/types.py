"""Array type aliases and the real-scalar test shared by the whole package (one of each)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["REAL_SCALARS", "FloatArray", "real_scalar"]

#: An array of float64 (shapes and units are given where it is used).
FloatArray = NDArray[np.float64]

#: Types of real scalars a scalar entry point takes as a float: Python and NumPy integers and
#: floats (a loop over a NumPy array yields np.float64). Booleans are not numbers here.
REAL_SCALARS = (float, int, np.floating, np.integer)


def real_scalar(x: object) -> object:
    """``float(x)`` when x is a real scalar (`REAL_SCALARS`, not a bool, or a 0-d array of
    one), else x unchanged.

    Lets the scalar fast paths (``type(x) is float``) take NumPy scalars too: call it only when
    ``type(x) is not float``, so that a Python float pays nothing.
    """
    if type(x) is np.float64:  # what iterating over a float array gives: tested first
        return float(x)
    if isinstance(x, REAL_SCALARS) and not isinstance(x, bool):
        return float(x)  # type: ignore[arg-type]
    if type(x) is np.ndarray and x.ndim == 0 and x.dtype.kind in "fiu":
        return float(x)
    return x
