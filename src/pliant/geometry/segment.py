"""Scalar closest-point kernels for segments (docs/algorithm.md §6.1), shared by every batched distance kernel.

These are small ``@njit`` functions on plain floats (no arrays), so that numba inlines them into the
batched loops of :mod:`pliant.geometry.distances` and :mod:`pliant.avoidance._kernels`. Vectors travel as
3-tuples of floats.

Overflow: the closest-point parameters are ratios of products of up to four coordinate differences, so with
coordinates beyond ~1e77 m (two long segments) or ~1e154 m (a point and a segment) the squared lengths overflow
to inf and the ratios become inf/inf = NaN. When a sum of squared lengths is not below ``SCALE_ABOVE`` the
parameters are computed on unit axes (normalised after an exact power-of-two scaling) in metres along each axis,
where no product has degree above 2: s, t stay in [0, 1] and correct for every input whose differences are finite
(|x| < 8.9e307); below the threshold the code path (and every bit of its result) is the original one. The
controller also rejects obstacle observations beyond a physical bound (``SafetyParams.obstacle_bound``,
1e3 m), because a witness point computed from such coordinates carries an absolute error of ~1e-16 |x|.
"""

from __future__ import annotations

import math

from numba import njit

#: Below this axis-to-axis (or centre-to-axis) distance [m] the normal is undefined (docs/algorithm.md §6.1).
NORMAL_EPS = 1e-9
#: Squared-length threshold [m^2] below which a segment is treated as a point.
LENGTH_EPS = 1e-18
#: sin^2 of the angle below which two segments are treated as parallel (angle < 1e-6 rad).
PARALLEL_EPS = 1e-12
#: A sum of squared lengths [m^2] from which on the differences are rescaled before any product of four of them.
SCALE_ABOVE = 1e60


@njit(cache=True)
def _pow2_scale(m):  # pragma: no cover - jitted
    """A power of two f with ``f * m`` in [0.5, 1) for a finite m > 0 (1.0 otherwise): exact scaling."""
    if not (m > 0.0 and m < math.inf):
        return 1.0
    return math.ldexp(1.0, -math.frexp(m)[1])


@njit(cache=True)
def _max_abs3(x, y, z, m):  # pragma: no cover - jitted
    return max(m, abs(x), abs(y), abs(z))


@njit(cache=True)
def _unit_and_length(x, y, z):  # pragma: no cover - jitted
    """(unit vector, length) of a finite vector without squaring it: power-of-two scaled first (length may be inf
    only for |v| > 1.8e308). The unit vector is 0 for a zero vector."""
    k = _pow2_scale(_max_abs3(x, y, z, 0.0))
    x, y, z = x * k, y * k, z * k
    n = math.sqrt(x * x + y * y + z * z)
    if n == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    return x / n, y / n, z / n, n / k


@njit(cache=True)
def _clamp(v, lo, hi):  # pragma: no cover - jitted
    return min(max(v, lo), hi) if v == v else lo


@njit(cache=True)
def _point_segment_t_unit(ux, uy, uz, wx, wy, wz):  # pragma: no cover - jitted
    """``point_segment_t`` in length units along the unit axis: products of two differences at most."""
    ex, ey, ez, length = _unit_and_length(ux, uy, uz)
    if length <= 1e-9 or not length < math.inf:
        return 0.0
    return _clamp((wx * ex + wy * ey + wz * ez) / length, 0.0, 1.0)


@njit(cache=True)
def _segment_segment_st_unit(d1x, d1y, d1z, d2x, d2y, d2z, rx, ry, rz):  # pragma: no cover - jitted
    """``segment_segment_st`` on unit axes with parameters in metres: every product has degree <= 2 in the
    coordinates, so nothing overflows for finite differences. Same degenerate and parallel rules."""
    e1x, e1y, e1z, l1 = _unit_and_length(d1x, d1y, d1z)
    e2x, e2y, e2z, l2 = _unit_and_length(d2x, d2y, d2z)
    if not (l1 < math.inf and l2 < math.inf):
        return 0.0, 0.0
    c = e1x * rx + e1y * ry + e1z * rz  # r projected on axis 1 [m]
    f = e2x * rx + e2y * ry + e2z * rz  # r projected on axis 2 [m]
    if l1 <= 1e-9 and l2 <= 1e-9:
        return 0.0, 0.0
    if l1 <= 1e-9:
        return 0.0, _clamp(f / l2, 0.0, 1.0)
    if l2 <= 1e-9:
        return _clamp(-c / l1, 0.0, 1.0), 0.0
    b = e1x * e2x + e1y * e2y + e1z * e2z
    denom = 1.0 - b * b
    if denom > PARALLEL_EPS:
        sig = _clamp((b * f - c) / denom, 0.0, l1)
    else:
        sa, sb = -c, b * l2 - c
        lo, hi = max(min(sa, sb), 0.0), min(max(sa, sb), l1)
        if lo <= hi:
            sig = 0.5 * (lo + hi)
        elif hi < 0.0:
            sig = 0.0
        else:
            sig = l1
    tau = b * sig + f
    if tau < 0.0:
        return _clamp(-c / l1, 0.0, 1.0), 0.0
    if tau > l2:
        return _clamp((b * l2 - c) / l1, 0.0, 1.0), 1.0
    return sig / l1, tau / l2


