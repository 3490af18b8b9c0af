"""The controller's task part (control/task.py): the DMP's step from the robot clock, moving goals."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.body.flags import SafetyFlag
from pliant.control.controller import Controller
from pliant.control.state import RobotState
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def _controller(robot: RobotModel, **kwargs) -> Controller:
    kin = robot.update(Q_START, np.zeros(7))
    demo = min_jerk_demo(kin.p, kin.p + np.array([0.0, 0.1, 0.0]), q0=kin.Q, q_goal=kin.Q, duration=2.0)
    ctrl = Controller(robot, VirtualDMP.learn(demo), **kwargs)
    ctrl.reset(RobotState(0.0, Q_START.copy(), np.zeros(7)))
    return ctrl


def test_the_dmp_steps_by_the_time_that_passed_capped_at_the_missed_cycle_limit(robot):
    ctrl = _controller(robot)
    ctrl._t_dmp = 1.0
    assert ctrl._dmp_dt(1.001 + 5e-10, commit=False) == ctrl.dt  # on time (within 1 ns): the nominal period
    assert ctrl._dmp_dt(1.0035, commit=False) == pytest.approx(0.0035)  # late: the measured time
    cap = (ctrl.safety.params.max_missed_cycles + 1) * ctrl.dt
    assert ctrl._dmp_dt(2.0) == pytest.approx(cap) and ctrl._t_dmp == 2.0  # committed


def test_a_moving_goal_that_fails_latches_and_the_output_keeps_the_last_goal(robot):
    def goal(t: float):
        if t > 0.005:
            raise RuntimeError("tracker lost")
        return np.array([0.5, 0.1, 0.5]), np.zeros(3)

    ctrl = _controller(robot, goals=[goal])
    q, dq = Q_START.copy(), np.zeros(7)
    out = ctrl.step(RobotState(0.001, q, dq))
    np.testing.assert_array_equal(out.goal, [0.5, 0.1, 0.5])
    flags = 0
    for k in range(2, 10):
        out = ctrl.step(RobotState(k * 1e-3, q, dq))
        flags |= out.flags
    assert out.faulted and flags & SafetyFlag.GOAL_NONFINITE  # on the tick it failed; holds after it
    np.testing.assert_array_equal(out.goal, [0.5, 0.1, 0.5])
    assert "tracker lost" in ctrl.safety.fault_reason
