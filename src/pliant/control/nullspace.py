"""Dynamically consistent nullspace damping towards the avoidance velocity, paper eqs. (7)-(10) (refs. [12], [28];
docs/algorithm.md §5)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from pliant._types import FloatArray
from pliant.control._kernels import nullspace_torque
from pliant.robot.kinematics import Kinematics


class NullspaceTerms(NamedTuple):
    """What the nullspace computed in one tick.

    Attributes:
        tau: Nullspace torque ``tau_n`` of eq. (7) [Nm], shape (n,) (a fresh array, owned by the caller).
        column: 0-based column k* that Z is normalised on (``Z[k*] = 1`` for the ``"max"`` basis).
    """

    tau: FloatArray
    column: int


class NullspaceDamping:
    """``tau_n = -N^T D_N N (dq - dq_obs)`` with ``N = (Z M Z^T)^-1 Z M`` and ``J Z^T = 0`` (eqs. 7-8).

    For the 7-joint arm the nullspace of J is one-dimensional: z is its unit vector, computed by Cramer's rule
    from the seven 6 x 6 minors of J (an SVD takes over only near a rank drop, where the minors vanish;
    docs/algorithm.md §5.3). ``Z = z^T / z_k*`` with ``k* = argmax |z_k|``: the paper's ``[-J_r^T J_m^-T, I]``
    of eqs. (9)-(10) with the column of largest |z_k| as the redundant one J_r, which is never joint 4 on the
    iiwa (its z component vanishes identically). Since ``|Z| = |z|_2 / |z|_inf`` is continuous in q the torque
    stays continuous where k* switches, and the sign of z cancels in tau_n. Since ``J M^-1 tau_n = 0`` the
    torque never accelerates the flange (dynamic consistency).

    Args:
        damping: D_N [Nms/rad].
        basis: ``"max"`` (the paper's normalisation) or ``"unit"`` (Z = z^T; changes only the effective gain by
            ``|z|_inf^2``).
    """

    def __init__(self, damping: float, basis: str = "max") -> None:
        self._scalars = np.array([float(damping), float(basis == "unit")])  # (the fused tick's arena holds them)
        self._Z = np.zeros(7)  # scratch of the kernel
        self._minors = np.zeros((6, 6))  # the null vector's scratch (the kernel allocates nothing)

    @property
    def damping(self) -> float:
        """The nullspace damping d_N of eq. (7) [Nm s/rad]; settable (the fused tick reads the same number)."""
        return float(self._scalars[0])

    @damping.setter
    def damping(self, value: float) -> None:
        self._scalars[0] = float(value)

    @property
    def unit_basis(self) -> bool:
        """Z is the unit null vector (``basis="unit"``), not the paper's scaled one; settable."""
        return bool(self._scalars[1])

    @unit_basis.setter
    def unit_basis(self, on: bool) -> None:
        self._scalars[1] = float(bool(on))

    def torque(self, kin: Kinematics, dq_obs: FloatArray) -> NullspaceTerms:
        """Nullspace torque and column; ``dq_obs`` [rad/s] is the avoidance joint velocity (eq. 14)."""
        n = kin.q.shape[0]
        if self._Z.shape[0] != n:
            self._Z = np.zeros(n)
        tau = np.empty(n)
        column = nullspace_torque(
            kin.J, kin.M, kin.dq, dq_obs, self.damping, self.unit_basis, self._Z, tau, self._minors
        )
        return tuple.__new__(NullspaceTerms, (tau, column))  # NamedTuple._make without its overhead (every tick)

    def basis(self, kin: Kinematics) -> tuple[FloatArray, int]:
        """The basis row Z of eqs. (9)-(10) (``J Z^T = 0``), shape (n,), and its column k* at this configuration
        (diagnostics and tests; the same kernel as :meth:`torque`)."""
        n = kin.q.shape[0]
        Z, tau = np.empty(n), np.empty(n)
        column = nullspace_torque(
            kin.J, kin.M, kin.dq, np.zeros(n), self.damping, self.unit_basis, Z, tau, self._minors
        )
        return Z, column
