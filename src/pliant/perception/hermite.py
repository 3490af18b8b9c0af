"""Cubic Hermite interpolation on uniform knots, with wrap-around for the periodic work phase.

:class:`HermiteTable` stores positions and velocities (T, S, 3) at knots ``t0 + i h`` and evaluates the
piecewise cubic through them (C1: positions and velocities match at every knot); the velocity it returns is
the exact derivative of the interpolated position. Times before the first knot clamp to it, and times after
``t_wrap`` fold back by ``period``, so a table one period past ``t_wrap`` covers all later times.
"""

from __future__ import annotations

import math

import numpy as np

from pliant._types import FloatArray


class HermiteTable:
    """Cubic Hermite interpolation of (T, S, 3) positions and velocities on uniform knots.

    Times before the first knot clamp to it (the worker is at rest there); times after ``t_wrap`` wrap
    with ``period`` (the work phase is periodic from ``t_wrap`` on).
    """

    def __init__(self, t0: float, h: float, pos: FloatArray, vel: FloatArray, t_wrap: float, period: float) -> None:
        self.t0, self.h, self.t_wrap, self.period = t0, h, t_wrap, period
        self.pos = np.ascontiguousarray(pos)
        self.hvel = np.ascontiguousarray(vel * h)
        self.last = pos.shape[0] - 2

    def _locate(self, t: float) -> tuple[int, float]:
        if t > self.t_wrap:
            t = self.t_wrap + math.fmod(t - self.t_wrap, self.period)
        u = (t - self.t0) / self.h
        if u <= 0.0:
            return 0, 0.0
        i = min(int(u), self.last)
        return i, min(u - i, 1.0)

    def scalar(self, t: float) -> tuple[FloatArray, FloatArray]:
        """Positions (S, 3) and velocities (S, 3) at one time ``t`` [s]."""
        i, s = self._locate(t)
        s2, s3 = s * s, s * s * s
        p0, p1, m0, m1 = self.pos[i], self.pos[i + 1], self.hvel[i], self.hvel[i + 1]
        pos = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (3 * s2 - 2 * s3) * p1 + (s3 - s2) * m1
        vel = (6 * s2 - 6 * s) * (p0 - p1) + (3 * s2 - 4 * s + 1) * m0 + (3 * s2 - 2 * s) * m1
        return pos, vel * (1.0 / self.h)

    def array(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Positions (T, S, 3) and velocities (T, S, 3) at times ``t`` (T,) [s]."""
        tw = np.where(t > self.t_wrap, self.t_wrap + np.fmod(t - self.t_wrap, self.period), t)
        u = np.maximum((tw - self.t0) / self.h, 0.0)
        i = np.minimum(u.astype(np.int64), self.last)
        s = np.minimum(u - i, 1.0)[:, None, None]
        s2, s3 = s * s, s * s * s
        p0, p1, m0, m1 = self.pos[i], self.pos[i + 1], self.hvel[i], self.hvel[i + 1]
        pos = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (3 * s2 - 2 * s3) * p1 + (s3 - s2) * m1
        vel = (6 * s2 - 6 * s) * (p0 - p1) + (3 * s2 - 4 * s + 1) * m0 + (3 * s2 - 2 * s) * m1
        return pos, vel / self.h
