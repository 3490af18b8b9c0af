"""Catalogue #1 (docs/safety.md §3): finite outputs under NaN/Inf/1e308 in the robot state, the obstacles and the goal.

One controller (no plant needed) is reset at the reaching task's start before every example, stepped once
with a good state, then once with the corrupted input. Reset makes every example start from the same state.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reliability_fixtures import Q_START, RATE_EPS, RATE_LIMIT

from pliant.avoidance.params import AvoidanceParams
from pliant.body.flags import SafetyFlag
from pliant.control.controller import Controller
from pliant.control.state import RobotState
from pliant.dmp.params import DMPParams
from pliant.dmp.virtual import VirtualDMP
from pliant.geometry.obstacles import Obstacles

DT = 0.001
NONFINITE = [np.nan, np.inf, -np.inf]
#: A good obstacle 0.1 m from the arm's C5/C6 region plus the workbench; bad rows are appended to it.
GOOD_CENTER = np.array([0.5, 0.2, 0.45])
GOOD_RADIUS = 0.05
settings_ctrl = settings(max_examples=50, deadline=None, derandomize=True, database=None)


@pytest.fixture(scope="module")
def ctrl(robot, reach_demo):
    """The default controller: the obstacle estimator with uncertainty inflation (docs/algorithm.md §9)."""
    return Controller(robot, VirtualDMP.learn(reach_demo, DMPParams()), avoidance=AvoidanceParams(), dt=DT)


@pytest.fixture(scope="module")
def ctrl_raw(robot, reach_demo):
    """Without the estimator: the avoidance kernel sees the observation's own rows (docs/algorithm.md §6.8)."""
    dmp = VirtualDMP.learn(reach_demo, DMPParams())
    return Controller(robot, dmp, avoidance=AvoidanceParams(), dt=DT, estimator=None)


def _state(t, q=None, dq=None):
    return RobotState(t, Q_START.copy() if q is None else q, np.zeros(7) if dq is None else dq)


def _good_obstacles(extra_centers=(), extra_radii=()):
    centers = np.vstack([GOOD_CENTER, *extra_centers]) if len(extra_centers) else GOOD_CENTER[None]
    return Obstacles(
        sphere_centers=centers,
        sphere_radii=[GOOD_RADIUS, *extra_radii],
        plane_points=[[0.0, 0.0, 0.0]],
        plane_normals=[[0.0, 0.0, 1.0]],
        plane_influence=[0.1],
    )


def _start(ctrl):
    """Reset and take one good tick; return its output."""
    ctrl.reset(_state(0.0))
    return ctrl.step(_state(DT), _good_obstacles())


def _check_torque(ctrl, out, prev):
    assert np.all(np.isfinite(out.tau_cmd))
    assert np.all(np.abs(out.tau_cmd) <= ctrl.robot.effort_limit + 1e-12)
    assert np.all(np.abs(out.tau_cmd - prev.tau_cmd) <= RATE_LIMIT * DT + RATE_EPS)


@settings_ctrl
@given(
    field=st.sampled_from(["q", "dq"]),
    joint=st.integers(0, 6),
    value=st.sampled_from(NONFINITE),
    ticks_after=st.integers(1, 30),
)
def test_nonfinite_state_holds_with_gravity_and_damping(ctrl, robot, field, joint, value, ticks_after):
    """NaN/±Inf in q or dq: FAULT and STATE_NONFINITE in the same cycle, then g(q_last_good) - D dq."""
    prev = _start(ctrl)
    q, dq = Q_START.copy(), np.zeros(7)
    (q if field == "q" else dq)[joint] = value
    out = ctrl.step(_state(2 * DT, q, dq), _good_obstacles())
    _check_torque(ctrl, out, prev)
    assert out.flags & SafetyFlag.FAULT and out.flags & SafetyFlag.STATE_NONFINITE
    # Good states afterwards do not clear the latch. The command slews at the rate limit from the last
    # command towards the hold torque g(q_last_good) - D dq: prev + clip(hold - prev, -1 Nm, +1 Nm) per tick.
    g_good = robot.update(Q_START, np.zeros(7)).g
    dq_good = np.full(7, 0.01)
    hold = g_good - ctrl.safety.params.hold_damping * dq_good
    step = RATE_LIMIT * DT
    assert ctrl.safety.max_step == step
    for k in range(ticks_after):
        prev, out = out, ctrl.step(_state((3 + k) * DT, dq=dq_good), _good_obstacles())
        _check_torque(ctrl, out, prev)
        assert out.flags & SafetyFlag.FAULT
        expected = prev.tau_cmd + np.clip(hold - prev.tau_cmd, -step, step)
        np.testing.assert_allclose(out.tau_cmd, expected, rtol=0, atol=1e-9)
    if ticks_after >= 10:  # the first tick's command is within 6 Nm of g: converged
        np.testing.assert_allclose(out.tau_cmd, hold, rtol=0, atol=1e-9)


