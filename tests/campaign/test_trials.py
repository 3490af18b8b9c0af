"""Randomized trials: a function of (seed, index) alone, on a collision course with the nominal path."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.campaign.trials import NominalPath, TrialRanges, sample_trial, trial_config
from pliant.errors import ConfigError
from pliant.scenarios.config import validate
from pliant.scenarios.registry import config_data


@pytest.fixture(scope="module")
def base() -> dict:
    return config_data("s1_three_spheres")


@pytest.fixture(scope="module")
def path(base) -> NominalPath:
    return NominalPath.of_config(base)


def test_a_trial_depends_on_the_seed_and_index_only(path):
    a = [sample_trial(7, i, path) for i in (3, 0, 5)]
    b = [sample_trial(7, i, path) for i in (5, 3, 0)]
    assert a[0] == b[1] and a[1] == b[2] and a[2] == b[0]  # any order
    assert sample_trial(7, 3, path) != sample_trial(8, 3, path)
    assert sample_trial(7, 3, path) != sample_trial(7, 4, path)


def test_the_sampled_parameters_stay_in_their_ranges(path):
    r = TrialRanges()
    trials = [sample_trial(0, i, path) for i in range(200)]
    assert {len(t.obstacles) for t in trials} == set(range(r.obstacles[0], r.obstacles[1] + 1))
    speeds = [o.speed for t in trials for o in t.obstacles]
    assert r.speed[0] <= min(speeds) and max(speeds) <= r.speed[1]
    assert all(r.latency[0] <= t.latency <= r.latency[1] and r.rate[0] <= t.rate <= r.rate[1] for t in trials)
    assert all(0.0 <= t.noise <= r.noise[1] for t in trials)
    shapes = {o.shape for t in trials for o in t.obstacles}
    assert shapes == {"sphere", "capsule"}
    share = np.mean([t.undetected_region is not None for t in trials])
    assert abs(share - r.undetected_fraction) < 0.1


def test_every_obstacle_crosses_the_nominal_path_within_its_miss_distance(base, path):
    """At its crossing time each obstacle's centre is within ``miss`` of the flange's nominal position."""
    trial = sample_trial(1, 2, path, TrialRanges(obstacles=(5, 5)))
    data = trial_config(base, trial, path)
    for o, entry in zip(trial.obstacles, data["obstacles"], strict=False):
        m = entry["motion"]
        centre = np.asarray(m["position"]) + np.asarray(m["velocity"]) * o.crossing_time
        p, tangent = path.at(o.crossing_time)
        assert np.linalg.norm(centre - p) == pytest.approx(o.miss, abs=1e-9)
        assert abs(np.dot(np.asarray(m["velocity"]) / o.speed, tangent)) < 1e-9  # across the path
        assert m["park_after"] > o.crossing_time


def test_a_trial_config_validates_and_keeps_the_base_task(base, path):
    for i in range(10):
        trial = sample_trial(3, i, path)
        config = validate(trial_config(base, trial, path))
        assert config.task[0].demo == base["task"][0]["demo"]
        assert config.perception.latency == trial.latency and config.perception.seed == trial.perception_seed
        undetected = [o for o in config.obstacles if not o.detected]
        assert len(undetected) == (trial.undetected_region is not None)


def test_an_undetected_body_waits_clear_of_the_start(base, path):
    for i in range(50):
        trial = sample_trial(4, i, path, TrialRanges(undetected_fraction=1.0))
        p, _ = path.at(trial.undetected_time)
        assert np.linalg.norm(p - path.p[0]) >= 0.25


def test_a_base_without_a_demo_is_a_config_error():
    with pytest.raises(ConfigError, match="demo"):
        NominalPath.of_config({"task": [{"goal": [0, 0, 0]}]})
