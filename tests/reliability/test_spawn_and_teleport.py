"""Catalogue #3 (obstacle spawned inside the robot), #10/#18 (teleporting obstacle), docs/safety.md §3; 1 ms."""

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

from pliant.avoidance.params import AvoidanceParams
from pliant.body.flags import SafetyFlag
from pliant.control.controller import Controller
from pliant.control.state import RobotState
from pliant.dmp.params import DMPParams
from pliant.dmp.virtual import VirtualDMP
from pliant.perception.sensor import Perception, PerceptionModel
from pliant.robot.model import RobotModel

pytestmark = pytest.mark.slow
DT = 0.001
LINK4 = 2  # capsule C3 is carried by iiwa_link_4
LINK6 = 4  # capsule C5 is carried by iiwa_link_6


@pytest.fixture(scope="module")
def geo():
    """A second model for the test's own geometry (the controller's model is not touched)."""
    return RobotModel()


def _common_checks(ctrl, outs):
    taus = torque_series(outs)
    assert np.all(np.isfinite(taus))
    assert np.all(np.abs(taus) <= ctrl.robot.effort_limit + 1e-12)
    assert max_rate_step(taus) <= RATE_LIMIT * DT + RATE_EPS
    dq_obs = np.array([o.avoidance.dq_obs for o in outs])
    vmax = ctrl.avoidance.params.velocity_fraction * ctrl.robot.velocity_limit
    assert np.all(np.abs(dq_obs) <= vmax * (1 + 1e-12))  # the uniform saturation bound, per joint
    assert not any(o.faulted for o in outs)
    return taus, dq_obs


def _spawn_run(loop_factory, geo, duration, **kwargs):
    """A static r = 0.1 m sphere centred on the midpoint of link 4's capsule from t = 0: (ctrl, plant, outs,
    true clearance per tick [m], inflation the avoidance saw per tick [m] (0 without an estimator))."""
    center, _, _ = capsule_frame(geo, Q_START, LINK4)
    ctrl, plant = loop_factory(**kwargs)
    obs = sphere(center, 0.1)
    qs, grow, outs = [], [], []
    for _ in range(round(duration / DT)):
        state = plant.read()
        qs.append(plant.data.qpos[:7].copy())
        out = ctrl.step(state, obs)
        plant.send(out.tau_cmd)
        outs.append(out)
        if ctrl.estimator is not None:  # the rule of docs/algorithm.md §9.4 on the estimate's std this tick
            prm = ctrl.safety.params
            sigma = float(ctrl.estimator.estimate.sphere_sigma[0])
            grow.append(min(prm.inflation_sigmas * sigma, prm.inflation_bound))
    clearance = np.array([sphere_clearance(geo, q, center, 0.1).min() for q in qs])
    return ctrl, plant, outs, clearance, np.array(grow) if grow else np.zeros(len(outs))


@pytest.fixture(scope="module")
def spawned(loop_factory, geo):
    """The default path (the estimator, uncertainty inflation), 1.5 s."""
    return _spawn_run(loop_factory, geo, 1.5)


def test_spawned_inside_bounded_torque_rate_and_avoidance_velocity(spawned):
    ctrl, plant, outs, clearance, _ = spawned
    _, dq_obs = _common_checks(ctrl, outs)
    assert clearance[0] == pytest.approx(-0.225, abs=1e-9)  # centre on the axis: -(0.125 + 0.1) m
    # the signal saturates (the deepest possible penetration) and the metric stays at its floor-bounded value
    assert np.abs(dq_obs[0] / (0.5 * ctrl.robot.velocity_limit)).max() == pytest.approx(1.0, abs=1e-9)
    assert not plant.warnings()


def test_spawned_inside_clears_within_one_second(spawned):
    """Measured: the arm is pushed out and the true clearance is > 0 from t = 0.96 s (plant geometry)."""
    ctrl, _, outs, clearance, grow = spawned
    assert ctrl.estimator is not None
    t = np.array([o.t for o in outs])
    assert np.all(clearance[t > 1.0] > 0.0)
    # the controller's own d_min is the independent distance less the radius growth of the estimate's
    # uncertainty, min(2 sigma, 0.2 m) (docs/algorithm.md §9.4): 2 x 1 cm at the first frame, shrinking as the
    # static sphere is measured every tick
    bound = ctrl.safety.params.inflation_bound
    assert np.all((grow >= 0.0) & (grow <= bound + 1e-12))
    assert grow[0] == pytest.approx(2 * ctrl.estimator.params.measurement_std, abs=1e-12)
    d_min = np.array([o.avoidance.d_min for o in outs])
    np.testing.assert_allclose(d_min, clearance - grow, atol=1e-9)