@settings_ctrl
@given(value=st.sampled_from(NONFINITE))
def test_nonfinite_time_stamp_faults_in_one_cycle(ctrl, value):
    prev = _start(ctrl)
    out = ctrl.step(RobotState(value, Q_START.copy(), np.zeros(7)), _good_obstacles())
    _check_torque(ctrl, out, prev)
    assert out.flags & SafetyFlag.FAULT


def _with_bad_rows(field, n_bad, coord, value):
    """The good observation plus ``n_bad`` rows 0.1 m beside the good sphere with ``value`` in ``field``."""
    centers = np.tile(GOOD_CENTER + np.array([0.0, 0.1, 0.0]), (n_bad, 1))
    radii = np.full(n_bad, 0.05)
    vel = np.zeros((n_bad + 1, 3))
    if field == "center":
        if value in (-1e308, -1.0):
            value = np.nan  # a far (finite) centre is a valid obstacle, tested in test_huge_obstacle_values
        centers[:, coord] = value
    elif field == "radius":
        radii[:] = value
    elif field == "velocity":
        if value in (-1e308, -1.0):
            value = np.inf
        vel[1:, coord] = value
    good = _good_obstacles()
    return Obstacles(
        sphere_centers=np.vstack([GOOD_CENTER, centers]),
        sphere_radii=np.concatenate([[GOOD_RADIUS], radii]),
        sphere_velocities=vel,
        plane_points=good.plane_points,
        plane_normals=good.plane_normals,
        plane_influence=good.plane_influence,
    )


#: The strategies of a bad row (``field`` is each test's own).
BAD_ROWS = {
    "n_bad": st.integers(1, 4),
    "coord": st.integers(0, 2),
    "value": st.sampled_from([*NONFINITE, -1e308, -1.0]),
}


@settings_ctrl
@given(field=st.sampled_from(["center", "radius"]), **BAD_ROWS)
def test_bad_obstacle_rows_are_dropped_counted_and_ignored(ctrl, field, n_bad, coord, value):
    """Non-finite (or negative-radius) rows, the default path: the estimator skips and counts them (they open no
    track; flag OBSTACLES_DROPPED), the avoidance sees the estimate's one good row, and tau equals the clean run's to
    1e-12 Nm."""
    _start(ctrl)
    clean = ctrl.step(_state(2 * DT), _good_obstacles())
    _start(ctrl)
    out = ctrl.step(_state(2 * DT), _with_bad_rows(field, n_bad, coord, value))
    est = ctrl.estimator
    assert est is not None
    assert est.frame_bad_rows == n_bad and est.bad_rows == n_bad  # counted
    assert est.n_tracks == 1 and est.tracks_opened == 1  # dropped: only the good sphere is tracked
    assert out.avoidance is not None and out.avoidance.dropped == 0  # the kernel never saw them
    assert out.flags & SafetyFlag.OBSTACLES_DROPPED and not out.flags & SafetyFlag.FAULT
    assert out.obstacles_rejected == 0  # rows, not the whole observation
    np.testing.assert_allclose(out.tau_cmd, clean.tau_cmd, rtol=0, atol=1e-12)


@settings_ctrl
@given(**BAD_ROWS)
def test_a_non_finite_measured_velocity_never_reaches_the_torque(ctrl, n_bad, coord, value):
    """The default path: the estimator does not use measured velocities (it estimates its own, docs/algorithm.md
    §9.2), so a row whose velocity is NaN/inf but whose centre and radius are good is a good position measurement:
    it is tracked (dropping a body that is there would be the unsafe choice), and the bad velocity has no effect:
    tau equals the run with the same rows and zero velocities, to 1e-12 Nm."""
    bad = _with_bad_rows("velocity", n_bad, coord, value)
    zero = _with_bad_rows("none", n_bad, coord, value)
    _start(ctrl)
    ref = ctrl.step(_state(2 * DT), zero)
    _start(ctrl)
    out = ctrl.step(_state(2 * DT), bad)
    est = ctrl.estimator
    assert est is not None and est.n_tracks == 1 + n_bad and est.bad_rows == 0
    assert np.all(np.isfinite(est.estimate.obstacles.sphere_velocities))
    assert not out.flags & SafetyFlag.FAULT and out.obstacles_rejected == 0
    np.testing.assert_allclose(out.tau_cmd, ref.tau_cmd, rtol=0, atol=1e-12)


@settings_ctrl
@given(field=st.sampled_from(["center", "radius", "velocity"]), **BAD_ROWS)
def test_bad_obstacle_rows_are_dropped_by_the_kernel_without_the_estimator(ctrl_raw, field, n_bad, coord, value):
    """The path without the estimator (the avoidance kernel's own row check, docs/algorithm.md §6.8): non-finite or
    negative-radius rows, and rows with a non-finite velocity (the velocity-aware barrier reads it), are dropped
    and counted by the kernel, and tau equals the clean run's to 1e-12 Nm."""
    _start(ctrl_raw)
    clean = ctrl_raw.step(_state(2 * DT), _good_obstacles())
    _start(ctrl_raw)
    out = ctrl_raw.step(_state(2 * DT), _with_bad_rows(field, n_bad, coord, value))
    assert ctrl_raw.estimator is None
    assert out.avoidance is not None
    assert out.avoidance.dropped == n_bad
    assert out.flags & SafetyFlag.OBSTACLES_DROPPED and not out.flags & SafetyFlag.FAULT
    np.testing.assert_allclose(out.tau_cmd, clean.tau_cmd, rtol=0, atol=1e-12)


