"""Scalar closest-point kernels for segments (spec Sec. 3), shared by every batched distance kernel.

These are small ``@njit`` functions on plain floats (no arrays), so that numba inlines them into the
batched loops of :mod:`pliant.geometry.distances` and :mod:`pliant.avoidance._kernels`. Vectors travel as
3-tuples of floats.
"""

from __future__ import annotations

import math

from numba import njit

#: Below this axis-to-axis (or centre-to-axis) distance [m] the normal is undefined (spec Sec. 3.1).
NORMAL_EPS = 1e-9
#: Squared-length threshold [m^2] below which a segment is treated as a point.
LENGTH_EPS = 1e-18
#: sin^2 of the angle below which two segments are treated as parallel (angle < 1e-6 rad).
PARALLEL_EPS = 1e-12


@njit(cache=True)
def point_segment_t(ax, ay, az, bx, by, bz, cx, cy, cz):  # pragma: no cover - jitted
    """Parameter t in [0, 1] of the point of segment AB closest to c (0 for a zero-length segment)."""
    ux, uy, uz = bx - ax, by - ay, bz - az
    ll = ux * ux + uy * uy + uz * uz
    if ll <= LENGTH_EPS:
        return 0.0
    t = ((cx - ax) * ux + (cy - ay) * uy + (cz - az) * uz) / ll
    return min(max(t, 0.0), 1.0)


@njit(cache=True)
def segment_segment_st(a1x, a1y, a1z, b1x, b1y, b1z, a2x, a2y, a2z, b2x, b2y, b2z):  # pragma: no cover
    """Parameters (s, t) of the closest points of segments A1B1 and A2B2 (Ericson, RTCD 5.1.9).

    Degenerate cases: a zero-length segment is a point; for parallel segments (angle < 1e-6 rad) the
    minimiser is not unique and ``s`` is the midpoint of the overlap of segment 2's projection with
    [0, 1] (or the nearer end when they do not overlap), which is stable from tick to tick.
    """
    d1x, d1y, d1z = b1x - a1x, b1y - a1y, b1z - a1z
    d2x, d2y, d2z = b2x - a2x, b2y - a2y, b2z - a2z
    rx, ry, rz = a1x - a2x, a1y - a2y, a1z - a2z
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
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
    """Normal to use when the witness points coincide (spec Sec. 3.1/3.3).

    The previous tick's normal ``p`` when it is a unit vector (norm > 0.5), else the unit vector
    ``d1 x d2`` perpendicular to both axes, else any unit vector perpendicular to ``d1`` (or ``d2``).
    """
    pn = px * px + py * py + pz * pz
    if pn > 0.25:
        k = 1.0 / math.sqrt(pn)
        return px * k, py * k, pz * k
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
