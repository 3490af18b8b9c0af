"""The avoidance law, paper eq. (14), in the one-sided readings of docs/algorithm.md §6.5.

With ``ξ = (m - ρ)/ρ``, ``ε = ln(m/ρ)`` and ``ε⁻ = min(ε, 0)`` (zero signal when ``m >= ρ``):

- ``B'`` (default): ``q̇_obs = -κ ε⁻ q̇_c / (1 + |ξ| ||q̇_c||²)``; denominator >= 1, a barrier as m -> 0.
- ``A`` (PPC pseudo-inverse): ``q̇_obs = -κ ε⁻ q̇_c / ((1 + ξ)(||q̇_c||² + λ_c²))``.
- ``L`` (printed, reproduction only): ``q̇_obs = -κ ε⁻ q̇_c / (1 + ξ ||q̇_c||²)``. Its denominator turns
  negative for ``||q̇_c||² > 1/|ξ|`` and then it pushes *into* the obstacle; |D| is guarded at 1e-9 only so
  that the output stays finite.

With ``velocity_aware`` (docs/algorithm.md §6.9) a compensation along q̇_c is added when the obstacles' own motion
shrinks the metric faster than the class-K bound ``α(m) = γ m`` allows:
``q̇_comp = max(0, -∂m/∂t - γ m) q̇_c / max(||q̇_c||², λ_v²)``, so that ``q̇_cᵀ q̇_obs + ∂m/∂t >= -γ m`` whenever
``||q̇_c|| >= λ_v`` and nothing is saturated (B', A add ``q̇_cᵀ q̇_law >= 0`` on top).

Afterwards ``q̇_obs`` is scaled uniformly so that ``max_k |q̇_obs,k| / q̇_max,k <= 1`` (docs/algorithm.md §6.6).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.avoidance.params import AvoidanceParams
from pliant.errors import ConfigError

#: Smallest |denominator| the literal law L may use (keeps the output finite at its singularity).
L_GUARD = 1e-9


@njit(cache=True)
def apply_law(qdc, m, rho, kappa, law, lambda_c, vmax, dq, dm_dt, aware, gamma, lambda_v):  # pragma: no cover - jitted
    """Write ``q̇_obs`` of eq. (14) into ``dq``; return ``(1 + ξ ||q̇_c||², saturated)``.

    Args mirror :func:`avoidance_velocity`; ``law`` is 0 (B'), 1 (A) or 2 (L); ``vmax`` is the per-joint
    bound [rad/s] (already ``fraction * limit``); ``dm_dt`` is ∂m/∂t [m/s]; ``aware`` adds the velocity-aware
    compensation with ``γ`` [1/s] and ``λ_v`` [m/rad] (docs/algorithm.md §6.9).
    """
    n = qdc.shape[0]
    g2 = 0.0
    for k in range(n):
        g2 += qdc[k] * qdc[k]
    xi = (m - rho) / rho
    printed = 1.0 + xi * g2
    eps = math.log(m / rho) if m > 0.0 else -math.inf
    if not eps < 0.0 or g2 == 0.0:
        for k in range(n):
            dq[k] = 0.0
        return printed, False
    if law == 0:
        gain = -kappa * eps / (1.0 + abs(xi) * g2)
    elif law == 1:
        gain = -kappa * eps / ((1.0 + xi) * (g2 + lambda_c * lambda_c))
    else:
        den = printed
        if abs(den) < L_GUARD:
            den = L_GUARD if den >= 0.0 else -L_GUARD
        gain = -kappa * eps / den
    if aware:
        # CBF-like condition ṁ >= -γ m on the obstacles' share: cancel what ∂m/∂t takes beyond it, along q̇_c
        need = -dm_dt - gamma * m
        if need > 0.0:
            gain += need / max(g2, lambda_v * lambda_v)
    ratio = 0.0
    for k in range(n):
        dq[k] = gain * qdc[k]
        r = abs(dq[k]) / vmax[k]
        if r > ratio:
            ratio = r
    saturated = ratio > 1.0
    if saturated:
        for k in range(n):
            dq[k] /= ratio
    return printed, saturated


def avoidance_velocity(
    dm_dq: ArrayLike, m: float, params: AvoidanceParams, velocity_limits: ArrayLike, dm_dt: float = 0.0
) -> tuple[FloatArray, float, bool]:
    """q̇_obs of eq. (14) for a given gradient and metric (the kernel calls :func:`apply_law` directly).

    Args:
        dm_dq: q̇_c = (∂m/∂q)ᵀ [m/rad], shape (n,).
        m: Metric value [m], > 0.
        params: Gains, ρ, law, velocity fraction and the velocity-aware option.
        velocity_limits: Joint velocity limits [rad/s], shape (n,).
        dm_dt: The metric's explicit time rate ∂m/∂t [m/s] (used only with ``params.velocity_aware``).

    Returns:
        ``(q̇_obs [rad/s], printed denominator 1 + ξ ||q̇_c||², saturated)``.

    Raises:
        ConfigError: ``m <= 0``, a non-finite ``dm_dt`` or a non-positive velocity limit.
    """
    qdc = np.ascontiguousarray(as_array(dm_dq, (None,), "dm_dq"))
    lim = as_array(velocity_limits, (qdc.shape[0],), "velocity_limits")
    if not m > 0.0 or not math.isfinite(m):
        raise ConfigError(f"avoidance_velocity: expected a finite metric m > 0 [m], got {m!r}")
    if np.any(lim <= 0.0):
        raise ConfigError(f"velocity_limits: expected positive limits [rad/s], got {lim}")
    if not math.isfinite(dm_dt):
        raise ConfigError(f"avoidance_velocity: expected a finite dm_dt [m/s], got {dm_dt!r}")
    dq = np.empty_like(qdc)
    vmax = np.ascontiguousarray(params.velocity_fraction * lim)
    p = params
    printed, sat = apply_law(
        qdc, float(m), p.rho, p.kappa, p.law_code, p.lambda_c, vmax, dq,
        float(dm_dt), p.velocity_aware, float(p.velocity_gain), float(p.velocity_lambda),
    )  # fmt: skip
    return dq, float(printed), bool(sat)