@njit(cache=True)
def point_segment_t(ax, ay, az, bx, by, bz, cx, cy, cz):  # pragma: no cover - jitted
    """Parameter t in [0, 1] of the point of segment AB closest to c (0 for a zero-length segment).

    Scale-safe: where the squared length would overflow, t comes from the unit axis (no squares).
    """
    ux, uy, uz = bx - ax, by - ay, bz - az
    wx, wy, wz = cx - ax, cy - ay, cz - az
    ll = ux * ux + uy * uy + uz * uz
    if not ll < SCALE_ABOVE:  # (also NaN)
        return _point_segment_t_unit(ux, uy, uz, wx, wy, wz)
    if ll <= LENGTH_EPS:
        return 0.0
    t = (wx * ux + wy * uy + wz * uz) / ll
    if t != t:  # inf * 0 from a far point (|c| near the float64 maximum): any t is as good
        return 0.0
    return min(max(t, 0.0), 1.0)


@njit(cache=True)
def segment_segment_st(a1x, a1y, a1z, b1x, b1y, b1z, a2x, a2y, a2z, b2x, b2y, b2z):  # pragma: no cover
    """Parameters (s, t) of the closest points of segments A1B1 and A2B2 (Ericson, RTCD 5.1.9).

    Degenerate cases: a zero-length segment is a point; for parallel segments (angle < 1e-6 rad) the
    minimiser is not unique and ``s`` is the midpoint of the overlap of segment 2's projection with
    [0, 1] (or the nearer end when they do not overlap), which is stable from tick to tick.

    Scale-safe: when the squared lengths could overflow a product of four differences, (s, t) are computed
    on unit axes with parameters in metres (products of two differences at most).
    """
    d1x, d1y, d1z = b1x - a1x, b1y - a1y, b1z - a1z
    d2x, d2y, d2z = b2x - a2x, b2y - a2y, b2z - a2z
    rx, ry, rz = a1x - a2x, a1y - a2y, a1z - a2z
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    rr = rx * rx + ry * ry + rz * rz
    if not a + e + rr < SCALE_ABOVE:  # the products below have degree 4: (1e60)^2 would be too close to overflow
        return _segment_segment_st_unit(d1x, d1y, d1z, d2x, d2y, d2z, rx, ry, rz)
    f = d2x * rx + d2y * ry + d2z * rz
    if a <= LENGTH_EPS and e <= LENGTH_EPS:
        return 0.0, 0.0
    if a <= LENGTH_EPS:
        return 0.0, min(max(f / e, 0.0), 1.0)
    c = d1x * rx + d1y * ry + d1z * rz
    if e <= LENGTH_EPS:
        return min(max(-c / a, 0.0), 1.0), 0.0
    b = d1x * d2x + d1y * d2y + d1z * d2z
    denom = a * e - b * b
    if denom > PARALLEL_EPS * a * e:
        s = min(max((b * f - c * e) / denom, 0.0), 1.0)
    else:
        # Parallel: project segment 2 onto segment 1's parameter and take the overlap's midpoint.
        sa = -c / a
        sb = (b - c) / a
        lo = max(min(sa, sb), 0.0)
        hi = min(max(sa, sb), 1.0)
        if lo <= hi:
            s = 0.5 * (lo + hi)
        elif hi < 0.0:
            s = 0.0
        else:
            s = 1.0
    t = (b * s + f) / e
    if t < 0.0:
        t = 0.0
        s = min(max(-c / a, 0.0), 1.0)
    elif t > 1.0:
        t = 1.0
        s = min(max((b - c) / a, 0.0), 1.0)
    return s, t


@njit(cache=True)
def any_perpendicular(vx, vy, vz):  # pragma: no cover - jitted
    """A unit vector perpendicular to v (``(0, 0, 1)`` when v is zero)."""
    n2 = vx * vx + vy * vy + vz * vz
    if n2 <= LENGTH_EPS:
        return 0.0, 0.0, 1.0
    # Cross with the coordinate axis least aligned with v.
    if abs(vx) <= abs(vy) and abs(vx) <= abs(vz):
        px, py, pz = 0.0, -vz, vy
    elif abs(vy) <= abs(vz):
        px, py, pz = vz, 0.0, -vx
    else:
        px, py, pz = -vy, vx, 0.0
    k = 1.0 / math.sqrt(px * px + py * py + pz * pz)
    return px * k, py * k, pz * k


@njit(cache=True)
def fallback_normal(px, py, pz, d1x, d1y, d1z, d2x, d2y, d2z):  # pragma: no cover - jitted
    """Normal to use when the witness points coincide (docs/algorithm.md §6.1).

    The previous tick's normal ``p`` when it is a unit vector (norm > 0.5), else the unit vector
    ``d1 x d2`` perpendicular to both axes, else any unit vector perpendicular to ``d1`` (or ``d2``).
    Only directions matter, so huge axes are rescaled by a power of two first.
    """
    pn = px * px + py * py + pz * pz
    if pn > 0.25:
        k = 1.0 / math.sqrt(pn)
        return px * k, py * k, pz * k
    f1 = _pow2_scale(_max_abs3(d1x, d1y, d1z, 0.0))
    f2 = _pow2_scale(_max_abs3(d2x, d2y, d2z, 0.0))
    d1x, d1y, d1z, d2x, d2y, d2z = d1x * f1, d1y * f1, d1z * f1, d2x * f2, d2y * f2, d2z * f2
    cx = d1y * d2z - d1z * d2y
    cy = d1z * d2x - d1x * d2z
    cz = d1x * d2y - d1y * d2x
    cn = cx * cx + cy * cy + cz * cz
    l1 = d1x * d1x + d1y * d1y + d1z * d1z
    l2 = d2x * d2x + d2y * d2y + d2z * d2z
    if cn > PARALLEL_EPS * l1 * l2 and cn > 0.0:
        k = 1.0 / math.sqrt(cn)
        return cx * k, cy * k, cz * k
    if l1 > LENGTH_EPS:
        return any_perpendicular(d1x, d1y, d1z)
    return any_perpendicular(d2x, d2y, d2z)
