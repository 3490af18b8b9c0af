"""The controller's obstacle intake (control/intake.py): accept, reject as a whole, keep the one in force."""

from __future__ import annotations

import numpy as np

from pliant.avoidance.params import AvoidanceParams
from pliant.body.flags import SafetyFlag
from pliant.control.controller import Controller
from pliant.control.state import RobotState
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel


def test_a_rejected_observation_leaves_the_one_in_force_and_is_counted():
    robot = RobotModel()
    kin = robot.update(Q_START, np.zeros(7))
    demo = min_jerk_demo(kin.p, kin.p + np.array([0.0, 0.1, 0.0]), q0=kin.Q, q_goal=kin.Q, duration=2.0)
    ctrl = Controller(robot, VirtualDMP.learn(demo), avoidance=AvoidanceParams(), estimator=None)
    q, dq = Q_START.copy(), np.zeros(7)
    good = Obstacles.workbench().with_spheres((kin.p + np.array([0.0, 0.0, 0.3]))[None, :], np.array([0.05]))
    ctrl.step(RobotState(0.001, q, dq), good)
    assert ctrl._last_obstacles is good and ctrl.obstacles_rejected == 0
    bad = Obstacles.workbench().with_spheres(np.array([[5e3, 0.0, 0.0]]), np.array([0.05]))  # beyond the bound
    out = ctrl.step(RobotState(0.002, q, dq), bad)
    assert out.flags & SafetyFlag.OBSTACLES_DROPPED and not out.faulted
    assert ctrl._last_obstacles is good and ctrl.obstacles_rejected == 1 and "physical bound" in ctrl.last_rejection
    out = ctrl.step(RobotState(0.003, q, dq), "not obstacles")  # type: ignore[arg-type]
    assert ctrl.obstacles_rejected == 2 and "not an Obstacles" in ctrl.last_rejection
    assert out.avoidance is not None and out.avoidance.closest[1] == "sphere"  # still avoiding the one in force
