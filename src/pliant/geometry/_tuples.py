"""Allocation-free numba kernels on 3-vectors, 3×3 matrices and quaternions held as tuples.

A numba array of 3 or 9 numbers is a heap allocation (~20-30 ns with its release); a per-tick kernel that builds a
few dozen of them (the DMP's orientation step did 27) spends a microsecond on the allocator. Tuples live in
registers. Vectors are ``(x, y, z)``, 3×3 matrices row-major 9-tuples, quaternions ``(w, x, y, z)``.

Each function does the arithmetic of its array twin in :mod:`pliant.geometry._kernels` in the same order (the
array versions are built on these), so both give bit-identical numbers: sums are taken left to right over the
same terms, zeros included (a skew matrix's zero diagonal still enters the products, as it did in the arrays).
"""

from __future__ import annotations

import math

from numba import njit

# Below these angles the closed forms lose digits to cancellation; the series are exact to ~1e-18 there.
_SMALL_A = 1e-6
_SMALL_BC = 1e-2
_I3 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


@njit(cache=True)
def jr_coeffs(th: float) -> tuple[float, float, float, float, float]:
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


@njit(cache=True, inline="always")
def skew_t(v0, v1, v2):
    """``S(v)`` with ``S(v) w = v × w``."""
    return (0.0, -v2, v1, v2, 0.0, -v0, -v1, v0, 0.0)


@njit(cache=True, inline="always")
def mm3_t(a, b):
    """``a b`` of two 3×3 matrices."""
    return (
        a[0] * b[0] + a[1] * b[3] + a[2] * b[6], a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
        a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
        a[3] * b[0] + a[4] * b[3] + a[5] * b[6], a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
        a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
        a[6] * b[0] + a[7] * b[3] + a[8] * b[6], a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
        a[6] * b[2] + a[7] * b[5] + a[8] * b[8],
    )  # fmt: skip


@njit(cache=True, inline="always")
def mv3_t(a, v0, v1, v2):
    """``a v`` of a 3×3 matrix and a 3-vector."""
    return (
        a[0] * v0 + a[1] * v1 + a[2] * v2,
        a[3] * v0 + a[4] * v1 + a[5] * v2,
        a[6] * v0 + a[7] * v1 + a[8] * v2,
    )


@njit(cache=True, inline="always")
def _i_s_ss(ks, kss, s, ss):
    """``I + ks S + kss S²`` from ``S`` and ``S²`` (``ks = −a`` gives ``I − a S`` bit for bit: a negation is exact)."""
    return (
        _I3[0] + ks * s[0] + kss * ss[0], _I3[1] + ks * s[1] + kss * ss[1], _I3[2] + ks * s[2] + kss * ss[2],
        _I3[3] + ks * s[3] + kss * ss[3], _I3[4] + ks * s[4] + kss * ss[4], _I3[5] + ks * s[5] + kss * ss[5],
        _I3[6] + ks * s[6] + kss * ss[6], _I3[7] + ks * s[7] + kss * ss[7], _I3[8] + ks * s[8] + kss * ss[8],
    )  # fmt: skip


@njit(cache=True)
def jr_t(e0, e1, e2):
    """``J_r(e) = I − a S(e) + b S(e)²`` (docs/algorithm.md §1.3)."""
    a, b, _, _, _ = jr_coeffs(math.sqrt(e0 * e0 + e1 * e1 + e2 * e2))
    s = skew_t(e0, e1, e2)
    return _i_s_ss(-a, b, s, mm3_t(s, s))


@njit(cache=True)
def jr_inv_t(e0, e1, e2):
    """``J_r(e)⁻¹ = I + ½ S(e) + c S(e)²`` (docs/algorithm.md §1.3)."""
    _, _, c, _, _ = jr_coeffs(math.sqrt(e0 * e0 + e1 * e1 + e2 * e2))
    s = skew_t(e0, e1, e2)
    return _i_s_ss(0.5, c, s, mm3_t(s, s))


@njit(cache=True)
def jr_dot_t(e0, e1, e2, d0, d1, d2):
    """``J̇_r(e, ė) = −a'ė·e/θ S − a S(ė) + b'ė·e/θ S² + b (S(ė) S + S S(ė))`` (docs/algorithm.md §1.3)."""
    a, b, _, ap, bp = jr_coeffs(math.sqrt(e0 * e0 + e1 * e1 + e2 * e2))
    ede = e0 * d0 + e1 * d1 + e2 * d2
    s = skew_t(e0, e1, e2)
    sd = skew_t(d0, d1, d2)
    ss = mm3_t(s, s)
    sds = mm3_t(sd, s)
    ssd = mm3_t(s, sd)
    k1 = -ap * ede
    k2 = bp * ede
    return (
        k1 * s[0] - a * sd[0] + k2 * ss[0] + b * (sds[0] + ssd[0]),
        k1 * s[1] - a * sd[1] + k2 * ss[1] + b * (sds[1] + ssd[1]),
        k1 * s[2] - a * sd[2] + k2 * ss[2] + b * (sds[2] + ssd[2]),
        k1 * s[3] - a * sd[3] + k2 * ss[3] + b * (sds[3] + ssd[3]),
        k1 * s[4] - a * sd[4] + k2 * ss[4] + b * (sds[4] + ssd[4]),
        k1 * s[5] - a * sd[5] + k2 * ss[5] + b * (sds[5] + ssd[5]),
        k1 * s[6] - a * sd[6] + k2 * ss[6] + b * (sds[6] + ssd[6]),
        k1 * s[7] - a * sd[7] + k2 * ss[7] + b * (sds[7] + ssd[7]),
        k1 * s[8] - a * sd[8] + k2 * ss[8] + b * (sds[8] + ssd[8]),
    )


@njit(cache=True)
def quat_exp_t(r0, r1, r2):
    """``exp(r) = [cos‖r‖, sin‖r‖ r/‖r‖]`` for ``r ∈ R³``."""
    phi = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    if phi < 1e-4:
        p2 = phi * phi
        sinc = 1.0 - p2 / 6.0 + p2 * p2 / 120.0
    else:
        sinc = math.sin(phi) / phi
    return (math.cos(phi), sinc * r0, sinc * r1, sinc * r2)


@njit(cache=True, inline="always")
def quat_mul_t(a, b):
    """Hamilton product ``a ⊗ b``."""
    return (
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    )


@njit(cache=True, inline="always")
def quat_to_rotmat_t(w, x, y, z):
    """Rotation matrix of the unit quaternion ``(w, x, y, z)``, row-major."""
    return (
        1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
        2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
        2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y),
    )  # fmt: skip


@njit(cache=True, inline="always")
def quat_error_t(q1, q2):
    """``2 log(Q1 ⊗ Q̄2)`` (rotation vector, rad) of two ``(4,)`` quaternions; invariant to either one's sign."""
    w1, x1, y1, z1 = q1[0], q1[1], q1[2], q1[3]
    w2, x2, y2, z2 = q2[0], -q2[1], -q2[2], -q2[3]
    w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    x = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2
    y = w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2
    z = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
    if w < 0.0:  # shortest path
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(x * x + y * y + z * z)
    k = 2.0 * math.atan2(n, w) / n if n > 1e-12 else 2.0 / max(w, 1e-300)  # the first-order form of quat_log_nb
    return (k * x, k * y, k * z)
