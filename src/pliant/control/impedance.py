"""Cartesian impedance control without inertia shaping, paper eq. (5) (refs. [12], [24], [25])."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pliant._types import FloatArray
from pliant.control._kernels import task_torque
from pliant.control.params import ControllerParams
from pliant.robot.kinematics import Kinematics


class ImpedanceLaw:
    """The task torque that makes the flange a spring-damper around the DMP reference.

    ``pd_gravity`` (default): ``tau = J^T (-K e - D e_v)``; gravity is added by the controller.
    ``ideal``: ``tau = C dq + J^T [Lambda (dv_R - dJ dq) - K e - D e_v]`` with ``Lambda = (J M^-1 J^T)^-1``, the
    exact eq. (5) with M_d = Lambda (spec Sec. 5.1). Errors: ``e = [p - y; 2 log(Q conj(Q_d))]``,
    ``e_v = [dp - dy; w - R_e w_d]``, ``R_e = R R_d^T``. The orientation error takes the shortest path, with
    ``params.orientation_hysteresis`` [rad] of hysteresis at the half turn (the law remembers the last error;
    :meth:`reset` clears it).

    Args:
        params: Gains and mode.
        pin_model: Pinocchio model (only ``ideal`` mode uses it, for dJ dq).
        flange_frame_id: Pinocchio frame id of the flange.
    """

    def __init__(self, params: ControllerParams, pin_model: pin.Model, flange_frame_id: int) -> None:
        self.params = params
        self._K = np.ascontiguousarray(params.stiffness, dtype=float)
        self._D = np.ascontiguousarray(params.damping, dtype=float)
        self._pin_model = pin_model
        self._pin_data = pin_model.createData()
        self._fid = flange_frame_id
        self._band = float(params.orientation_hysteresis)
        self.e = np.zeros(6)
        self.e_v = np.zeros(6)
        self.wrench = np.zeros(6)

    def reset(self) -> None:
        """Forget the previous orientation error (the hysteresis memory); call at the start of a task."""
        self.e[:] = 0.0

    def torque(
        self,
        kin: Kinematics,
        y: FloatArray,
        dy: FloatArray,
        ddy: FloatArray,
        Q_d: FloatArray,
        w_d: FloatArray,
        dw_d: FloatArray,
    ) -> FloatArray:
        """Task torque [Nm], shape (n,). Leaves e, e_v and the wrench F [N; Nm] in the attributes."""
        tau = np.empty(kin.q.shape[0])
        task_torque(
            kin.Q, kin.J, kin.dq, dy, Q_d, w_d, kin.p, y, self._K, self._D, self._band, self.e, self.e_v, self.wrench,
            tau,
        )  # fmt: skip
        if self.params.mode == "ideal":
            tau += self._inertial_feedforward(kin, ddy, Q_d, w_d, dw_d)
        return tau

    def _inertial_feedforward(
        self, kin: Kinematics, ddy: FloatArray, Q_d: FloatArray, w_d: FloatArray, dw_d: FloatArray
    ) -> FloatArray:
        m, d = self._pin_model, self._pin_data
        pin.forwardKinematics(m, d, kin.q, kin.dq, np.zeros_like(kin.q))
        acc = pin.getFrameClassicalAcceleration(m, d, self._fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        dJdq = np.concatenate([acc.linear, acc.angular])
        nle = pin.nonLinearEffects(m, d, kin.q, kin.dq)
        Rd = pin.Quaternion(Q_d[0], Q_d[1], Q_d[2], Q_d[3]).toRotationMatrix()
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
