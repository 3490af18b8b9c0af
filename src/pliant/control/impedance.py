"""Cartesian impedance control without inertia shaping, paper eq. (5) (refs. [12], [24], [25]; docs/algorithm.md §4)."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from pliant._types import FloatArray
from pliant.control._kernels import task_torque
from pliant.control.params import ControllerParams
from pliant.errors import ConfigError
from pliant.geometry._kernels import quat_to_rotmat_into
from pliant.robot.kinematics import Kinematics

if TYPE_CHECKING:
    from pliant.robot.model import RobotModel


class ImpedanceTerms(NamedTuple):
    """What the impedance computed in one tick (fresh arrays, owned by the caller).

    Attributes:
        tau: Task torque ``J^T F`` (plus the inertial feed-forward in ``ideal`` mode) [Nm], shape (n,).
        e: Pose error ``[p - y; 2 log(Q conj(Q_d))]`` [m; rad], shape (6,) (the orientation part after the
            half-turn hysteresis, docs/algorithm.md §4.4).
    """

    tau: FloatArray
    e: FloatArray

    @property
    def e_p(self) -> FloatArray:
        """Position error ``p - y`` [m], shape (3,) (a view of ``e``)."""
        return self.e[:3]

    @property
    def e_o(self) -> FloatArray:
        """Orientation error ``2 log(Q conj(Q_d))`` [rad], shape (3,) (a view of ``e``)."""
        return self.e[3:]


class ImpedanceLaw:
    """The task torque that makes the flange a spring-damper around the DMP reference.

    ``pd_gravity`` (default): ``tau = J^T (-K e - D e_v)``; gravity is added by the controller.
    ``ideal``: ``tau = C dq + J^T [Lambda (dv_R - dJ dq) - K e - D e_v]`` with ``Lambda = (J M^-1 J^T)^-1``, the
    exact eq. (5) with M_d = Lambda (docs/algorithm.md §4.3). Errors: ``e = [p - y; 2 log(Q conj(Q_d))]``,
    ``e_v = [dp - dy; w - R_e w_d]``, ``R_e = R R_d^T`` (§4.1). The orientation error takes the shortest path,
    with ``params.orientation_hysteresis`` [rad] of hysteresis at the half turn (§4.4): the law remembers the last
    orientation error, and :meth:`reset` clears it.

    Args:
        params: Gains and mode.
        robot: The controller's model; required by ``ideal`` mode (``dJ dq`` and ``C dq`` come from it).

    Raises:
        ConfigError: ``ideal`` mode without a robot model.
    """

    def __init__(self, params: ControllerParams, robot: RobotModel | None = None) -> None:
        if params.mode == "ideal" and robot is None:
            raise ConfigError("ImpedanceLaw: mode 'ideal' needs the robot model (robot=...)")
        self.params = params
        self._K = np.ascontiguousarray(params.stiffness, dtype=float)
        self._D = np.ascontiguousarray(params.damping, dtype=float)
        self._robot = robot
        self._ideal = params.mode == "ideal"
        self._band = float(params.orientation_hysteresis)
        self._eo_prev = np.zeros(3)  # the hysteresis memory: last tick's orientation error [rad]
        self._e_v = np.empty(6)  # scratch of the kernel: twist error [m/s; rad/s] and wrench F [N; Nm]
        self._wrench = np.empty(6)
        self._Rd = np.empty((3, 3))

    def reset(self) -> None:
        """Forget the previous orientation error (the hysteresis memory); call at the start of a task."""
        self._eo_prev[:] = 0.0

    def torque(
        self,
        kin: Kinematics,
        y: FloatArray,
        dy: FloatArray,
        ddy: FloatArray,
        Q_d: FloatArray,
        w_d: FloatArray,
        dw_d: FloatArray,
    ) -> ImpedanceTerms:
        """Task torque and errors for the reference ``(y [m], dy [m/s], ddy [m/s^2], Q_d, w_d [rad/s], dw_d)``.

        Raises:
            numpy.linalg.LinAlgError: ``ideal`` mode only, a singular mass or task-inertia solve.
        """
        tau = np.empty(kin.q.shape[0])
        e = np.empty(6)
        task_torque(
            kin.Q, kin.J, kin.dq, dy, Q_d, w_d, kin.p, y, self._K, self._D, self._band, self._eo_prev, e, self._e_v,
            self._wrench, tau,
        )  # fmt: skip
        if self._ideal:
            tau += self._inertial_feedforward(kin, ddy, Q_d, w_d, dw_d)
        return tuple.__new__(ImpedanceTerms, (tau, e))  # NamedTuple._make without its overhead (every tick)

    def _inertial_feedforward(
        self, kin: Kinematics, ddy: FloatArray, Q_d: FloatArray, w_d: FloatArray, dw_d: FloatArray
    ) -> FloatArray:
        assert self._robot is not None  # checked in __init__
        dJdq, nle = self._robot.bias_terms(kin.q, kin.dq)
        Rd = self._Rd
        quat_to_rotmat_into(np.ascontiguousarray(Q_d, dtype=float), Rd)
        R_e = kin.R @ Rd.T
        w_R = R_e @ w_d
        w_e = kin.J[3:] @ kin.dq - w_R
        dv_R = np.concatenate([ddy, R_e @ dw_d + np.cross(w_e, w_R)])
        Minv_JT = np.linalg.solve(kin.M, kin.J.T)
        A = kin.J @ Minv_JT
        if np.linalg.svd(kin.J, compute_uv=False)[-1] < 0.02:
            A = A + self.params.singular_damping * np.eye(6)
        lam_acc = np.linalg.solve(A, dv_R - dJdq)
        return (nle - kin.g) + kin.J.T @ lam_acc
