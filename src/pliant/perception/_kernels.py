"""numba kernels that tabulate scripted motions over many times (:mod:`pliant.perception.tabulate`).

Each kernel repeats, per time, the exact scalar arithmetic of the motion's per-tick path (``Motion._eval1``,
``HermiteTable.scalar``): the same operations in the same order on the same float64 values, so a tabulated
obstacle is bit for bit the one :meth:`~pliant.perception.scene.ObstacleScene.truth` computes at that time
(``math.cos`` and ``math.sin`` are the C library's in both, fmod is exact; fastmath is off). The tests hold them
together. Inputs are contiguous float64 arrays; outputs (T, 3) or (T, S, 3) are written in place.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def sinusoid_table(t, w, phase, mid, half, p, v):  # pragma: no cover - jitted
    """``Sinusoid._eval1`` at each time ``t[k]``: ``p = mid - cos(w t + phase) half``, ``v = (w sin(.)) half``."""
    for k in range(t.shape[0]):
        arg = w * t[k] + phase
        c = math.cos(arg)
        s = w * math.sin(arg)
        for j in range(3):
            p[k, j] = mid[j] - c * half[j]
            v[k, j] = s * half[j]


@njit(cache=True)
def waypoints_table(t, tw, points, delta, p, v):  # pragma: no cover - jitted
    """``Waypoints._eval1`` at each time: the min-jerk segment that ``bisect_right`` finds, clamped to [0, 1]."""
    n = tw.shape[0]
    for k in range(t.shape[0]):
        tk = t[k]
        lo, hi = 0, n
        while lo < hi:  # bisect_right
            m = (lo + hi) // 2
            if tk < tw[m]:
                hi = m
            else:
                lo = m + 1
        i = lo - 1
        if 0 > i:
            i = 0
        if i > n - 2:
            i = n - 2
        dt = tw[i + 1] - tw[i]
        u = (tk - tw[i]) / dt
        if 0.0 > u:  # max(u, 0.0), then min(u, 1.0), as Python compares
            u = 0.0
        if 1.0 < u:
            u = 1.0
        s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
        ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / dt
        for j in range(3):
            p[k, j] = points[i, j] + s * delta[i, j]
            v[k, j] = ds * delta[i, j]


@njit(cache=True)
def conveyor_table(t, start, belt, t_start, t_stop, p, v):  # pragma: no cover - jitted
    """``Conveyor._eval1`` at each time: at rest before ``t_start``, constant belt velocity until ``t_stop``."""
    for k in range(t.shape[0]):
        tk = t[k]
        e = tk
        if t_start > e:  # min(max(t, t_start), t_stop) - t_start
            e = t_start
        if t_stop < e:
            e = t_stop
        elapsed = e - t_start
        f = 1.0 if (t_start <= tk and tk < t_stop) else 0.0
        for j in range(3):
            p[k, j] = start[j] + elapsed * belt[j]
            v[k, j] = belt[j] * f


@njit(cache=True)
def park_table(t, after, end, duration, to, p, v):  # pragma: no cover - jitted
    """``Park._eval1`` applied in place to the inner motion's table ``p``, ``v`` (``end = after + duration``)."""
    for k in range(t.shape[0]):
        tk = t[k]
        if tk >= end:
            for j in range(3):
                p[k, j] = to[j]
                v[k, j] = 0.0
        elif not tk < after:
            u = (tk - after) / duration
            s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
            ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / duration
            for j in range(3):
                gap = to[j] - p[k, j]
                p[k, j] = p[k, j] + s * gap
                v[k, j] = (1.0 - s) * v[k, j] + ds * gap


@njit(cache=True)
def hermite_table(t, t0, h, t_wrap, period, last, pos, hvel, p, v):  # pragma: no cover - jitted
    """``HermiteTable.scalar`` at each time: positions and velocities (T, S, 3) of the S interpolated points."""
    inv_h = 1.0 / h
    for k in range(t.shape[0]):
        tk = t[k]
        if tk > t_wrap:
            tk = t_wrap + np.fmod(tk - t_wrap, period)  # exact, as C fmod
        u = (tk - t0) / h
        if u <= 0.0:
            i, s = 0, 0.0
        else:
            i = int(u)
            if i > last:
                i = last
            s = u - i
            if 1.0 < s:
                s = 1.0
        s2, s3 = s * s, s * s * s
        c0, c1, c2, c3 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, 3 * s2 - 2 * s3, s3 - s2
        d0, d1, d2 = 6 * s2 - 6 * s, 3 * s2 - 4 * s + 1, 3 * s2 - 2 * s
        for a in range(pos.shape[1]):
            for j in range(3):
                p0, p1, m0, m1 = pos[i, a, j], pos[i + 1, a, j], hvel[i, a, j], hvel[i + 1, a, j]
                p[k, a, j] = c0 * p0 + c1 * m0 + c2 * p1 + c3 * m1
                v[k, a, j] = (d0 * (p0 - p1) + d1 * m0 + d2 * m1) * inv_h
