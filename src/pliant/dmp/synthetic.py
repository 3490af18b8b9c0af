"""Synthetic demonstrations with analytic derivatives (docs/algorithm.md §3.7).

Position: minimum-jerk from ``p0`` to ``g`` plus a lateral bump ``b · 64 u³ (1 − u)³`` (a via point at
``u = ½`` displaced by ``b``). Orientation: slerp along a minimum-jerk profile, ``Q = Q0 ⊗ exp(s(u) r)``
with ``r = log(Q̄0 ⊗ Q_g)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.dmp.demonstration import Demonstration
from pliant.errors import ConfigError
from pliant.geometry.quaternion import quat_conj, quat_exp, quat_log, quat_mul, quat_normalize, quat_to_rotmat


def min_jerk(u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Minimum-jerk profile ``s(u) = 10u³ − 15u⁴ + 6u⁵`` and its first two derivatives in u."""
    return (
        u**3 * (10 - 15 * u + 6 * u**2),
        30 * u**2 * (1 - u) ** 2,
        60 * u * (1 - 3 * u + 2 * u**2),
    )


def bump(u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Bump ``64 u³ (1 − u)³`` (peak 1 at u = ½) and its first two derivatives in u."""
    return (
        64 * u**3 * (1 - u) ** 3,
        64 * (3 * u**2 - 12 * u**3 + 15 * u**4 - 6 * u**5),
        64 * (6 * u - 36 * u**2 + 60 * u**3 - 30 * u**4),
    )


def min_jerk_demo(
    p0: ArrayLike,
    goal: ArrayLike,
    q0: ArrayLike = (1.0, 0.0, 0.0, 0.0),
    q_goal: ArrayLike = (1.0, 0.0, 0.0, 0.0),
    duration: float = 10.0,
    dt: float = 1e-3,
    bump_offset: ArrayLike = (0.0, 0.0, 0.05),
) -> Demonstration:
    """Minimum-jerk + bump position and slerp-minimum-jerk orientation, sampled every ``dt`` [s].

    Args:
        p0, goal: Start and goal positions (3,) [m].
        q0, q_goal: Start and goal orientations (4,) wxyz.
        duration: T [s].
        dt: Sample period [s].
        bump_offset: Displacement of the path at mid-time (3,) [m].

    Returns:
        A :class:`Demonstration` with analytic velocities and accelerations.
    """
    if not (np.isfinite(duration) and duration > 0 and np.isfinite(dt) and 0 < dt <= duration / 4):
        raise ConfigError(f"duration, dt: expected duration > 0 and 0 < dt <= duration/4, got {duration}, {dt}")
    pa = as_array(p0, (3,), "p0")
    pg = as_array(goal, (3,), "goal")
    bo = as_array(bump_offset, (3,), "bump_offset")
    qa = quat_normalize(as_array(q0, (4,), "q0"), tol=1e-6)
    qg = quat_normalize(as_array(q_goal, (4,), "q_goal"), tol=1e-6)
    n = round(duration / dt) + 1
    t = np.linspace(0.0, duration, n)
    u = t / duration
    s, ds, dds = min_jerk(u)
    b, db, ddb = bump(u)
    span = pg - pa
    pos = pa + s[:, None] * span + b[:, None] * bo
    vel = (ds[:, None] * span + db[:, None] * bo) / duration
    acc = (dds[:, None] * span + ddb[:, None] * bo) / duration**2
    r = quat_log(quat_mul(quat_conj(qa), qg))  # half-angle vector, shortest path
    quat = quat_mul(qa, quat_exp(s[:, None] * r))
    # Q = Q0 ⊗ exp(s r) with a fixed axis: body rate 2ṡr, which R(Q) maps to R(Q0) 2ṡr in the base frame.
    axis_w = quat_to_rotmat(qa) @ (2.0 * r)
    omega = (ds / duration)[:, None] * axis_w
    domega = (dds / duration**2)[:, None] * axis_w
    return Demonstration(t, pos, quat, vel, acc, omega, domega)
