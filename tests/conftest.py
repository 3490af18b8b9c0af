"""Shared fixtures: one robot model per session (building it costs ~50 ms), deterministic hypothesis."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, deadline=None, max_examples=100, print_blob=True, database=None)
settings.load_profile("ci")


@pytest.fixture(scope="session")
def robot():
    from pliant.robot.model import RobotModel

    return RobotModel()


@pytest.fixture(scope="session")
def random_configs(robot):
    """200 random configurations strictly inside the joint limits (fixed seed)."""
    lo, hi = robot.position_limits
    rng = np.random.default_rng(7)
    return rng.uniform(0.95 * lo, 0.95 * hi, size=(200, robot.dof))
