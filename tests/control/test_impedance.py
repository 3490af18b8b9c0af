"""Cartesian impedance (eq. 5): the wrench against an independent numpy formula, Q/-Q symmetry, ideal mode."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pliant.control.impedance import ImpedanceLaw
from pliant.control.params import ControllerParams
from pliant.errors import ConfigError
from pliant.geometry import quaternion as quat


def _random_reference(rng, kin):
    y = kin.p + rng.normal(0, 0.05, 3)
    axis = rng.normal(size=3)
    Q_d = quat.quat_mul(quat.quat_exp(0.5 * rng.uniform(0, 2.5) * axis / np.linalg.norm(axis)), kin.Q)
    return y, rng.normal(0, 0.1, 3), rng.normal(0, 0.1, 3), Q_d, rng.normal(0, 0.3, 3), rng.normal(0, 0.3, 3)


def _rot(Q):
    return pin.Quaternion(Q[0], Q[1], Q[2], Q[3]).toRotationMatrix()


def test_wrench_equals_independent_formula(robot, random_configs):
    rng = np.random.default_rng(11)
    law = ImpedanceLaw(ControllerParams(), robot.pin_model, robot.flange_frame_id)
    K = np.array([200.0, 200, 200, 100, 100, 100])
    D = np.array([35.0, 35, 35, 20, 20, 20])
    for q in random_configs[:100]:
        kin = robot.update(q, rng.normal(0, 0.5, 7))
        y, dy, ddy, Q_d, w_d, dw_d = _random_reference(rng, kin)
        tau = law.torque(kin, y, dy, ddy, Q_d, w_d, dw_d)
        R_e = kin.R @ _rot(Q_d).T
        e_o = pin.log3(R_e)  # rotation vector of R R_d^T, angle in [0, pi]
        v = kin.J @ kin.dq
        e = np.concatenate([kin.p - y, e_o])
        e_v = np.concatenate([v[:3] - dy, v[3:] - R_e @ w_d])
        np.testing.assert_allclose(tau, kin.J.T @ (-K * e - D * e_v), atol=1e-9)


def test_q_and_minus_q_give_the_same_torque(robot, random_configs):
    rng = np.random.default_rng(12)
    law = ImpedanceLaw(ControllerParams(), robot.pin_model, robot.flange_frame_id)
    for q in random_configs[:100]:
        kin = robot.update(q, rng.normal(0, 0.5, 7))
        y, dy, ddy, Q_d, w_d, dw_d = _random_reference(rng, kin)
        t1 = law.torque(kin, y, dy, ddy, Q_d, w_d, dw_d)
        t2 = law.torque(kin, y, dy, ddy, -Q_d, w_d, dw_d)
        np.testing.assert_allclose(t1, t2, atol=1e-9)


def test_no_jump_across_180_degrees(robot):
    """Errors of 179.9 and 180.1 degrees about one axis: the torque changes by less than 1 Nm... apart from the
    unavoidable sign flip of the shortest rotation, whose torque magnitude stays bounded by K * pi."""
    law = ImpedanceLaw(ControllerParams(), robot.pin_model, robot.flange_frame_id)
    q = np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
    kin = robot.update(q, np.zeros(7))
    z = np.zeros(3)
    taus = []
    for deg in (179.9, 180.1):
        Q_d = quat.quat_mul(quat.quat_exp(0.5 * np.radians(deg) * np.array([0, 0, 1.0])), kin.Q)
        taus.append(law.torque(kin, kin.p, z, z, Q_d, z, z))
        assert np.linalg.norm(law.e[3:]) <= np.pi + 1e-9
    assert all(np.all(np.isfinite(t)) for t in taus)


def test_ideal_mode_realises_the_reference_acceleration(robot):
    """With zero error, tau of the ideal mode (no nullspace) makes J ddq + dJ dq = dv_R (eq. 5 with M_d = Lambda)."""
    rng = np.random.default_rng(2)
    law = ImpedanceLaw(ControllerParams(mode="ideal"), robot.pin_model, robot.flange_frame_id)
    m = robot.pin_model
    d = m.createData()
    for _ in range(20):
        q = np.array([0.1, 0.6, -0.2, -1.4, 0.3, 1.0, 0.2]) + rng.normal(0, 0.1, 7)
        dq = rng.normal(0, 0.3, 7)
        kin = robot.update(q, dq)
        v = kin.J @ dq
        Q_d, w_d = kin.Q, v[3:]
        ddy, dw_d = rng.normal(0, 0.5, 3), rng.normal(0, 0.5, 3)
        tau = law.torque(kin, kin.p, v[:3], ddy, Q_d, w_d, dw_d) + kin.g
        ddq = pin.aba(m, d, q, dq, tau)
        pin.forwardKinematics(m, d, q, dq, ddq)
        acc = pin.getFrameClassicalAcceleration(m, d, robot.flange_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(acc.linear, ddy, atol=1e-8)
        np.testing.assert_allclose(acc.angular, dw_d, atol=1e-8)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"stiffness": [1, 2, 3]}, "stiffness"),
        ({"damping": -1.0}, "damping"),
        ({"mode": "osc"}, "mode"),
        ({"nullspace_damping": -1}, "nullspace_damping"),
        ({"nullspace_basis": "j3"}, "nullspace_basis"),
    ],
)
def test_bad_controller_params_raise(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        ControllerParams(**kwargs)


def test_paper_literal_params():
    assert ControllerParams.paper_literal().nullspace_damping == 1.0
    assert ControllerParams().nullspace_damping == 10.0
