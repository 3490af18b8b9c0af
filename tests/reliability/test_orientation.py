"""Catalogue #8 (docs/safety.md §3): orientation edge cases, at the impedance level and through a DMP goal orientation.

Q and -Q are the same rotation, so the torque must not depend on the sign (|dtau| < 1e-9 Nm). Near a
180 deg error the shortest-path error vector e_o = 2 log(Q conj(Q_d)) flips sign; the impedance law's
hysteresis (ControllerParams.orientation_hysteresis) keeps the branch it came from, so a sweep through the half
turn gives a continuous torque, and a memoryless jump (a fresh law) is still rate limited by the safety layer.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from reliability_fixtures import GOAL_OFFSET, Q_START, RATE_EPS, RATE_LIMIT

from pliant.avoidance.params import AvoidanceParams
from pliant.control.controller import Controller
from pliant.control.impedance import ImpedanceLaw
from pliant.control.params import ControllerParams, SafetyParams
from pliant.control.safety import SafetyLayer
from pliant.control.state import RobotState
from pliant.dmp.params import DMPParams
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.geometry.quaternion import quat_exp, quat_mul

DT = 0.001
ZERO3 = np.zeros(3)
#: A moving, non-trivial state: the velocity terms of e_v take part too.
DQ = np.array([0.1, -0.2, 0.15, 0.05, -0.3, 0.2, 0.4])


def _rot(axis, angle):
    """Unit quaternion of a rotation by ``angle`` [rad] about ``axis``."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    return quat_exp(0.5 * angle * a)


@pytest.fixture(scope="module")
def law(robot):
    return ImpedanceLaw(ControllerParams(), robot)


@pytest.fixture(scope="module")
def kin(robot):
    return robot.update(Q_START + 0.1, DQ)


def _terms(law, kin, Q_d, w_d=ZERO3):
    y = kin.p + np.array([0.01, -0.02, 0.03])
    return law.torque(kin, y, np.array([0.01, 0.0, -0.02]), ZERO3, Q_d, w_d, ZERO3)


def _tau(law, kin, Q_d, w_d=ZERO3):
    return _terms(law, kin, Q_d, w_d).tau


@pytest.mark.parametrize("angle_deg", [0.0, 30.0, 120.0, 179.9, 180.0])
def test_desired_q_and_minus_q_give_the_same_torque(law, kin, angle_deg):
    Q_d = quat_mul(_rot([0.3, -1.0, 0.5], np.radians(angle_deg)), kin.Q)
    w_d = np.array([0.2, 0.1, -0.3])
    diff = np.abs(_tau(law, kin, Q_d, w_d) - _tau(law, kin, -Q_d, w_d)).max()
    assert diff < 1e-9


@pytest.mark.parametrize("angle_deg", [0.0, 45.0, 179.9])
def test_measured_q_and_minus_q_give_the_same_torque(law, kin, angle_deg):
    Q_d = quat_mul(_rot([1.0, 0.2, 0.0], np.radians(angle_deg)), kin.Q)
    flipped = replace(kin, Q=-kin.Q)
    assert np.abs(_tau(law, kin, Q_d) - _tau(law, flipped, Q_d)).max() < 1e-9


def _errors_near_pi(law, kin, memory=False):
    """Torque and e_o at 179.9 and 180.1 deg; ``memory``: one sweep (hysteresis acts), else a fresh law each."""
    axis = np.array([0.2, 0.9, -0.4])
    out = {}
    law.reset()
    for deg in (179.9, 180.1):
        if not memory:
            law.reset()
        Q_d = quat_mul(_rot(axis, -np.radians(deg)), kin.Q)  # Q conj(Q_d) = rot(axis, +deg)
        terms = _terms(law, kin, Q_d)
        out[deg] = (terms.tau, terms.e_o)
    return out, axis / np.linalg.norm(axis)


