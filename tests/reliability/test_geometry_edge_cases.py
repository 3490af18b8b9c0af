"""Catalogue #2 (degenerate geometry in closed loop) and #4 (far field: the signal vanishes), docs/safety.md §3."""

from __future__ import annotations

import numpy as np
import pytest
from reliability_fixtures import (
    Q_START,
    RATE_EPS,
    RATE_LIMIT,
    capsule_frame,
    max_rate_step,
    run,
    sphere,
    sphere_clearance,
    torque_series,
)

from pliant.geometry.obstacles import Obstacles
from pliant.robot.model import RobotModel

pytestmark = pytest.mark.slow
DT = 0.001
DURATION = 2.0
#: A point 0.15 m to the side of the reaching path (the flange passes it at t ~ 5 s; within rho from t = 0).
NEAR = np.array([0.55, 0.25, 0.40])


@pytest.fixture(scope="module")
def geo():
    return RobotModel()


def _positions(outs):
    return np.array([o.p for o in outs])


@pytest.fixture(scope="module")
def free_run(loop_factory):
    ctrl, plant = loop_factory()
    return run(ctrl, plant, DURATION, lambda t, p: Obstacles.none())


# -- #4 far field ---------------------------------------------------------------------------------
@pytest.mark.parametrize("distance", [10.0, 1e6])
def test_far_obstacle_gives_exactly_zero_signal_and_the_free_trajectory(loop_factory, free_run, distance):
    ctrl, plant = loop_factory()
    far = sphere(np.array([distance, 0.0, 0.5]), 0.1)
    outs = run(ctrl, plant, DURATION, lambda t, p: far)
    rho = ctrl.avoidance.params.rho
    assert all(o.avoidance.m == rho for o in outs)  # m defined: every pair saturated -> exactly rho
    assert all(np.all(o.avoidance.dq_obs == 0.0) and np.all(o.avoidance.v_obs == 0.0) for o in outs)
    deviation = np.abs(_positions(outs) - _positions(free_run)).max()
    assert deviation < 1e-9  # measured: 0.0 (bit-identical)


def test_no_obstacles_at_all(free_run):
    """N = 0: m = rho, q̇_obs = 0 and the reaching motion proceeds (flange moves along the demo)."""
    assert all(o.avoidance.m == 0.38 and np.all(o.avoidance.dq_obs == 0.0) for o in free_run)
    assert all(np.isinf(o.avoidance.d_min) for o in free_run)
    assert np.linalg.norm(free_run[-1].p - free_run[0].p) > 1e-3


# -- #2 degenerate geometry -----------------------------------------------------------------------
def test_two_coincident_spheres_act_exactly_like_one(loop_factory):
    """m = N / sum 1/H_j: two identical obstacles give the same m and gradient as one (eqs. 11-13)."""
    one = sphere(NEAR, 0.05)
    two = Obstacles(sphere_centers=[NEAR, NEAR], sphere_radii=[0.05, 0.05])
    runs = []
    for obs in (one, two):
        ctrl, plant = loop_factory()
        runs.append(run(ctrl, plant, DURATION, lambda t, p, obs=obs: obs))
    assert max(np.linalg.norm(o.avoidance.dq_obs) for o in runs[0]) > 1e-3  # the sphere is active
    np.testing.assert_allclose([o.avoidance.m for o in runs[1]], [o.avoidance.m for o in runs[0]], rtol=1e-12, atol=0)
    assert np.abs(_positions(runs[1]) - _positions(runs[0])).max() < 1e-9


def test_zero_radius_sphere_distance_matches_point_segment_formula(loop_factory, geo):
    # The kernel's geometry seen through the controller: pinned to the path without the estimator, where the
    # avoidance sees the observation itself (fresh every tick: no inflation), so its distance is the exact
    # point-segment distance. With the estimator the radius would carry min(2 sigma, 0.2 m) of inflation.
    ctrl, plant = loop_factory(estimator=None)
    assert ctrl.estimator is None
    obs = sphere(NEAR, 0.0)
    qs = []

    def hook(t, p):
        qs.append(p.data.qpos[:7].copy())
        return obs

    outs = run(ctrl, plant, DURATION, hook)
    taus = torque_series(outs)
    assert np.all(np.isfinite(taus)) and max_rate_step(taus) <= RATE_LIMIT * DT + RATE_EPS
    ref = np.array([sphere_clearance(geo, q, NEAR, 0.0) for q in qs])
    got = np.array([o.avoidance.capsule_min_distance for o in outs])
    np.testing.assert_allclose(got, ref, atol=1e-9)
    assert max(np.linalg.norm(o.avoidance.dq_obs) for o in outs) > 1e-3


@pytest.mark.parametrize("capsule", [2, 4], ids=["C3", "C5"])
def test_sphere_centred_on_a_capsule_axis(loop_factory, geo, capsule):
    """Centre exactly on the axis (the normal is undefined there): the fallback keeps everything finite."""
    c, _, rc = capsule_frame(geo, Q_START, capsule)
    obs = sphere(c, 0.01)
    # geometry seen through the controller (the exact depth of the first tick): pinned to the path without the
    # estimator, whose inflation would add min(2 sigma, 0.2 m) to the radius
    ctrl, plant = loop_factory(estimator=None)
    assert ctrl.estimator is None
    outs = run(ctrl, plant, 0.5, lambda t, p: obs)
    taus = torque_series(outs)
    assert np.all(np.isfinite(taus))
    assert np.all(np.abs(taus) <= ctrl.robot.effort_limit)
    assert max_rate_step(taus) <= RATE_LIMIT * DT + RATE_EPS
    sig0 = outs[0].avoidance
    assert sig0.capsule_min_distance[capsule] == pytest.approx(-(rc + 0.01), abs=1e-12)
    assert np.all(np.isfinite(sig0.dm_dq)) and np.linalg.norm(sig0.dm_dq) > 0.0  # a direction was chosen
    vmax = ctrl.avoidance.params.velocity_fraction * ctrl.robot.velocity_limit
    assert all(np.all(np.abs(o.avoidance.dq_obs) <= vmax * (1 + 1e-12)) for o in outs)
    assert not plant.warnings()
