"""Shared test data: the spec's synthetic demo (min-jerk + bump, slerp orientation)."""

from __future__ import annotations

import numpy as np

from pliant.dmp import Demonstration, min_jerk_demo
from pliant.geometry.quaternion import quat_exp, quat_mul

P0 = np.array([0.619, 0.0, 0.415])
G = np.array([0.449, 0.450, 0.400])
Q0 = np.array([0.0, 1.0, 0.0, 0.0])  # flange pointing down


def make_demo(duration: float = 10.0, dt: float = 1e-3) -> Demonstration:
    """T = ``duration`` demo from P0 to G with a 5 cm z bump and a 0.9 rad rotation."""
    qg = quat_mul(quat_exp(np.array([0.25, -0.15, 0.35])), Q0)
    return min_jerk_demo(P0, G, Q0, qg, duration, dt, bump_offset=(0.0, 0.0, 0.05))
