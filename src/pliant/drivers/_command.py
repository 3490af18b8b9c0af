"""The driver's last check of a torque command before libfranka sends it (compiled: it runs every 1 ms cycle).

A Python/numpy version of these few lines cost ~300 us per cycle on a loaded 2-core machine, a third of the cycle.
"""

from __future__ import annotations

import math

from numba import njit

#: :func:`check_command` codes.
OK, NONFINITE, OVER_LIMIT = 0, 1, 2


@njit(cache=True)
def check_command(tau, g, tau_max, out):  # pragma: no cover - jitted
    """``out = tau - g`` [Nm] when every entry is finite and within ``±tau_max``; returns OK, NONFINITE or
    OVER_LIMIT (``out`` is then incomplete)."""
    for i in range(tau.shape[0]):
        c = tau[i] - g[i]
        if not math.isfinite(c):
            return NONFINITE
        if abs(c) > tau_max[i]:
            return OVER_LIMIT
        out[i] = c
    return OK


@njit(cache=True)
def band_limit(cmd, recent, n_recent, ref, band, out):  # pragma: no cover - jitted
    """Clip ``cmd`` [Nm] per joint into ``[max(h) - band, min(h) + band]`` over the first ``n_recent`` rows of
    ``recent`` and the finite ``ref`` (the torque the robot reports applying); returns whether it clipped.

    Every command then differs from each of those by at most ``band``: a command that follows a few lost or late
    ones still changes the torque the robot holds by at most ``band`` per cycle."""
    clipped = False
    for i in range(cmd.shape[0]):
        top = -math.inf  # the largest and smallest reference
        bottom = math.inf
        if math.isfinite(ref[i]):
            top = bottom = ref[i]
        for j in range(n_recent):
            top = max(top, recent[j, i])
            bottom = min(bottom, recent[j, i])
        c = cmd[i]
        if top >= bottom:  # at least one reference
            c = min(max(c, top - band), max(bottom + band, top - band))
        if c != cmd[i]:
            clipped = True
        out[i] = c
    return clipped