def test_spawned_inside_distance_is_the_exact_geometry_without_the_estimator(loop_factory, geo):
    """The kernel's geometry seen through the controller, pinned to the path without the estimator (the
    observation itself, fresh every tick: no inflation): d_min is the independent numpy distance exactly."""
    ctrl, _, outs, clearance, _ = _spawn_run(loop_factory, geo, 0.3, estimator=None)
    assert ctrl.estimator is None
    np.testing.assert_allclose([o.avoidance.d_min for o in outs], clearance, atol=1e-9)


def _teleport_hook(geo, capsule, t_jump, t_back, radius, gap):
    """Sphere 2 m from the capsule's axis until t_jump, then ``gap`` from its surface, then the other side."""
    state = {"tick": -1}

    def hook(t, p):
        state["tick"] += 1  # the index of this tick's output in ``run``'s list
        q = p.data.qpos[:7].copy()
        if t < t_jump - 1e-9:
            c, n, _ = capsule_frame(geo, q, capsule)
            return sphere(c + 2.0 * n, radius)
        if "near" not in state:
            c, n, rc = capsule_frame(geo, q, capsule)
            state["near"], state["far"] = c + n * (rc + gap + radius), c - n * (rc + gap + radius)
            state["q_jump"], state["k_jump"] = q, state["tick"]
        if t >= t_back - 1e-9 and "k_back" not in state:
            state["k_back"] = state["tick"]
        return sphere(state["near"] if t < t_back - 1e-9 else state["far"], radius)

    return hook, state


@pytest.mark.parametrize("capsule", range(6), ids=[f"C{i + 1}" for i in range(6)])
def test_teleporting_obstacle_keeps_torque_and_rate_limits(loop_factory, geo, capsule):
    """A r = 5 cm sphere jumps from 2 m to 5 cm of capsule C_i at t = 1 s and to the other side at t = 2 s."""
    ctrl, plant = loop_factory()
    hook, state = _teleport_hook(geo, capsule, 1.0, 2.0, 0.05, 0.05)
    outs = run(ctrl, plant, 2.5, hook)
    _, dq_obs = _common_checks(ctrl, outs)
    assert sphere_clearance(geo, state["q_jump"], state["near"], 0.05)[capsule] == pytest.approx(0.05, abs=1e-9)
    assert not plant.warnings()
    # Before the jump the far sphere adds nothing: q̇_obs = 0 exactly. The jump (2 m in one frame) fails the
    # estimator's gate: the estimate stays where it was for reinit_frames - 1 frames and restarts at the new place
    # on the reinit_frames-th (docs/algorithm.md §9.2), so the signal is active from that tick (1 kHz frames:
    # 2 ms after the first frame at the new place; without the estimator it was the next tick).
    est = ctrl.estimator
    assert est is not None
    jump, late = state["k_jump"], est.params.reinit_frames - 1
    assert np.all(dq_obs[: jump + late] == 0.0)
    assert np.linalg.norm(dq_obs[jump + late]) > 0.0
    # both jumps (in, and to the other side at 2 s) were followed by a restart of the track, not averaged in
    assert est.reinitialised == 2 and est.outliers == 2 * est.params.reinit_frames


def test_teleport_next_to_link6_is_rate_limited_not_passed_through(loop_factory, geo):
    """Link 6 (C5): the unshaped torque jumps 27 Nm in one tick; the command moves 1 Nm per tick."""
    ctrl, plant = loop_factory()
    hook, _ = _teleport_hook(geo, LINK6, 1.0, 2.0, 0.05, 0.05)
    outs = run(ctrl, plant, 2.5, hook)
    taus, _ = _common_checks(ctrl, outs)
    raw = np.array([o.tau_gravity + o.tau_task + o.tau_null for o in outs])
    assert np.abs(np.diff(raw, axis=0)).max() > 10.0 * RATE_LIMIT * DT  # the jump is real ...
    assert max_rate_step(taus) <= RATE_LIMIT * DT + RATE_EPS  # ... and the layer shapes it
    assert sum(bool(o.flags & SafetyFlag.RATE_LIMITED) for o in outs) > 5