def test_error_near_pi_takes_the_shortest_path(law, kin):
    """No 2 pi wrap-around in the error: ||e_o|| <= pi, equal magnitudes, mirrored about the axis."""
    out, axis = _errors_near_pi(law, kin)
    e1, e2 = out[179.9][1], out[180.1][1]
    assert np.linalg.norm(e1) == pytest.approx(np.radians(179.9), abs=1e-9)
    assert np.linalg.norm(e2) == pytest.approx(np.radians(179.9), abs=1e-9)  # 180.1 deg = -179.9 deg
    assert e1 @ axis == pytest.approx(np.radians(179.9), abs=1e-9)
    assert e2 @ axis == pytest.approx(-np.radians(179.9), abs=1e-9)


def test_flip_near_pi_is_rate_limited_by_the_safety_layer(law, kin, robot):
    """A memoryless flip of e_o at 180 deg (e.g. a new goal) reaches the robot only at the rate limit."""
    out, _ = _errors_near_pi(law, kin)
    layer = SafetyLayer(SafetyParams(), robot.effort_limit, DT)
    first = layer.limit(kin.g + out[179.9][0]).tau
    second = layer.limit(kin.g + out[180.1][0]).tau
    raw = np.abs(out[180.1][0] - out[179.9][0]).max()
    assert raw > 10.0  # the unshaped flip is large (measured ~ 2 x 100 Nm/rad x pi through J^T)
    assert np.abs(second - first).max() <= RATE_LIMIT * DT + RATE_EPS


def test_raw_torque_continuous_across_180_degrees(law, kin):
    """Catalogue #8: ||dtau|| < 1 Nm between 179.9 and 180.1 deg errors reached by a continuous motion."""
    out, _ = _errors_near_pi(law, kin, memory=True)
    assert np.linalg.norm(out[180.1][0] - out[179.9][0]) < 1.0
    assert np.linalg.norm(out[180.1][1]) == pytest.approx(np.radians(180.1), abs=1e-9)  # past pi, same branch


# -- through a DMP goal orientation ------------------------------------------------------------------
@pytest.fixture(scope="module")
def turning_demo(robot):
    kin = robot.update(Q_START, np.zeros(7))
    q_goal = quat_mul(_rot([0.0, 0.0, 1.0], np.radians(60.0)), kin.Q)
    return min_jerk_demo(kin.p, kin.p + GOAL_OFFSET, q0=kin.Q, q_goal=q_goal, duration=2.0)


@pytest.mark.parametrize("goal_deg", [60.0, 179.9])
def test_dmp_goal_q_and_minus_q_give_the_same_torque(robot, turning_demo, goal_deg):
    """The same measured states through two controllers whose DMP goals are Q_g and -Q_g: equal commands."""
    kin0 = robot.update(Q_START, np.zeros(7))
    Q_g = quat_mul(_rot([0.0, 0.3, 1.0], np.radians(goal_deg)), kin0.Q)
    taus, refs = [], []
    for sign in (1.0, -1.0):
        dmp = VirtualDMP.learn(turning_demo, DMPParams())
        ctrl = Controller(robot, dmp, avoidance=AvoidanceParams(), dt=DT)
        state = RobotState(0.0, Q_START.copy(), np.zeros(7))
        ctrl.reset(state)
        ctrl.dmp.reset(kin0.p, kin0.Q, goal_Q=sign * Q_g)
        rng = np.random.default_rng(3)  # the same "measured" states for both controllers
        tau, qd = [], []
        for k in range(1, 400):
            q = Q_START + 0.02 * np.sin(k * DT * np.arange(1, 8))
            out = ctrl.step(RobotState(k * DT, q, 0.01 * rng.standard_normal(7)))
            tau.append(out.tau_cmd)
            qd.append(out.reference.Q_d * np.sign(out.reference.Q_d @ Q_g))
        taus.append(np.array(tau))
        refs.append(np.array(qd))
    assert np.abs(refs[0][-1] - refs[0][0]).max() > 1e-3  # the reference does turn
    np.testing.assert_allclose(refs[1], refs[0], atol=1e-9)
    assert np.abs(taus[1] - taus[0]).max() < 1e-9
