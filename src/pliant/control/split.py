"""Nullspace-first split of the avoidance velocity (beyond the paper; docs/algorithm.md §5.6).

The paper hands the task-space part ``v_obs = J q̇_obs`` of the avoidance velocity to the DMP (eq. 6) and lets the
nullspace torque (eq. 7) realise the rest, so whatever part of the barrier's push lies in task space moves the
flange. Here the nullspace realises first what it can of the barrier's request, and the DMP gets only the remainder:

    ṁ* = q̇_cᵀ q̇_obs                          metric rate the barrier asks for (eq. 14) [m/s]
    g  = q̇_cᵀ z,   J z = 0, |z| = 1           metric rate of a unit self-motion [m/rad]
    s_max = min_k b_k / |z_k|                 self-motion speed the joint velocity bound b allows [rad/s]
    a  = min(1, s_max |g| / ṁ*)               share of ṁ* the nullspace delivers (1 when ṁ* <= 0 is not asked)
    q̇_N = a ṁ* / g · z                        nullspace velocity with q̇_cᵀ q̇_N = a ṁ* (sign of z cancels)
    r  = 1 − a                                DMP share
    v_obs → r v_obs,   q̇_obs → q̇_N + r q̇_obs   (the nullspace torque tracks the latter)

With the decomposition ``q̇ = J̄ J q̇ + Zᵀ N q̇`` of eqs. (7)-(8) the realised velocity is ``r q̇_obs + q̇_N``, whose
metric rate is ``r ṁ* + a ṁ* = ṁ*``: the same as the paper's split, only with the flange moved ``r`` times as much.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.control._kernels import null_vector
from pliant.errors import ConfigError


@njit(cache=True)
def nullspace_first_split(J, dm_dq, dq_obs, bound, z, dq_target, minors):
    """Nullspace-first split (docs/algorithm.md §5.6); writes the unit null vector into ``z`` (``minors``: its (6, 6)
    scratch) and the velocity the nullspace torque tracks into ``dq_target`` [rad/s]; returns the DMP share r in
    [0, 1].

    A request that does not increase the metric (ṁ* <= 0: no avoidance, or a law that pulls inwards) is left to
    the paper's split (r = 1, ``dq_target = dq_obs``); then ``q̇_obs = 0`` for the one-sided laws, so the share's
    value there changes nothing.
    """
    n = J.shape[1]
    null_vector(J, z, minors)
    mdot = 0.0
    g = 0.0
    s_max = np.inf
    for k in range(n):
        mdot += dm_dq[k] * dq_obs[k]
        g += dm_dq[k] * z[k]
        if abs(z[k]) > 0.0:
            s_max = min(s_max, bound[k] / abs(z[k]))
    if not (mdot > 0.0 and abs(g) > 0.0 and s_max < np.inf):  # also NaN-safe: the paper's split
        for k in range(n):
            dq_target[k] = dq_obs[k]
        return 1.0
    reach = s_max * abs(g)  # largest metric rate the self-motion can deliver within the bound [m/s]
    a = 1.0 if reach >= mdot else reach / mdot
    s = a * mdot / g
    r = 1.0 - a
    for k in range(n):
        dq_target[k] = s * z[k] + r * dq_obs[k]
    return r


class ObstacleSplit:
    """Divides the avoidance velocity between the nullspace and the DMP coupling, nullspace first (§5.6).

    Args:
        velocity_bound: Per-joint bound b on the self-motion velocity [rad/s], shape (n,) (the avoidance's
            ``velocity_fraction`` times the joint velocity limits).

    Raises:
        ConfigError: a bound that is not finite and positive.
    """

    def __init__(self, velocity_bound: ArrayLike) -> None:
        b = as_array(velocity_bound, (None,), "velocity_bound")
        if not np.all(np.isfinite(b) & (b > 0.0)):
            raise ConfigError(f"velocity_bound: expected finite bounds > 0 rad/s, got {b}")
        self.bound = np.ascontiguousarray(b, dtype=np.float64)
        self._z = np.zeros(b.shape[0])
        self._minors = np.zeros((6, 6))  # the null vector's scratch
        #: The DMP share r of the last :meth:`apply` (1 = the paper's split, 0 = all in the nullspace).
        self.share = 1.0

    def apply(
        self, J: FloatArray, dm_dq: FloatArray, dq_obs: FloatArray, v_obs: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """(velocity the nullspace torque tracks [rad/s], the DMP's v_obs [m/s; rad/s]), both fresh arrays.

        ``dm_dq`` is q̇_c = (∂m/∂q)ᵀ [m/rad], ``dq_obs`` the avoidance velocity of eq. (14) [rad/s] and ``v_obs``
        its task-space part of eq. (6) as the avoidance bounded it.
        """
        dq_target = np.empty(dq_obs.shape[0])
        r = nullspace_first_split(J, dm_dq, dq_obs, self.bound, self._z, dq_target, self._minors)
        self.share = r
        return dq_target, v_obs * r
