"""Uncertainty inflation in the safety layer, and the estimator in the controller's tick (docs/algorithm.md §9.4)."""

from __future__ import annotations

import numpy as np
import pytest
from estimation_stream import fed_ticks

from pliant.avoidance.params import AvoidanceParams
from pliant.body.flags import SafetyFlag
from pliant.control.controller import Controller
from pliant.control.params import SafetyParams
from pliant.control.safety import SafetyLayer
from pliant.control.state import RobotState
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.estimation import EstimatorParams, ObstacleEstimator
from pliant.geometry.obstacles import Obstacles
from pliant.perception.sensor import Perception, PerceptionModel
from pliant.robot.description import Q_START

LIMITS = np.array([320.0, 320, 176, 176, 110, 40, 40])
DT = 1e-3
RADIUS = 0.1
VELOCITY = np.array([0.0, -0.25, 0.0])  # [m/s], an S1 sphere's peak speed
START = np.array([0.5, 0.3, 0.45])


def _truth(t: float) -> Obstacles:
    return Obstacles(sphere_centers=[START + VELOCITY * t], sphere_radii=[RADIUS], sphere_velocities=[VELOCITY])


def _sensed(model: PerceptionModel, duration: float, params: EstimatorParams | None = None):
    """Yield (t, view of the "uncertainty" rule, true centre) per 1 kHz tick."""
    sensor, est = Perception(model), ObstacleEstimator(params)
    layer = SafetyLayer(SafetyParams(), LIMITS, DT)
    for t, truth in fed_ticks(sensor, est, _truth, duration, DT):
        yield t, layer.filter_estimated(est.predict(t), t), truth.sphere_centers[0]


def test_a_steady_latency_with_good_tracking_inflates_by_millimetres(record_property):
    """100 ms latency, 1 kHz, 2 mm noise: the age rule grew every radius by 2 m/s x 0.1 s = 0.2 m."""
    grow, miss = [], []
    for t, view, centre in _sensed(PerceptionModel(latency=0.1, noise_std=0.002, seed=1), 3.0):
        assert not view.pause
        if t >= 0.1:  # (the first frame is delivered at once)
            assert view.flags == SafetyFlag.OBSTACLES_STALE  # predicted from a frame 0.1 s old
        if t >= 1.0:
            o = view.obstacles
            grow.append(o.sphere_radii[0] - RADIUS)
            miss.append(np.linalg.norm(o.sphere_centers[0] - centre))
    grow_a, miss_a = np.array(grow), np.array(miss)
    record_property("inflation_median_m", float(np.median(grow_a)))
    assert np.all(grow_a < 0.01)  # measured 4.5 mm (2 sigma; the age rule: 200 mm)
    assert np.all(grow_a > 0.001)
    assert np.all(miss_a < grow_a)  # the inflated predicted sphere contains the true one (measured miss <= 1.1 mm)


def test_an_outage_pauses_and_grows_at_the_speed_bound():
    """The sigma part of the growth stays within inflation_bound; once the newest frame is older than outage_after
    the speed bound adds obstacle_speed_bound x (age - outage_after) (docs/algorithm.md §9.4)."""
    model = PerceptionModel(rate=30.0, latency=0.05, noise_std=0.01, blackouts=((1.0, 2.5),), seed=2)
    prm = SafetyParams()
    paused_at = []
    last_frame = 0.967  # the last frame before the blackout is taken at ~0.967 s
    for t, view, _ in _sensed(model, 3.5, EstimatorParams(measurement_std=0.01)):
        o = view.obstacles
        outage = prm.obstacle_speed_bound * max(t - last_frame - prm.outage_after, 0.0) if t < 2.5 + 0.05 else 0.0
        assert o.sphere_radii[0] - RADIUS <= prm.inflation_bound + outage + 0.07 + 1e-12  # + the 33 ms frame period
        if 1.3 < t < 2.5:  # deep in the outage: at least the speed bound's growth
            assert o.sphere_radii[0] - RADIUS >= prm.obstacle_speed_bound * (t - 1.0 - prm.outage_after) - 1e-9
        if view.pause:
            assert view.flags == SafetyFlag.OBSTACLES_STALE | SafetyFlag.DMP_PAUSED
            paused_at.append(t)
    paused = np.array(paused_at)
    # the last frame before the blackout was taken at ~0.967 s: paused once it is 0.5 s old, until frames return
    assert paused.min() == pytest.approx(0.967 + prm.stale_timeout, abs=0.035)
    assert paused.max() == pytest.approx(2.5 + 0.05, abs=0.035)