def _flange_speed_after_teleport(loop_factory, geo, capsule, **kwargs):
    ctrl, plant = loop_factory(**kwargs)
    hook, _ = _teleport_hook(geo, capsule, 1.0, 2.0, 0.05, 0.05)
    outs = run(ctrl, plant, 3.0, hook)
    p = np.array([o.p for o in outs])
    v_obs = np.array([np.linalg.norm(o.avoidance.v_obs[:3]) for o in outs])
    return np.linalg.norm(np.diff(p, axis=0), axis=1).max() / DT, v_obs.max()


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="catalogue #18 asks EE speed <= 0.5 m/s after a teleport; measured 0.71 m/s (C5, the jump to "
    "the other side; 0.52-0.85 m/s over C1-C6, with the estimator and without it alike): q̇_obs is bounded per "
    "joint (0.5 x limits) but nothing bounds ||J q̇_obs|| by default (see the max_task_speed test below)",
)
def test_teleport_keeps_flange_speed_below_half_a_metre_per_second(loop_factory, geo):
    speed, _ = _flange_speed_after_teleport(loop_factory, geo, LINK6)
    assert speed <= 0.5


def test_task_speed_bound_caps_v_obs_and_the_flange_speed(loop_factory, geo):
    """With max_task_speed = 0.4 m/s: ||v_obs,P|| <= 0.4 m/s and the C5 case of #18 passes (measured 0.46 m/s).
    Not for C1-C4: there the DMP's own return to its path after the detour reaches 0.61-0.65 m/s."""
    speed, v_obs = _flange_speed_after_teleport(loop_factory, geo, LINK6, avoidance=AvoidanceParams(max_task_speed=0.4))
    assert v_obs <= 0.4 + 1e-12
    assert speed <= 0.5


@pytest.mark.parametrize("rate", [1000.0, 30.0], ids=["1kHz", "30Hz"])
def test_a_teleported_obstacle_is_followed_within_reinit_frames_plus_one(robot, reach_demo, geo, rate):
    """A persistent jump (the body really is there, 2 m -> 5 cm from C5) fails the estimator's gate; the track
    restarts at the reinit_frames-th frame at the new place (docs/algorithm.md §9.2), so the avoidance sees the
    body within N = reinit_frames + 1 frames of the jump. Measured: 2 ms at 1 kHz, 66.7 ms at 30 Hz (2 frame
    periods; the age path sees it in the first frame). The robot is held at Q_START (no plant): the test is the
    estimator in the tick, not the motion."""
    ctrl = Controller(robot, VirtualDMP.learn(reach_demo, DMPParams()), avoidance=AvoidanceParams(), dt=DT)
    assert ctrl.estimator is not None  # the default: EstimatorParams() (reinit_frames = 3)
    est_prm = ctrl.estimator.params
    c, n, rc = capsule_frame(geo, Q_START, LINK6)
    far, near = c + 2.0 * n, c + n * (rc + 0.05 + 0.05)
    sensor = Perception(PerceptionModel(rate=rate))
    t_jump = 1.0  # a frame instant at both rates
    ctrl.reset(RobotState(0.0, Q_START.copy(), np.zeros(7)))
    seen_at = None
    for i in range(1, round(1.5 / DT)):
        t = i * DT
        truth = sphere(far if t < t_jump - 1e-9 else near, 0.05, timestamp=t)
        out = ctrl.step(RobotState(t, Q_START.copy(), np.zeros(7)), sensor.step(t, truth))
        assert out.avoidance is not None and not out.faulted
        d = out.avoidance.capsule_min_distance[LINK6]
        if t < t_jump - 1e-9:
            assert d > 1.0  # the far sphere
        elif seen_at is None and d < 0.5:
            seen_at = t
            # seen where it is: the true 5 cm gap less the restarted track's inflation, 2 x measurement_std
            assert d == pytest.approx(0.05 - 2 * est_prm.measurement_std, abs=1e-9)
    assert seen_at is not None
    frames = est_prm.reinit_frames + 1
    delay = seen_at - t_jump
    assert delay <= frames / rate  # the requirement: followed within N frames
    assert delay == pytest.approx((est_prm.reinit_frames - 1) / rate, abs=1.5 * DT)  # measured: 2 frame periods
    assert ctrl.estimator.reinitialised == 1
