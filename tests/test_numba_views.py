"""The reshape-free views of pliant._numba_views equal NumPy's reshape (shape, strides, memory) inside numba code."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from pliant._numba_views import view2d, view3d


@njit(cache=False)
def _views(flat, start, a, b, c):
    return view2d(flat[start:], a, b), view3d(flat[start:], a, b, c)


@pytest.mark.parametrize(("start", "a", "b", "c"), [(0, 3, 4, 2), (5, 1, 7, 3), (2, 6, 1, 1), (0, 0, 3, 2)])
def test_views_equal_reshape_and_share_memory(start, a, b, c):
    flat = np.arange(200.0)
    v2, v3 = _views(flat, start, a, b, c)
    np.testing.assert_array_equal(v2, flat[start : start + a * b].reshape(a, b))
    np.testing.assert_array_equal(v3, flat[start : start + a * b * c].reshape(a, b, c))
    assert v2.flags.c_contiguous and v3.flags.c_contiguous
    assert v2.strides == (8 * b, 8) and v3.strides == (8 * b * c, 8 * c, 8)
    if a * b:
        v2[0, 0] = -1.0  # a view, not a copy
        assert flat[start] == -1.0


def test_views_keep_the_owner_alive_and_read_only_stays_read_only():
    flat = np.arange(24.0)
    v2, _ = _views(flat, 0, 4, 6, 1)
    del flat
    assert v2.base is not None and v2[3, 5] == 23.0
    ro = np.arange(24.0)
    ro.flags.writeable = False
    with pytest.raises(ValueError, match="read-only"):
        _views(ro, 0, 4, 6, 1)[0][0, 0] = 1.0


def test_a_non_contiguous_input_is_a_type_error():
    with pytest.raises(Exception, match="C-contiguous 1-D"):
        _views(np.arange(40.0)[::2], 0, 2, 2, 2)
