"""Array type aliases shared by the whole package (one definition each)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["FloatArray"]

#: An array of float64 (shapes and units are given where it is used).
FloatArray = NDArray[np.float64]
