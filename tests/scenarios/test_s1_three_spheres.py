"""S1 (Figs. 3a-b, 4, 5): three moving spheres, judged by the true capsule-sphere distances."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pliant.scenarios import registry

pytestmark = pytest.mark.slow

SPEED_05 = 0.5 / (2.0 * math.pi * 0.5)  # sinusoid frequency [Hz] for a 0.5 m/s peak speed at amplitude 0.5 m


@pytest.fixture(scope="module")
def s1_runs():
    slow = registry.run("s1_three_spheres", figures=False)
    fast = registry.run("s1_three_spheres", [f"obstacles.{i}.motion.frequency={SPEED_05}" for i in range(3)])
    return slow, fast


def test_s1_clearance_margin_goal_held_and_joint_limits(s1_runs):
    for result in s1_runs:
        r = result.report
        assert r["perceived_clearance_m"] >= 0.05  # S1's stated margin at sphere speeds <= 0.5 m/s
        assert r["goal_error_after_deadline_m"] < 0.01  # from 1.5 T to the end of the run
        assert min(r["min_joint_limit_margin_rad"]) >= 0.0
        assert not r["mujoco_warnings"] and not r["nan_in_torque"]
        assert all(r["passed"].values()), r["passed"]


def test_s1_spheres_really_moved_at_half_a_metre_per_second(s1_runs):
    _, fast = s1_runs
    centers, t = fast.log["obstacle_centers"], fast.log["t"]
    before_park = t < 6.9
    speed = np.linalg.norm(np.diff(centers[before_park], axis=0), axis=2) / np.diff(t[before_park])[:, None]
    assert speed.max() == pytest.approx(0.5, rel=0.02)
