"""Small input validators shared by every layer (not part of the public API)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pliant.errors import NonFiniteError, ShapeError


def as_array(
    value: ArrayLike,
    shape: Sequence[int | None],
    name: str,
    *,
    finite: bool = True,
) -> NDArray[np.float64]:
    """Return ``value`` as a float64 array of ``shape`` (``None`` = any length), or raise.

    Raises:
        ShapeError: the shape differs; the message gives the expected and received shapes.
        NonFiniteError: ``finite`` is set and the array holds NaN or inf.
    """
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.ndim == len(shape):
        # fast path (this runs several times per control tick): no conversion, no generator
        arr = value
        for s, a in zip(shape, arr.shape, strict=True):
            if s is not None and s != a:
                raise ShapeError(f"{name}: expected shape {_fmt(shape)}, got {arr.shape}")
        if finite and arr.size and not np.isfinite(arr).all():
            raise NonFiniteError(f"{name}: expected finite values, got NaN or inf in {np.array2string(arr)}")
        return arr
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name}: expected a numeric array of shape {_fmt(shape)}, got {value!r}") from exc
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape, strict=False)):
        raise ShapeError(f"{name}: expected shape {_fmt(shape)}, got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name}: expected finite values, got NaN or inf in {np.array2string(arr)}")
    return arr


def _fmt(shape: Sequence[int | None]) -> str:
    return "(" + ", ".join("N" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