@pytest.mark.parametrize("value", [1e308, -1e308])
@pytest.mark.parametrize("where", ["center", "radius_big"])
def test_huge_obstacle_values_stay_finite(ctrl, robot, value, where):
    """A centre at ±1e308 m or a 1e308 m radius: the controller rejects the observation as a whole (beyond the
    1e3 m bound) and keeps the good one; the avoidance field itself stays finite on it: a far centre gives
    q̇_obs = 0, a radius that engulfs the arm gives contact."""
    prev = _start(ctrl)
    if where == "center":
        obs = _good_obstacles([[value, 0.0, 0.0]], [0.05])
    else:
        obs = _good_obstacles([GOOD_CENTER], [abs(value)])
    out = ctrl.step(_state(2 * DT), obs)
    _check_torque(ctrl, out, prev)
    assert out.flags & SafetyFlag.OBSTACLES_DROPPED and not out.faulted and out.obstacles_rejected == 1
    assert out.avoidance is not None and out.avoidance.d_min > 0.0  # the good sphere, not the engulfing one
    assert ctrl.avoidance is not None
    sig = ctrl.avoidance.evaluate(robot.update(Q_START, np.zeros(7)), obs)
    assert sig.dropped == 0
    assert np.all(np.isfinite(sig.dq_obs)) and np.isfinite(sig.m)
    if where == "radius_big":
        assert sig.contact and sig.d_min < -1e307
        assert np.all(np.abs(sig.dq_obs) <= 0.5 * ctrl.robot.velocity_limit + 1e-12)


@settings_ctrl
@given(field=st.sampled_from(["q", "dq"]), joint=st.integers(0, 6), sign=st.sampled_from([1.0, -1.0]))
def test_huge_finite_state_faults_within_one_cycle(ctrl, field, joint, sign):
    """|q| or |dq| = 1e308 passes the finite check; the torque overflows and the layer latches at once."""
    prev = _start(ctrl)
    q, dq = Q_START.copy(), np.zeros(7)
    (q if field == "q" else dq)[joint] = sign * 1e308
    out = ctrl.step(_state(2 * DT, q, dq), _good_obstacles())
    _check_torque(ctrl, out, prev)
    assert out.flags & SafetyFlag.FAULT


def test_hold_after_huge_q_uses_gravity_of_the_last_sane_pose(ctrl, robot):
    """An absurd finite q is rejected before the model update, so the hold uses the last sane pose's gravity."""
    _start(ctrl)
    q = Q_START.copy()
    q[3] = 1e308
    ctrl.step(_state(2 * DT, q), _good_obstacles())
    for k in range(3, 200):  # 197 ticks: the rate limiter has long converged
        out = ctrl.step(_state(k * DT), _good_obstacles())
    g_good = robot.update(Q_START, np.zeros(7)).g
    assert out.faulted
    np.testing.assert_allclose(out.tau_cmd, g_good, atol=1e-6)  # measured: 42.3 Nm off on A2 and A4


def _goal_ctrl(robot, reach_demo, coord, value):
    """A controller whose moving goal is the demonstrated one at reset and has ``goal[coord] = value`` after."""
    dmp = VirtualDMP.learn(reach_demo, DMPParams())
    good = dmp.goal_p.copy()
    bad = good.copy()
    bad[coord] = value
    goal = lambda t: (good, np.zeros(3)) if t < 1.5 * DT else (bad, np.zeros(3))  # noqa: E731
    return Controller(robot, dmp, avoidance=AvoidanceParams(), dt=DT, goals=[goal])


@pytest.mark.parametrize("value", [1e308, -1e308])
def test_huge_goal_latches_without_exception(robot, reach_demo, value):
    """A ±1e308 goal: no exception; the next tick's torque overflows and latches; tau stays finite."""
    ctrl = _goal_ctrl(robot, reach_demo, 0, value)
    prev = _start(ctrl)
    for k in range(2, 20):
        out = ctrl.step(_state(k * DT), _good_obstacles())
        _check_torque(ctrl, out, prev)
        prev = out
    assert out.faulted


@pytest.mark.parametrize("value", NONFINITE)
def test_nonfinite_goal_does_not_raise(robot, reach_demo, value):
    """A NaN/inf goal latches a fault (GOAL_NONFINITE) instead of raising out of the control step."""
    ctrl = _goal_ctrl(robot, reach_demo, 1, value)
    prev = _start(ctrl)
    out = ctrl.step(_state(2 * DT), _good_obstacles())
    _check_torque(ctrl, out, prev)
    assert out.faulted and out.flags & SafetyFlag.GOAL_NONFINITE
