"""The flange-only baseline: Hoffmann et al. (2009)'s steering term, alone and in the closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pliant.avoidance.steering import SteeringParams, steering_acceleration
from pliant.control.params import ControllerParams
from pliant.errors import ConfigError
from pliant.geometry.obstacles import Obstacles

P = SteeringParams()


def sphere(c, r=0.05) -> Obstacles:
    return Obstacles(sphere_centers=np.array([c], dtype=float), sphere_radii=np.array([r]))


def test_the_term_is_the_papers_formula_and_turns_the_velocity_away_from_the_obstacle():
    y, z = np.zeros(3), np.array([1.0, 0.0, 0.0])
    phi = 0.2
    o = 0.2 * np.array([math.cos(phi), math.sin(phi), 0.0])  # ahead, to the left (+y)
    p = steering_acceleration(y, z, sphere(o), P)
    assert np.linalg.norm(p) == pytest.approx(P.gamma * phi * math.exp(-P.beta * phi), rel=1e-9)
    assert abs(p @ z) < 1e-9  # a rotation of z by 90 degrees
    assert p[1] < 0.0  # away from the obstacle's side


def test_no_term_without_motion_out_of_range_or_straight_behind():
    y, z = np.zeros(3), np.array([1.0, 0.0, 0.0])
    assert not steering_acceleration(y, np.zeros(3), sphere([0.2, 0.05, 0]), P).any()  # z = 0
    assert not steering_acceleration(y, z, sphere([0.5, 0.05, 0]), P).any()  # surface 0.45 m > 0.38 m
    assert not steering_acceleration(y, z, None, P).any()
    assert not steering_acceleration(y, z, sphere([-0.2, 0, 0]), P).any()  # behind, on the line: phi = pi
    assert not steering_acceleration(y, z, sphere([np.nan, 0, 0]), P).any()  # a bad row steers nothing


def test_a_capsule_steers_from_its_nearest_axis_point():
    y, z = np.zeros(3), np.array([1.0, 0.0, 0.0])
    a, b = np.array([[0.2, 0.05, -0.3]]), np.array([[0.2, 0.05, 0.3]])
    bar = Obstacles(capsule_A=a, capsule_B=b, capsule_radii=np.array([0.03]))
    assert np.allclose(steering_acceleration(y, z, bar, P), steering_acceleration(y, z, sphere([0.2, 0.05, 0]), P))


@pytest.mark.parametrize("name", ["gamma", "beta", "influence"])
def test_bad_parameters_are_config_errors(name):
    with pytest.raises(ConfigError, match=name):
        SteeringParams(**{name: 0.0})
    with pytest.raises(ConfigError, match="obstacle_coupling"):
        ControllerParams(obstacle_coupling="telepathy")


def test_in_the_closed_loop_the_flange_passes_a_sphere_beside_its_path_farther_than_without_avoidance():
    """A static sphere 3 cm beside the S1 reach at its midpoint: the steering term moves the flange away from it
    (Hoffmann's term turns the reference velocity), where the compliant controller without avoidance runs into it;
    the goal is reached either way."""
    from pliant.campaign.trials import NominalPath
    from pliant.scenarios.config import apply_overrides, validate
    from pliant.scenarios.registry import config_data
    from pliant.scenarios.runner import run_config

    base = config_data("s1_three_spheres")
    path = NominalPath.of_config(base)
    p, tangent = path.at(0.5 * path.duration)
    side = np.cross(tangent, [0.0, 0.0, 1.0])
    centre = p + 0.03 * side / np.linalg.norm(side)
    data = {k: v for k, v in base.items() if k not in ("obstacles", "checks", "video")}
    data |= {"name": "steering_test", "duration": 14.0}
    data["obstacles"] = [{"name": "ball", "radius": 0.05, "motion": {"type": "static", "position": centre.tolist()}}]
    gaps = {}
    runs = (("off", ["controller.use_avoidance=false"]), ("steer", ["controller.obstacle_coupling=flange_steering"]))
    for label, ov in runs:
        log, _ = run_config(validate(apply_overrides(dict(data), ov)))
        gaps[label] = float(np.linalg.norm(log["p"] - centre, axis=1).min()) - 0.05
        assert np.linalg.norm(log["p"][-1] - log["goal"][-1]) < 0.01
    assert gaps["off"] < 0.0  # without avoidance the flange passes through the sphere's surface
    assert gaps["steer"] > gaps["off"] + 0.02, gaps
