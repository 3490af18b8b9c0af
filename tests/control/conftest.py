"""Closed-loop fixtures: the feasibility study's reaching task (docs/algorithm.md §8.1)."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.avoidance.params import AvoidanceParams
from pliant.control.controller import Controller
from pliant.control.params import ControllerParams
from pliant.dmp.params import DMPParams
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.sim.plant import MuJoCoPlant
from pliant.sim.scene import PlantOptions, SceneBuilder

GOAL_OFFSET = np.array([-0.17, 0.45, -0.015])


@pytest.fixture(scope="session")
def reaching_demo(robot):
    kin = robot.update(Q_START, np.zeros(7))
    return min_jerk_demo(kin.p, kin.p + GOAL_OFFSET, q0=kin.Q, q_goal=kin.Q, duration=10.0)


@pytest.fixture(scope="session")
def make_loop(robot, reaching_demo):
    """Build (controller, plant) for the reaching task; keyword args tune plant, DMP and controller."""

    def build(
        plant: PlantOptions | None = None,
        dmp: DMPParams | None = None,
        params: ControllerParams | None = None,
        control_dt: float = 0.001,
    ):
        dmp_ = VirtualDMP.learn(reaching_demo, dmp or DMPParams())
        ctrl = Controller(robot, dmp_, params, avoidance=AvoidanceParams(), dt=control_dt)
        mj = MuJoCoPlant(SceneBuilder(plant or PlantOptions()).compile(), control_dt, robot.description.joint_names)
        mj.reset(Q_START)
        ctrl.reset(mj.read())
        return ctrl, mj

    return build


@pytest.fixture(scope="session")
def workbench():
    return Obstacles.workbench()
