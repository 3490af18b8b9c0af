"""Numba kernels on single ``[w, x, y, z]`` quaternions and 3-vectors (conventions: :mod:`.quaternion`).

Callable from Python (~0.3 µs dispatch) and from other ``@njit`` code: the DMP kernel and the controller's
task-torque kernel use them. ``*_into`` variants write into a given array so a per-tick kernel allocates
nothing.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pliant._types import FloatArray
from pliant.geometry._tuples import (
    jr_dot_t,
    jr_inv_t,
    jr_t,
    quat_error_t,
    quat_exp_t,
    quat_mul_t,
    quat_to_rotmat_t,
)


@njit(cache=True)
def quat_mul_nb(a: FloatArray, b: FloatArray) -> FloatArray:
    """Hamilton product ``a ⊗ b`` of two ``(4,)`` quaternions."""
    w, x, y, z = quat_mul_t((a[0], a[1], a[2], a[3]), (b[0], b[1], b[2], b[3]))
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = w, x, y, z
    return out


@njit(cache=True)
def quat_log_nb(q: FloatArray) -> FloatArray:
    """``log(Q)`` with the shortest-path sign (``‖log‖ = θ/2``); ``(3,)``."""
    s = 1.0 if q[0] >= 0.0 else -1.0
    w = s * q[0]
    n = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    # atan2(n, w)/n -> 1/w as n -> 0; the first-order form keeps the map continuous (no 1e-12 cut-off jump).
    f = math.atan2(n, w) / n if n > 1e-12 else 1.0 / w
    out = np.empty(3)
    out[0] = s * f * q[1]
    out[1] = s * f * q[2]
    out[2] = s * f * q[3]
    return out


@njit(cache=True)
def quat_exp_nb(r: FloatArray) -> FloatArray:
    """``exp(r) = [cos‖r‖, sin‖r‖ r/‖r‖]`` for ``r ∈ R³``; ``(4,)``."""
    w, x, y, z = quat_exp_t(r[0], r[1], r[2])
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = w, x, y, z
    return out


@njit(cache=True)
def quat_error_into(q1: FloatArray, q2: FloatArray, out: FloatArray) -> None:
    """``out = 2 log(Q1 ⊗ Q̄2)`` (rotation vector, rad) without allocating; invariant to either input's sign."""
    out[0], out[1], out[2] = quat_error_t(q1, q2)


@njit(cache=True)
def quat_error_nb(q1: FloatArray, q2: FloatArray) -> FloatArray:
    """Orientation error ``2 log(Q1 ⊗ Q̄2)`` (rotation vector, rad); invariant to the sign of either input."""
    out = np.empty(3)
    quat_error_into(q1, q2, out)
    return out


@njit(cache=True)
def _mat3(t: tuple[float, ...]) -> FloatArray:
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = t[3 * i + j]
    return out


@njit(cache=True)
def mv3_nb(a: FloatArray, v: FloatArray) -> FloatArray:
    """3×3 matrix times 3-vector without BLAS (cheap inside other kernels)."""
    out = np.empty(3)
    for i in range(3):
        out[i] = a[i, 0] * v[0] + a[i, 1] * v[1] + a[i, 2] * v[2]
    return out


@njit(cache=True)
def jr_nb(e: FloatArray) -> FloatArray:
    """``J_r(e) = I − a S(e) + b S(e)²`` (docs/algorithm.md §1.3); maps ``−ė`` to ω for ``Q = exp(−½e) ⊗ Q_g``."""
    return _mat3(jr_t(e[0], e[1], e[2]))


@njit(cache=True)
def jr_inv_nb(e: FloatArray) -> FloatArray:
    """``J_r(e)⁻¹ = I + ½ S(e) + c S(e)²`` (docs/algorithm.md §1.3); singular only at ‖e‖ = 2π."""
    return _mat3(jr_inv_t(e[0], e[1], e[2]))


@njit(cache=True)
def jr_dot_nb(e: FloatArray, de: FloatArray) -> FloatArray:
    """Time derivative ``J̇_r(e, ė)`` (docs/algorithm.md §1.3), written with ``θ̇ θ = eᵀė`` so that θ = 0 is regular."""
    return _mat3(jr_dot_t(e[0], e[1], e[2], de[0], de[1], de[2]))


@njit(cache=True)
def quat_to_rotmat_into(q: FloatArray, r: FloatArray) -> None:
    """``r`` = rotation matrix of the unit quaternion ``q`` (3, 3), written in place."""
    m = quat_to_rotmat_t(q[0], q[1], q[2], q[3])
    for i in range(3):
        for j in range(3):
            r[i, j] = m[3 * i + j]


@njit(cache=True)
def quat_to_rotmat_nb(q: FloatArray) -> FloatArray:
    """Rotation matrix of a unit quaternion; ``(3, 3)``."""
    r = np.empty((3, 3))
    quat_to_rotmat_into(q, r)
    return r
