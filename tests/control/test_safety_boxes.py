"""The safety layer's whole-observation check and stale inflation for oriented-box rows (docs/algorithm.md §7.3)."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.control.params import SafetyParams
from pliant.control.safety import SafetyLayer
from pliant.geometry.obstacles import Obstacles

LIMITS = np.array([176.0, 176.0, 110.0, 110.0, 110.0, 40.0, 40.0])
DT = 0.001
EYE = np.eye(3)[None]
E3, E1 = np.zeros((0, 3)), np.zeros(0)
NO_ROWS = (E3, E1, E3, E3, E3, E1, E3, E3, E1)  # no spheres, planes or capsules: only the box rows are judged


def _box(c=(0.5, 0.0, 0.3), r=EYE, h=(0.1, 0.1, 0.1), **kw) -> Obstacles:
    return Obstacles(box_centers=[list(c)], box_rotations=r, box_half_extents=[list(h)], **kw)


@pytest.mark.parametrize(
    ("obstacles", "why"),
    [
        (_box(c=(1e4, 0.0, 0.0)), "physical bound"),
        (_box(h=(0.1, 2e3, 0.1)), "physical bound"),
        (_box(r=5e3 * EYE), "physical bound"),
        (Obstacles.trusted(*NO_ROWS, None, np.zeros((1, 3)), EYE, np.zeros((2, 3))), "malformed"),
        (
            Obstacles.trusted(*NO_ROWS, None, np.zeros((1, 3)), np.eye(3), np.zeros((1, 3))),
            "malformed",
        ),
        (Obstacles.trusted(*NO_ROWS, None, np.zeros(3), EYE, np.zeros((1, 3))), "malformed"),
    ],
)
def test_bad_box_observations_are_rejected(obstacles: Obstacles, why: str) -> None:
    assert why in SafetyLayer(SafetyParams(), LIMITS, DT).check_obstacles(obstacles)


@pytest.mark.parametrize(
    "obstacles",
    [
        _box(),
        _box(c=(999.0, 0.0, 0.0), h=(999.0, 0.0, 0.0)),
        _box(c=(np.nan, 0.0, 0.0), h=(-1.0, 0.1, 0.1), r=np.full((1, 3, 3), np.inf)),  # the kernel drops these rows
        _box(r=2.0 * EYE),  # not a rotation: the kernel drops it
    ],
)
def test_plausible_box_observations_are_accepted(obstacles: Obstacles) -> None:
    assert SafetyLayer(SafetyParams(), LIMITS, DT).check_obstacles(obstacles) == ""


def test_stale_boxes_grow_by_the_speed_bound() -> None:
    layer = SafetyLayer(SafetyParams(obstacle_inflation="age", obstacle_speed_bound=2.0, stale_timeout=0.5), LIMITS, DT)
    ob = _box(timestamp=1.0)
    view = layer.filter_obstacles(ob, 1.1)
    np.testing.assert_allclose(view.obstacles.box_half_extents, [[0.1 + 0.2] * 3])
    np.testing.assert_array_equal(view.obstacles.box_centers, ob.box_centers)
    np.testing.assert_array_equal(view.obstacles.box_rotations, ob.box_rotations)
