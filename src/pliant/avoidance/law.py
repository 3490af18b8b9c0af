"""The avoidance law, paper eq. (14), in the one-sided readings of docs/algorithm.md §6.5.

With ``ξ = (m - ρ)/ρ``, ``ε = ln(m/ρ)`` and ``ε⁻ = min(ε, 0)`` (zero signal when ``m >= ρ``):

- ``B'`` (default): ``q̇_obs = -κ ε⁻ q̇_c / (1 + |ξ| ||q̇_c||²)``; denominator >= 1, a barrier as m -> 0.
- ``A`` (PPC pseudo-inverse): ``q̇_obs = -κ ε⁻ q̇_c / ((1 + ξ)(||q̇_c||² + λ_c²))``.
- ``L`` (printed, reproduction only): ``q̇_obs = -κ ε⁻ q̇_c / (1 + ξ ||q̇_c||²)``. Its denominator turns
  negative for ``||q̇_c||² > 1/|ξ|`` and then it pushes *into* the obstacle; |D| is guarded at 1e-9 only so
  that the output stays finite.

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
def apply_law(qdc, m, rho, kappa, law, lambda_c, vmax, dq):  # pragma: no cover - jitted
    """Write ``q̇_obs`` of eq. (14) into ``dq``; return ``(1 + ξ ||q̇_c||², saturated)``.

    Args mirror :func:`avoidance_velocity`; ``law`` is 0 (B'), 1 (A) or 2 (L); ``vmax`` is the per-joint
    bound [rad/s] (already ``fraction * limit``).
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
    dm_dq: ArrayLike, m: float, params: AvoidanceParams, velocity_limits: ArrayLike
) -> tuple[FloatArray, float, bool]:
    """q̇_obs of eq. (14) for a given gradient and metric (the kernel calls :func:`apply_law` directly).

    Args:
        dm_dq: q̇_c = (∂m/∂q)ᵀ [m/rad], shape (n,).
        m: Metric value [m], > 0.
        params: Gains, ρ, law and velocity fraction.
        velocity_limits: Joint velocity limits [rad/s], shape (n,).

    Returns:
        ``(q̇_obs [rad/s], printed denominator 1 + ξ ||q̇_c||², saturated)``.

    Raises:
        ConfigError: ``m <= 0`` or a non-positive velocity limit.
    """
    qdc = np.ascontiguousarray(as_array(dm_dq, (None,), "dm_dq"))
    lim = as_array(velocity_limits, (qdc.shape[0],), "velocity_limits")
    if not m > 0.0 or not math.isfinite(m):
        raise ConfigError(f"avoidance_velocity: expected a finite metric m > 0 [m], got {m!r}")
    if np.any(lim <= 0.0):
        raise ConfigError(f"velocity_limits: expected positive limits [rad/s], got {lim}")
    dq = np.empty_like(qdc)
    vmax = np.ascontiguousarray(params.velocity_fraction * lim)
    printed, sat = apply_law(qdc, float(m), params.rho, params.kappa, params.law_code, params.lambda_c, vmax, dq)
    return dq, float(printed), bool(sat)
