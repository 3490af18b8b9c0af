"""Canonical phase (paper eq. 3) and the sigmoid time scaling (paper eq. 4, docs/algorithm.md §3.2).

All functions are numba kernels on floats: they are called per tick from the DMP kernel and are cheap
from Python too.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Exponent clamp of the sigmoid: ``exp(50) ≈ 5e21`` keeps τ finite for any error (docs/algorithm.md §3.2).
SIGMOID_EXP_CLAMP = 50.0


@njit(cache=True)
def phase(t: float, tau: float, alpha_x: float) -> float:
    """Phase ``x(t) = exp(−α_x t / τ)`` of ``τ ẋ = −α_x x``, ``x(0) = 1`` for constant τ (eq. 3)."""
    return math.exp(-alpha_x * t / tau)


@njit(cache=True)
def phase_step(x: float, dt: float, tau: float, alpha_x: float) -> float:
    """Advance the phase by ``dt`` [s] with τ held: exact for constant τ and never negative."""
    return x * math.exp(-alpha_x * dt / tau)


@njit(cache=True)
def time_scale(err_norm: float, tau0: float, a_sig: float, c_sig: float, normalized: bool) -> float:
    """``τ = τ0 (1 + exp(a_sig (‖e_p‖ − c_sig)))`` [s] (eq. 4), exponent clamped at 50.

    Args:
        err_norm: ``‖e_p‖`` [m].
        tau0: Nominal time scaling τ0 [s].
        a_sig: Slope [1/m].
        c_sig: Centre [m].
        normalized: Divide by ``1 + exp(−a_sig c_sig)`` so that τ(0) = τ0 exactly.
    """
    tau = tau0 * (1.0 + math.exp(min(a_sig * (err_norm - c_sig), SIGMOID_EXP_CLAMP)))
    if normalized:
        tau /= 1.0 + math.exp(-a_sig * c_sig)
    return tau


@njit(cache=True)
def time_scale_rate(
    e_p: np.ndarray, de_p: np.ndarray, tau0: float, a_sig: float, c_sig: float, normalized: bool
) -> float:
    """``τ̇ = τ0 a_sig exp(·) (e_pᵀ ė_p)/‖e_p‖`` [s/s], zero where the exponent clamp is active (algorithm.md §3.2)."""
    n = math.sqrt(e_p[0] * e_p[0] + e_p[1] * e_p[1] + e_p[2] * e_p[2])
    arg = a_sig * (n - c_sig)
    if arg >= SIGMOID_EXP_CLAMP:
        return 0.0
    rate = tau0 * a_sig * math.exp(arg) * (e_p[0] * de_p[0] + e_p[1] * de_p[1] + e_p[2] * de_p[2]) / max(n, 1e-9)
    if normalized:
        rate /= 1.0 + math.exp(-a_sig * c_sig)
    return rate