# -- in the controller ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def dmp(robot):
    kin = robot.update(Q_START, np.zeros(7))
    return VirtualDMP.learn(
        min_jerk_demo(kin.p, kin.p + np.array([-0.17, 0.45, -0.015]), q0=kin.Q, q_goal=kin.Q, duration=5.0)
    )


def _state(t: float) -> RobotState:
    return RobotState(t, np.array(Q_START, dtype=float), np.zeros(7))


def test_the_age_switch_reproduces_the_old_radii_exactly(robot, dmp):
    """With "age" the controller has no estimator: a 0.1 s old observation is seen as r + 2 m/s x 0.1 s."""
    ctrl = Controller(robot, dmp, avoidance=AvoidanceParams(), safety=SafetyParams(obstacle_inflation="age"))
    assert ctrl.estimator is None
    ctrl.reset(_state(0.0))
    stale = Obstacles(sphere_centers=[START], sphere_radii=[RADIUS], timestamp=0.9)
    out = ctrl.step(_state(1.0), stale)
    assert out.flags & SafetyFlag.OBSTACLES_STALE
    ref = Controller(robot, dmp, avoidance=AvoidanceParams(), estimator=None)
    ref.reset(_state(0.0))
    grown = Obstacles(sphere_centers=[START], sphere_radii=[RADIUS + 2.0 * (1.0 - 0.9)], timestamp=1.0)
    expected = ref.step(_state(1.0), grown)
    assert out.avoidance is not None and expected.avoidance is not None
    np.testing.assert_array_equal(out.avoidance.capsule_min_distance, expected.avoidance.capsule_min_distance)


def test_the_controller_feeds_new_frames_and_avoids_the_prediction(robot, dmp):
    ctrl = Controller(robot, dmp, avoidance=AvoidanceParams())
    assert ctrl.estimator is not None
    ctrl.reset(_state(0.0))
    sensor = Perception(PerceptionModel(rate=30.0, latency=0.1))
    flags = []
    for i in range(1500):
        t = i * DT
        out = ctrl.step(_state(t), sensor.step(t, _truth(t)))
        flags.append(out.flags)
    est = ctrl.estimator
    assert est.tracks_opened == 1 and est.stamps_ignored == 0 and est.outliers == 0
    assert 1.399 - 1 / 30 <= est.estimate.measured <= 1.399  # the newest frame: taken >= 0.1 s before 1.499 s
    assert not any(f & SafetyFlag.DMP_PAUSED for f in flags)
    # the avoidance saw the sphere where it is now, not where the frame saw it
    seen = ctrl.safety.filter_estimated(est.predict(1.499), 1.499).obstacles
    np.testing.assert_allclose(seen.sphere_centers[0], _truth(1.499).sphere_centers[0], atol=2e-3)
    ctrl.reset(_state(0.0))
    assert est.n_tracks == 0 and est.estimate.measured is None


def test_an_outage_pauses_the_dmp_in_the_controller(robot, dmp):
    ctrl = Controller(robot, dmp, avoidance=AvoidanceParams())
    ctrl.reset(_state(0.0))
    frame = Obstacles(sphere_centers=[START], sphere_radii=[RADIUS], timestamp=0.0)
    x = []
    for i in range(800):
        t = i * DT
        out = ctrl.step(_state(t), frame if i == 0 else None)  # one frame, then nothing
        x.append(out.reference.x)
        assert bool(out.flags & SafetyFlag.DMP_PAUSED) == (t > 0.5 + 1e-9)
    assert np.all(np.diff(x)[600:] == 0.0)
