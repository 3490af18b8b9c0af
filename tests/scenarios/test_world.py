"""The tabulated world of a scenario: a caller on another clock (a driver's robot time) gets direct evaluations
and no new tables (it hit the tick-time prediction by chance and tabulated 1000 ticks every few ticks before)."""

from __future__ import annotations

import numpy as np

from pliant.scenarios import registry
from pliant.scenarios.build import build
from pliant.scenarios.runner import scenario_world


def test_a_robot_clock_gets_the_truth_without_new_tables():
    setup = build(registry.load("s1_three_spheres"))
    world = scenario_world(setup)
    first = world._table
    for k in range(3000):
        t = (1000 + k) / 1000.0 - 1.0  # a millisecond counter over 1000, less the start
        sample = world(t)
        if k % 500 == 0:
            assert sample.truth is not None
            np.testing.assert_array_equal(sample.truth.sphere_centers, setup.scene.truth(t).sphere_centers)
    assert world._table is first  # no table built for the off-schedule calls
