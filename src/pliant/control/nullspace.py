"""Dynamically consistent nullspace damping towards the avoidance velocity, paper eqs. (7)-(10) (refs. [12], [28])."""

from __future__ import annotations

import numpy as np

from pliant._types import FloatArray
from pliant.control._kernels import nullspace_torque
from pliant.robot.kinematics import Kinematics


class NullspaceDamping:
    """``tau_n = -N^T D_N N (dq - dq_obs)`` with ``N = (Z M Z^T)^-1 Z M`` and ``J Z^T = 0``.

    Z comes from the SVD null vector z of J: ``Z = z^T / z_k*`` with ``k* = argmax |z_k|`` (the paper's
    ``[-J_r^T J_m^-T, I]`` with the best-conditioned column as J_r; never joint 4, whose z component is
    identically 0). The choice is continuous in q (``|Z| = |z|_2 / |z|_inf``) and the sign of z cancels.
    Since ``J M^-1 tau_n = 0`` the torque never accelerates the flange.

    Args:
        damping: D_N [Nms/rad].
        basis: ``"max"`` or ``"unit"`` (Z = z^T; changes only the effective gain).
    """

    def __init__(self, damping: float, basis: str = "max") -> None:
        self.damping = float(damping)
        self.unit_basis = basis == "unit"
        self.Z = np.zeros(7)
        self.column = -1

    def torque(self, kin: Kinematics, dq_obs: FloatArray) -> FloatArray:
        """Nullspace torque [Nm], shape (n,); ``dq_obs`` [rad/s] is the avoidance joint velocity (eq. 14)."""
        n = kin.q.shape[0]
        if self.Z.shape[0] != n:
            self.Z = np.zeros(n)
        tau = np.empty(n)
        self.column = nullspace_torque(kin.J, kin.M, kin.dq, dq_obs, self.damping, self.unit_basis, self.Z, tau)
        return tau
