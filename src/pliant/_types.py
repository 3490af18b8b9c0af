"""Array type aliases shared by the whole package (one spelling for numpy's float and bool arrays)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: A float64 numpy array of any shape; docstrings state the shape and unit.
FloatArray = NDArray[np.float64]
#: A boolean numpy array of any shape.
BoolArray = NDArray[np.bool_]
#: An int64 numpy array of any shape (track ids, indices).
IntArray = NDArray[np.int64]
