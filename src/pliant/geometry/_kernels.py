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

# Below these angles the closed forms lose digits to cancellation; the series are exact to ~1e-18 there.
_SMALL_A = 1e-6
_SMALL_BC = 1e-2


@njit(cache=True)
def quat_mul_nb(a: FloatArray, b: FloatArray) -> FloatArray:
    """Hamilton product ``a ⊗ b`` of two ``(4,)`` quaternions."""
    out = np.empty(4)
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]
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
    phi = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    if phi < 1e-4:
        p2 = phi * phi
        sinc = 1.0 - p2 / 6.0 + p2 * p2 / 120.0
    else:
        sinc = math.sin(phi) / phi
    out = np.empty(4)
    out[0] = math.cos(phi)
    out[1] = sinc * r[0]
    out[2] = sinc * r[1]
    out[3] = sinc * r[2]
    return out


@njit(cache=True)
def quat_error_into(q1: FloatArray, q2: FloatArray, out: FloatArray) -> None:
    """``out = 2 log(Q1 ⊗ Q̄2)`` (rotation vector, rad) without allocating; invariant to either input's sign."""
    w1, x1, y1, z1 = q1[0], q1[1], q1[2], q1[3]
    w2, x2, y2, z2 = q2[0], -q2[1], -q2[2], -q2[3]
    w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    x = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2
    y = w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2
    z = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
    if w < 0.0:  # shortest path
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(x * x + y * y + z * z)
    k = 2.0 * math.atan2(n, w) / n if n > 1e-12 else 2.0 / max(w, 1e-300)  # same first-order form as log
    out[0] = k * x
    out[1] = k * y
    out[2] = k * z


@njit(cache=True)
def quat_error_nb(q1: FloatArray, q2: FloatArray) -> FloatArray:
    """Orientation error ``2 log(Q1 ⊗ Q̄2)`` (rotation vector, rad); invariant to the sign of either input."""
    out = np.empty(3)
    quat_error_into(q1, q2, out)
    return out


@njit(cache=True)
def _jr_coeffs(th: float) -> tuple[float, float, float, float, float]:
    """Coefficients a, b, c, a'/θ, b'/θ of J_r, J_r⁻¹ and J̇_r (docs/algorithm.md §1.3) with small-angle series."""
    t2 = th * th
    if th < _SMALL_A:
        a = 0.5 - t2 / 24.0
    else:
        s = math.sin(0.5 * th)
        a = 2.0 * s * s / t2  # (1 - cos θ)/θ² without cancellation
    if th < _SMALL_BC:
        b = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0
        c = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
        ap = -1.0 / 12.0 + t2 / 180.0
        bp = -1.0 / 60.0 + t2 / 1260.0
    else:
        st, ct = math.sin(th), math.cos(th)
        b = (th - st) / (t2 * th)
        c = 1.0 / t2 - math.cos(0.5 * th) / (2.0 * th * math.sin(0.5 * th))
        ap = (th * st - 2.0 * (1.0 - ct)) / (t2 * t2)
        bp = ((1.0 - ct) * th - 3.0 * (th - st)) / (t2 * t2 * th)
    return a, b, c, ap, bp


@njit(cache=True)
def _skew(v: FloatArray) -> FloatArray:
    s = np.zeros((3, 3))
    s[0, 1] = -v[2]
    s[0, 2] = v[1]
    s[1, 0] = v[2]
    s[1, 2] = -v[0]
    s[2, 0] = -v[1]
    s[2, 1] = v[0]
    return s


@njit(cache=True)
def _mm3(a: FloatArray, b: FloatArray) -> FloatArray:
    # Hand-written 3×3 product: numba's ``@`` calls BLAS, which costs ~0.3 µs per call at this size.
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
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
    a, b, _, _, _ = _jr_coeffs(math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]))
    s = _skew(e)
    return np.eye(3) - a * s + b * _mm3(s, s)


@njit(cache=True)
def jr_inv_nb(e: FloatArray) -> FloatArray:
    """``J_r(e)⁻¹ = I + ½ S(e) + c S(e)²`` (docs/algorithm.md §1.3); singular only at ‖e‖ = 2π."""
    _, _, c, _, _ = _jr_coeffs(math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]))
    s = _skew(e)
    return np.eye(3) + 0.5 * s + c * _mm3(s, s)


@njit(cache=True)
def jr_dot_nb(e: FloatArray, de: FloatArray) -> FloatArray:
    """Time derivative ``J̇_r(e, ė)`` (docs/algorithm.md §1.3), written with ``θ̇ θ = eᵀė`` so that θ = 0 is regular."""
    a, b, _, ap, bp = _jr_coeffs(math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]))
    ede = e[0] * de[0] + e[1] * de[1] + e[2] * de[2]
    s = _skew(e)
    sd = _skew(de)
    return -ap * ede * s - a * sd + bp * ede * _mm3(s, s) + b * (_mm3(sd, s) + _mm3(s, sd))


@njit(cache=True)
def quat_to_rotmat_into(q: FloatArray, r: FloatArray) -> None:
    """``r`` = rotation matrix of the unit quaternion ``q`` (3, 3), written in place."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    r[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    r[0, 1] = 2.0 * (x * y - w * z)
    r[0, 2] = 2.0 * (x * z + w * y)
    r[1, 0] = 2.0 * (x * y + w * z)
    r[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    r[1, 2] = 2.0 * (y * z - w * x)
    r[2, 0] = 2.0 * (x * z - w * y)
    r[2, 1] = 2.0 * (y * z + w * x)
    r[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True)
def quat_to_rotmat_nb(q: FloatArray) -> FloatArray:
    """Rotation matrix of a unit quaternion; ``(3, 3)``."""
    r = np.empty((3, 3))
    quat_to_rotmat_into(q, r)
    return r
