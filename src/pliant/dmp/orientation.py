"""Orientation DMP in the form of ref. [23] (paper eq. 2; docs/algorithm.md §3.5).

    τ ż_Q = −α_z (β_z e_Q + z_Q) + S_Q F_Q(x),     τ ė_Q = z_Q − k_v v_obs,Q   (or ``− k_v J_r⁻¹ v_obs,Q``)
    e_Q = 2 log(Q_g ⊗ Q̄),   Q_d = exp(−½ e_Q) ⊗ Q_g,   ω_d = −J_r(e_Q) ė_Q,   ω̇_d = −J_r ë_Q − J̇_r ė_Q

Numpy reference functions; the per-tick code is the numba kernel in :mod:`pliant.dmp._kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pliant._types import FloatArray
from pliant.geometry.quaternion import (
    jr_dot_nb,
    jr_inv_nb,
    jr_nb,
    mv3_nb,
    quat_error,
    quat_exp,
    quat_mul,
)


def orientation_errors(quats: FloatArray, q_goal: FloatArray) -> FloatArray:
    """``e_k = 2 log(Q_g ⊗ Q̄_k)`` (K, 3) [rad] for a (sign-continuous) sequence ``quats`` (K, 4)."""
    return quat_error(q_goal, quats)


def error_rates_from_omega(
    e: FloatArray, omega: FloatArray, domega: FloatArray | None
) -> tuple[FloatArray, FloatArray | None]:
    """``ė = −J_r⁻¹(e) ω`` and, if ``ω̇`` is given, ``ë = −J_r⁻¹ (ω̇ + J̇_r ė)`` (K, 3)."""
    e = np.ascontiguousarray(e, dtype=np.float64)
    w = np.ascontiguousarray(omega, dtype=np.float64)
    dw = np.zeros_like(e) if domega is None else np.ascontiguousarray(domega, dtype=np.float64)
    de, dde = _error_rates_nb(e, w, dw)
    return de, (None if domega is None else dde)


@njit(cache=True)
def _error_rates_nb(e: FloatArray, omega: FloatArray, domega: FloatArray) -> tuple[FloatArray, FloatArray]:
    de = np.empty_like(e)
    dde = np.empty_like(e)
    for k in range(e.shape[0]):
        ek = e[k].copy()
        ji = jr_inv_nb(ek)
        dek = -mv3_nb(ji, omega[k].copy())
        de[k] = dek
        dde[k] = -mv3_nb(ji, domega[k] + mv3_nb(jr_dot_nb(ek, dek), dek))
    return de, dde


def orientation_target(
    e: FloatArray, de: FloatArray, dde: FloatArray, tau_d: float, alpha_z: float, beta_z: float
) -> FloatArray:
    """LWR target ``F_Q,d = τ_d² ë + α_z (β_z e + τ_d ė)`` (docs/algorithm.md §3.5); (K, 3)."""
    return tau_d**2 * dde + alpha_z * (beta_z * e + tau_d * de)


def orientation_derivatives(
    e_q: FloatArray,
    z_q: FloatArray,
    f_q: FloatArray,
    scale: FloatArray,
    v_obs_q: FloatArray,
    tau: float,
    alpha_z: float,
    beta_z: float,
    k_v: float,
    exact: bool = False,
) -> tuple[FloatArray, FloatArray]:
    """``(ż_Q, ė_Q)`` of eq. 2; ``exact`` maps the obstacle term through ``J_r(e_Q)⁻¹`` (docs/algorithm.md §3.5)."""
    dz = (-alpha_z * (beta_z * e_q + z_q) + scale @ f_q) / tau
    v = jr_inv_nb(np.ascontiguousarray(e_q)) @ v_obs_q if exact else v_obs_q
    de = (z_q - k_v * v) / tau
    return dz, de


def orientation_outputs(
    e_q: FloatArray, de_q: FloatArray, dde_q: FloatArray, q_goal: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``Q_d = exp(−½ e_Q) ⊗ Q_g``, ``ω_d = −J_r ė_Q``, ``ω̇_d = −J_r ë_Q − J̇_r ė_Q`` for one sample."""
    e = np.ascontiguousarray(e_q, dtype=np.float64)
    de = np.ascontiguousarray(de_q, dtype=np.float64)
    q_d = quat_mul(quat_exp(-0.5 * e), q_goal)
    j = jr_nb(e)
    w_d = -j @ de
    dw_d = -j @ dde_q - jr_dot_nb(e, de) @ de
    return q_d, w_d, dw_d


def goal_error(q_goal: FloatArray, q: FloatArray) -> FloatArray:
    """``e_Q = 2 log(Q_g ⊗ Q̄)`` for single quaternions (3,) [rad]."""
    return quat_error(q_goal, q)
