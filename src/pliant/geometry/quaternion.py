"""Unit quaternions ``[w, x, y, z]`` (Hamilton product) and rotation-vector Jacobians (docs/algorithm.md §1.2, §1.3).

Two flavours of every per-tick operation:

* ``*_nb`` functions are numba kernels on single ``(4,)``/``(3,)`` float64 arrays. They are cheap from
  Python (~0.3 µs dispatch) and can be called from other ``@njit`` code (the DMP and controller kernels).
* The plain names (``quat_mul``, ``quat_log``, ...) are numpy functions that broadcast over leading
  axes ``(..., 4)``; use them for demonstrations, logs and tests.

Conventions (docs/algorithm.md §1.2): ``log`` first forces ``w >= 0`` (shortest rotation), so ``2 log(Q)`` is the
rotation vector ``θ k`` with ``θ ∈ [0, π]``; ``exp(r) = [cos‖r‖, sin‖r‖ r/‖r‖]``; the orientation error is
``e = 2 log(Q1 ⊗ Q̄2)``; angular velocity is in the base frame, ``Q̇ = ½ [0, ω] ⊗ Q``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant.errors import QuaternionError, ShapeError
from pliant.geometry._kernels import (  # the kernels are part of this module's API
    jr_dot_nb,
    jr_inv_nb,
    jr_nb,
    mv3_nb,
    quat_error_into,
    quat_error_nb,
    quat_exp_nb,
    quat_log_nb,
    quat_mul_nb,
    quat_to_rotmat_into,
    quat_to_rotmat_nb,
)

__all__ = [
    "jr",
    "jr_dot",
    "jr_dot_nb",
    "jr_inv",
    "jr_inv_nb",
    "jr_nb",
    "make_continuous",
    "mv3_nb",
    "quat_conj",
    "quat_error",
    "quat_error_into",
    "quat_error_nb",
    "quat_exp",
    "quat_exp_nb",
    "quat_log",
    "quat_log_nb",
    "quat_mul",
    "quat_mul_nb",
    "quat_normalize",
    "quat_to_rotmat",
    "quat_to_rotmat_into",
    "quat_to_rotmat_nb",
    "rotmat_to_quat",
    "skew",
    "slerp",
]


# ---------------------------------------------------------------------------------------------------------
# numpy functions, broadcasting over leading axes
# ---------------------------------------------------------------------------------------------------------
def _as_quat(q: ArrayLike, name: str = "quaternion") -> FloatArray:
    arr = np.asarray(q, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 4:
        raise ShapeError(f"{name}: expected shape (..., 4) in [w, x, y, z] order, got {arr.shape}")
    return arr


def _as_vec3(v: ArrayLike, name: str) -> FloatArray:
    arr = np.asarray(v, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ShapeError(f"{name}: expected shape (..., 3), got {arr.shape}")
    return arr


def quat_normalize(q: ArrayLike, tol: float | None = None) -> FloatArray:
    """Normalise quaternions; with ``tol``, raise :class:`QuaternionError` if ``|‖q‖ − 1| > tol``."""
    arr = _as_quat(q)
    n = np.linalg.norm(arr, axis=-1, keepdims=True)
    if not np.all(np.isfinite(n)) or np.any(n < 1e-12):
        raise QuaternionError("quaternion: expected finite, non-zero quaternions")
    if tol is not None:
        dev = float(np.max(np.abs(n - 1.0)))
        if dev > tol:
            raise QuaternionError(f"quaternion: expected unit norm within {tol:g}, got a deviation of {dev:.3g}")
    return arr / n


def quat_conj(q: ArrayLike) -> FloatArray:
    """Conjugate ``Q̄ = [w, −x, −y, −z]``."""
    arr = _as_quat(q)
    return arr * np.array([1.0, -1.0, -1.0, -1.0])


def quat_mul(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Hamilton product ``a ⊗ b`` (broadcasting)."""
    qa, qb = _as_quat(a, "a"), _as_quat(b, "b")
    w1, x1, y1, z1 = np.moveaxis(qa, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(qb, -1, 0)
    return np.stack(
        (
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ),
        axis=-1,
    )


def quat_log(q: ArrayLike) -> FloatArray:
    """``log(Q)`` with the shortest-path sign (docs/algorithm.md §1.2); ``(..., 3)``, norm θ/2."""
    arr = _as_quat(q)
    arr = np.where(arr[..., :1] < 0.0, -arr, arr)
    w = arr[..., 0]
    v = arr[..., 1:]
    n = np.linalg.norm(v, axis=-1)
    safe = n > 1e-12
    f = np.where(safe, np.arctan2(n, w) / np.where(safe, n, 1.0), 1.0 / np.where(safe, 1.0, w))
    return f[..., None] * v


def quat_exp(r: ArrayLike) -> FloatArray:
    """``exp(r) = [cos‖r‖, sin‖r‖ r/‖r‖]`` (docs/algorithm.md §1.2); ``(..., 4)``."""
    v = _as_vec3(r, "r")
    phi = np.linalg.norm(v, axis=-1)
    small = phi < 1e-4
    sinc = np.where(small, 1.0 - phi**2 / 6.0 + phi**4 / 120.0, np.sin(phi) / np.where(small, 1.0, phi))
    return np.concatenate((np.cos(phi)[..., None], sinc[..., None] * v), axis=-1)


def quat_error(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """Orientation error ``2 log(Q1 ⊗ Q̄2)`` [rad]; ``Q`` and ``−Q`` give the same error."""
    return 2.0 * quat_log(quat_mul(q1, quat_conj(q2)))


def quat_to_rotmat(q: ArrayLike) -> FloatArray:
    """Rotation matrices ``(..., 3, 3)`` of unit quaternions."""
    arr = _as_quat(q)
    w, x, y, z = np.moveaxis(arr, -1, 0)
    r = np.empty((*arr.shape[:-1], 3, 3))
    r[..., 0, 0] = 1 - 2 * (y * y + z * z)
    r[..., 0, 1] = 2 * (x * y - w * z)
    r[..., 0, 2] = 2 * (x * z + w * y)
    r[..., 1, 0] = 2 * (x * y + w * z)
    r[..., 1, 1] = 1 - 2 * (x * x + z * z)
    r[..., 1, 2] = 2 * (y * z - w * x)
    r[..., 2, 0] = 2 * (x * z - w * y)
    r[..., 2, 1] = 2 * (y * z + w * x)
    r[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def rpy_rotation(rpy: ArrayLike) -> FloatArray:
    """World-from-body rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` of roll, pitch, yaw [rad] about the world axes."""
    r, p, y = (float(x) for x in np.asarray(rpy, dtype=float).reshape(3))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def rotmat_to_quat(rot: ArrayLike) -> FloatArray:
    """Unit quaternion (``w ≥ 0``) of rotation matrices ``(..., 3, 3)`` (Shepperd's method)."""
    m = np.asarray(rot, dtype=np.float64)
    if m.ndim < 2 or m.shape[-2:] != (3, 3):
        raise ShapeError(f"rot: expected shape (..., 3, 3), got {m.shape}")
    tr = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    # Four candidate formulas; pick per matrix the one with the largest (best conditioned) pivot.
    d21, d02, d10 = m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]
    s01, s02, s12 = m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1]
    p0, p1 = 1 + tr, 1 + 2 * m[..., 0, 0] - tr
    p2, p3 = 1 + 2 * m[..., 1, 1] - tr, 1 + 2 * m[..., 2, 2] - tr
    cands = np.stack(
        (
            np.stack((p0, d21, d02, d10), -1),
            np.stack((d21, p1, s01, s02), -1),
            np.stack((d02, s01, p2, s12), -1),
            np.stack((d10, s02, s12, p3), -1),
        ),
        axis=-2,
    )
    pivots = np.stack((p0, p1, p2, p3), -1)
    k = np.argmax(pivots, axis=-1)
    q = np.take_along_axis(cands, k[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0.0, -q, q)


def make_continuous(quats: ArrayLike) -> FloatArray:
    """Flip signs along a sequence ``(K, 4)`` so that consecutive quaternions have ``Q_kᵀQ_{k−1} ≥ 0``."""
    arr = _as_quat(quats, "quats")
    if arr.ndim != 2:
        raise ShapeError(f"quats: expected a sequence of shape (K, 4), got {arr.shape}")
    if len(arr) < 2:
        return arr.copy()
    dots = np.sum(arr[1:] * arr[:-1], axis=-1)
    signs = np.concatenate(([1.0], np.cumprod(np.where(dots < 0.0, -1.0, 1.0))))
    return arr * signs[:, None]


def slerp(q0: ArrayLike, q1: ArrayLike, s: ArrayLike) -> FloatArray:
    """Shortest-path spherical interpolation ``Q0 ⊗ exp(s log(Q̄0 ⊗ Q1))`` for ``s ∈ [0, 1]`` (broadcasts)."""
    a, b = _as_quat(q0, "q0"), _as_quat(q1, "q1")
    r = quat_log(quat_mul(quat_conj(a), b))
    sv = np.asarray(s, dtype=np.float64)[..., None]
    return quat_mul(a, quat_exp(sv * r))


def skew(v: ArrayLike) -> FloatArray:
    """Skew matrix ``S(v)`` with ``S(v) u = v × u``; ``(..., 3, 3)``."""
    x = _as_vec3(v, "v")
    z = np.zeros(x.shape[:-1])
    return np.stack(
        (
            np.stack((z, -x[..., 2], x[..., 1]), -1),
            np.stack((x[..., 2], z, -x[..., 0]), -1),
            np.stack((-x[..., 1], x[..., 0], z), -1),
        ),
        axis=-2,
    )


def jr(e: ArrayLike) -> FloatArray:
    """``J_r(e)`` for one rotation vector ``(3,)`` (wraps :func:`jr_nb`)."""
    return jr_nb(np.ascontiguousarray(_as_vec3(e, "e"), dtype=np.float64))


def jr_inv(e: ArrayLike) -> FloatArray:
    """``J_r(e)⁻¹`` for one rotation vector ``(3,)`` (wraps :func:`jr_inv_nb`)."""
    return jr_inv_nb(np.ascontiguousarray(_as_vec3(e, "e"), dtype=np.float64))


def jr_dot(e: ArrayLike, de: ArrayLike) -> FloatArray:
    """``J̇_r(e, ė)`` for one rotation vector and its rate ``(3,)`` (wraps :func:`jr_dot_nb`)."""
    return jr_dot_nb(
        np.ascontiguousarray(_as_vec3(e, "e"), dtype=np.float64),
        np.ascontiguousarray(_as_vec3(de, "de"), dtype=np.float64),
    )
