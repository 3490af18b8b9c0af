"""The error that drives the time scaling: the tracking error less what the controller's own torques explain.

The sigmoid of eq. 4 stops the reference when the robot cannot follow it, which is right when something outside
the controller holds the robot (a push, a collision) and wrong when the controller holds it itself: a soft joint
limit (docs/algorithm.md §5.5) that keeps the robot off a reference the avoidance moved out of reach balances the
impedance force at ``‖e_p‖ > c_sig`` and froze the task for good (S1 with a 0.1 s perception latency). The own
torque τ_own acts at the flange like the force ``F = Λ J M⁻¹ τ_own`` (the dynamically consistent equivalent,
``Λ = (J M⁻¹ Jᵀ)⁻¹``); the impedance balances it statically at ``e_own = K_p⁻¹ F_P``, and that part of ``e_p`` is
removed before τ is computed (docs/algorithm.md §3.9). A dynamically consistent nullspace torque has ``F = 0``.
"""

from __future__ import annotations

import numpy as np

from pliant._types import FloatArray

#: Regulariser of ``J M⁻¹ Jᵀ`` [1/kg]: bounds the equivalent force near a singular J (there a joint torque can
#: balance an arbitrarily large flange force, and an over-estimate must not cancel a real contact error).
LAMBDA_INV_EPS = 1e-4


def own_error(J: FloatArray, M: FloatArray, tau_own: FloatArray, stiffness_p: FloatArray) -> FloatArray:
    """``e_own = K_p⁻¹ [Λ J M⁻¹ τ_own]_P`` [m], shape (3,): the flange offset at which the impedance balances τ_own.

    Args:
        J: Flange Jacobian (6, n), rows [v; ω].
        M: Joint-space inertia (n, n) [kg m²].
        tau_own: The controller's own joint torque (n,) [Nm] (soft joint limits, nullspace).
        stiffness_p: Translational stiffness K_p (3,) [N/m]; any K_p ≤ 0 gives zero (nothing is explained).
    """
    if not bool(np.all(stiffness_p > 0.0)):  # no spring to balance anything with: explain nothing
        return np.zeros(3)
    a = np.linalg.solve(M, J.T).T  # J M⁻¹, (6, n)
    lam_inv = a @ J.T
    lam_inv[np.diag_indices(6)] += LAMBDA_INV_EPS
    force = np.linalg.solve(lam_inv, a @ tau_own)
    return np.asarray(force[:3] / stiffness_p, dtype=np.float64)


def explained_torque(
    tau_jl: FloatArray, q: FloatArray, lower: FloatArray, upper: FloatArray, margin: float
) -> FloatArray:
    """The share of the soft joint-limit torque (n,) [Nm] that may be discounted: all of it in the outer half of the
    band, fading linearly to none at the position limit (docs/algorithm.md §3.9).

    A discounted error lets the reference run on while the limit holds the robot, so the impedance presses harder
    into the band; near the stop the discount goes, eq. 4 applies in full and stops the reference as it always did
    (without the fade, S3 with a 0.1 s latency under the age rule drove joint 3 1.2 mrad past its limit).

    Args:
        tau_jl: Soft joint-limit torque (n,) [Nm] (docs/algorithm.md §5.5).
        q: Joint positions (n,) [rad].
        lower, upper: Position limits (n,) [rad].
        margin: Width of the soft band [rad], > 0.
    """
    depth = np.maximum(np.maximum(lower + margin - q, q - (upper - margin)), 0.0)
    share = np.clip(2.0 * (1.0 - depth / margin), 0.0, 1.0)
    return np.asarray(share * tau_jl, dtype=np.float64)


def time_scaling_error(e_p: FloatArray, e_own: FloatArray) -> FloatArray:
    """``e_p`` less at most its component along ``e_own``, and at most ``‖e_own‖`` of it [m], shape (3,).

    Only the part of ``e_p`` that points the way the own torques pull is removed, never more than they explain:
    the result is never longer than ``e_p``, an error against the own torques (a push that a soft joint limit
    resists) is kept whole, and an ``e_own`` that the robot has not yet settled into adds no error.
    """
    n = float(np.sqrt(e_own @ e_own))
    if not n > 1e-12:  # zero (no own torque), or non-finite: keep e_p
        return e_p
    u = e_own / n
    along = min(max(float(e_p @ u), 0.0), n)
    return np.asarray(e_p - along * u, dtype=np.float64)
