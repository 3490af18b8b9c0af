"""Fixtures of the reliability suite (docs/safety.md §3): the feasibility study's reaching task."""

from __future__ import annotations

import numpy as np
import pytest
from reliability_fixtures import GOAL_OFFSET, Q_START, build_loop

from pliant.dmp.synthetic import min_jerk_demo


@pytest.fixture(scope="session")
def reach_demo(robot):
    kin = robot.update(Q_START, np.zeros(7))
    return min_jerk_demo(kin.p, kin.p + GOAL_OFFSET, q0=kin.Q, q_goal=kin.Q, duration=10.0)


@pytest.fixture(scope="session")
def loop_factory(robot, reach_demo):
    """Build (controller, plant) for the reaching task; keyword arguments as ``build_loop``."""

    def build(**kwargs):
        return build_loop(robot, reach_demo, **kwargs)

    return build
