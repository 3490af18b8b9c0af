"""Position DMP: training target and the transformation system (paper eqs. 1, 15, 16; docs/algorithm.md §3.3, §3.6).

State convention used throughout :mod:`pliant.dmp`: ``e = g − y`` (the moving-goal coordinates of
eq. 15) and the eq.-1 velocity ``z``. With a fixed goal this is exactly eq. 1:

    τ ż = α_z (β_z e − z − c_e e_p) + S F_P(x),      τ ė = −(z + k_v v_obs,P),      y = g − e

and with a moving goal ``g(t)`` it is eq. 15 with ``z_15 = −z`` and ``F_15 = −F_P`` (docs/algorithm.md §3.6), so
``ẏ = ġ − ė`` and ``ÿ = g̈ − ë``. The paper prints ``c_e = 1`` and ``k_v = 1``; see :class:`DMPParams`.

These numpy functions are the readable reference; the per-tick code is the numba kernel in
:mod:`pliant.dmp._kernels`, which the tests compare against them.
"""

from __future__ import annotations

from pliant._types import FloatArray


def position_target(
    y: FloatArray, dy: FloatArray, ddy: FloatArray, tau_d: float, alpha_z: float, beta_z: float
) -> FloatArray:
    """LWR target ``F_d = τ_d² ÿ − α_z (β_z (g_d − y) − τ_d ẏ)`` with ``g_d = y[-1]`` (algorithm.md §3.3); (K, 3)."""
    g_d = y[-1]
    return tau_d**2 * ddy - alpha_z * (beta_z * (g_d - y) - tau_d * dy)


def position_derivatives(
    e: FloatArray,
    z: FloatArray,
    f_p: FloatArray,
    scale: FloatArray,
    e_p: FloatArray,
    v_obs_p: FloatArray,
    tau: float,
    alpha_z: float,
    beta_z: float,
    c_e: float,
    k_v: float,
) -> tuple[FloatArray, FloatArray]:
    """``(ż, ė)`` of eq. 1 in goal-error coordinates ``e = g − y``.

    Args:
        e: Goal error ``g − y`` (3,) [m].
        z: Scaled velocity (3,) [m].
        f_p: Unscaled forcing ``F_P(x)`` (3,) [m].
        scale: Spatial scaling ``S`` (3, 3).
        e_p: Tracking error ``p − y`` (3,) [m].
        v_obs_p: Obstacle velocity (3,) [m/s].
        tau: Time scaling τ [s].
        alpha_z, beta_z: Gains.
        c_e: ``e_p`` coupling gain.
        k_v: Obstacle-velocity gain [s].
    """
    dz = (alpha_z * (beta_z * e - z - c_e * e_p) + scale @ f_p) / tau
    de = -(z + k_v * v_obs_p) / tau
    return dz, de
