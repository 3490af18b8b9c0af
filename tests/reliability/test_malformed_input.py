"""Malformed (not merely non-finite) input to the control step: odd types and shapes, failing goal callables,
missing obstacle messages, and callers that edit the outputs (catalogue #1, docs/safety.md §3)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from reliability_fixtures import Q_START, point_segment_distance, sphere

from pliant.avoidance.params import AvoidanceParams
from pliant.body.flags import SafetyFlag
from pliant.control.controller import Controller
from pliant.control.params import ControllerParams, SafetyParams
from pliant.control.safety import SafetyLayer
from pliant.control.state import RobotState
from pliant.dmp.params import DMPParams
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.errors import ConfigError
from pliant.geometry.obstacles import Obstacles
from pliant.geometry.segment import point_segment_t, segment_segment_st

DT = 0.001
#: A sphere near the forearm (0.1 m from C5/C6), time-stamped so that the stale policy can act on it.
CENTER = np.array([0.5, 0.2, 0.45])


def _controller(robot, demo, goals=None, params=None):
    dmp = VirtualDMP.learn(demo, DMPParams())
    return Controller(robot, dmp, params=params, avoidance=AvoidanceParams(), dt=DT, goals=goals)


def _state(t, q=None, dq=None):
    return RobotState(t, Q_START.copy() if q is None else q, np.zeros(7) if dq is None else dq)


@pytest.fixture
def ctrl(robot, reach_demo):
    c = _controller(robot, reach_demo)
    c.reset(_state(0.0))
    return c


def test_list_valued_state_is_converted_not_crashed(ctrl):
    """A driver that reports Python lists and an int time stamp gets the same torque as with float arrays."""
    out_list = ctrl.step(RobotState(1, list(Q_START), [0.0] * 7))
    ctrl.reset(_state(0.0))
    out_array = ctrl.step(_state(1.0))
    assert not out_list.faulted
    np.testing.assert_allclose(out_list.tau_cmd, out_array.tau_cmd, atol=1e-12)


@pytest.mark.parametrize("q", [[0.0] * 6, [[0.0]] * 7, "q", None, [0.0, "a", 0, 0, 0, 0, 0]])
def test_unreadable_state_latches_with_a_finite_hold(ctrl, q):
    out = ctrl.step(RobotState(0.001, q, np.zeros(7)))  # type: ignore[arg-type]
    assert out.faulted and out.flags & SafetyFlag.STATE_NONFINITE
    assert np.all(np.isfinite(out.tau_cmd))
    assert "malformed" in ctrl.safety.fault_reason


@pytest.mark.parametrize(
    "dq", [np.zeros(6), np.zeros((7, 1)), None, np.full(7, np.nan), np.array(["x"] * 7), np.array([None] * 7)]
)
def test_hold_torque_ignores_a_malformed_velocity(dq):
    """A dq of the wrong shape or type cannot break the hold, and an old velocity is not used instead (it would
    push with a constant bias): gravity compensation alone."""
    layer = SafetyLayer(SafetyParams(), np.full(7, 100.0), DT)
    g = np.arange(7.0)
    np.testing.assert_allclose(layer.hold_torque(g, dq), g)
    layer.check_state(RobotState(0.001, np.zeros(7), np.ones(7)))
    np.testing.assert_allclose(layer.hold_torque(g, dq), g)
    np.testing.assert_allclose(layer.hold_torque(g, np.ones(7)), g - layer.params.hold_damping)


@pytest.mark.parametrize(
    "state",
    [
        (0.001, Q_START, np.zeros(7)),  # a tuple, not a state
        RobotState(0.001, [10**400] * 7, np.zeros(7)),  # type: ignore[arg-type]  # overflows float64
        RobotState(10**400, Q_START.copy(), np.zeros(7)),  # type: ignore[arg-type]
        RobotState(0.001, Q_START.copy(), np.array(["x"] * 7)),  # type: ignore[arg-type]
    ],
    ids=["tuple", "huge-int-q", "huge-int-t", "string-dq"],
)
def test_unreadable_states_of_any_type_latch(ctrl, state):
    ctrl.step(_state(0.0005))
    out = ctrl.step(state)  # type: ignore[arg-type]
    assert out.faulted and out.flags & SafetyFlag.STATE_NONFINITE
    assert np.all(np.isfinite(out.tau_cmd))
    assert ctrl.step(_state(0.002)).faulted


def test_a_duck_typed_driver_state_is_accepted(ctrl):
    """Any object with t, q, dq readable as numbers works (a driver's own state class)."""
    out = ctrl.step(SimpleNamespace(t=0.001, q=list(Q_START), dq=[0.0] * 7))  # type: ignore[arg-type]
    assert not out.faulted


def _goes_bad(bad_goal, bad_velocity=(0.0, 0.0, 0.0), good=(0.5, 0.1, 0.4)):
    """A moving goal that is sound at reset (t <= 0) and returns ``bad_goal, bad_velocity`` afterwards."""

    def goal(t):
        if t <= 0.0:
            return np.array(good), np.zeros(3)
        return bad_goal, bad_velocity

    return goal


@pytest.mark.parametrize(
    "goal", [["a", "b", "c"], [1j, 0, 0], [[0.5], [0.1], [0.4]], None, "abc", [1e300, 0.0, 0.0], [1e4, 0.0, 0.0]]
)
def test_a_malformed_goal_latches(robot, reach_demo, goal):
    c = _controller(robot, reach_demo, goals=[_goes_bad(goal)])
    c.reset(_state(0.0))
    out = c.step(_state(0.001))
    assert out.faulted and out.flags & SafetyFlag.GOAL_NONFINITE
    assert np.all(np.isfinite(out.tau_cmd))


def test_a_malformed_fixed_goal_is_a_config_error(robot, reach_demo):
    with pytest.raises(ConfigError, match="goals\\[0\\]"):
        _controller(robot, reach_demo, goals=[[0.5, 0.1]])


def test_the_moving_goal_enters_through_the_goals_door(robot, reach_demo):
    """A goal callable is evaluated inside every tick at the state's time, and the output reports it."""
    calls = []

    def goal(t):
        calls.append(t)
        return np.array([0.5, 0.1 + 0.01 * t, 0.4]), np.array([0.0, 0.01, 0.0])

    c = _controller(robot, reach_demo, goals=[goal])
    c.reset(_state(0.0))
    out = c.step(_state(0.002))
    assert calls == [0.0, 0.002]
    np.testing.assert_allclose(out.goal, [0.5, 0.10002, 0.4])
    assert not out.faulted


def test_hold_compensates_gravity_at_the_current_configuration(ctrl, robot):
    """Faulted but with sound measurements: g(q) of the configuration the robot is in now, not of the fault."""
    ctrl.step(_state(0.001))
    ctrl.step(_state(0.002, q=np.full(7, np.nan)))
    q_now = Q_START + np.array([0.0, 0.3, 0.0, 0.2, 0.0, 0.0, 0.0])
    for k in range(3, 300):  # long enough for the rate limiter to converge
        out = ctrl.step(_state(k * DT, q=q_now))
    assert out.faulted
    np.testing.assert_allclose(out.tau_cmd, robot.update(q_now, np.zeros(7)).g, atol=1e-6)
    np.testing.assert_allclose(out.tau_gravity, out.tau_cmd, atol=1e-6)


def test_reused_obstacles_without_a_time_stamp_age_from_their_arrival(ctrl):
    """An observation without its own time stamp is aged from the tick it arrived in once it is reused."""
    first = ctrl.step(_state(0.001), sphere(CENTER, 0.05))
    out = None
    for k in range(2, 700):
        out = ctrl.step(_state(k * DT), None)
        assert out.avoidance is not None and out.avoidance.d_min < first.avoidance.d_min
    assert out is not None and out.flags & SafetyFlag.OBSTACLES_STALE and out.flags & SafetyFlag.DMP_PAUSED


def test_a_missing_obstacle_message_reuses_the_last_one_as_stale(ctrl):
    """obstacles=None is "no new message": the last observation stays in force, grows, and pauses the DMP."""
    obs = sphere(CENTER, 0.05, timestamp=0.001)
    first = ctrl.step(_state(0.001), obs)
    assert first.avoidance is not None and first.avoidance.m < np.inf
    out = None
    for k in range(2, 700):
        out = ctrl.step(_state(k * DT), None)
        assert out.avoidance is not None
        # The sphere is still seen, its radius grown by 2 sigma, sigma the estimate's position std, which grows
        # with the time since the frame (docs/algorithm.md §9.4): it appears closer than at first.
        assert out.avoidance.d_min < first.avoidance.d_min
    assert out is not None and out.flags & SafetyFlag.OBSTACLES_STALE and out.flags & SafetyFlag.DMP_PAUSED
    x_paused = ctrl.dmp.reference.x
    ctrl.step(_state(0.700), None)
    assert ctrl.dmp.reference.x == x_paused  # past the 0.5 s timeout the phase does not advance


def _raise(t):
    raise RuntimeError("conveyor encoder offline")


@pytest.mark.parametrize(
    "goal", [_raise, lambda t: ([0.5, 0.1], [0, 0, 0]), lambda t: ([0.5, 0.1, 0.4], [[0.0], [1.0]]), lambda t: 3]
)
def test_a_failing_goal_callable_latches_instead_of_raising(robot, reach_demo, goal):
    """A moving-goal callable that raises or returns the wrong shapes: a latched fault, never an exception."""
    good = (np.array([0.5, 0.1, 0.4]), np.zeros(3))
    c = _controller(robot, reach_demo, goals=[lambda t: good if t <= 0.0 else goal(t)])
    c.reset(_state(0.0))  # the callable goes bad after a good start
    out = c.step(_state(0.001))
    assert out.faulted and out.flags & SafetyFlag.GOAL_NONFINITE
    assert np.all(np.isfinite(out.tau_cmd))
    assert c.step(_state(0.002)).faulted


def test_a_singular_ideal_mode_solve_latches(robot, reach_demo, monkeypatch):
    c = _controller(robot, reach_demo, params=ControllerParams(mode="ideal"))
    c.reset(_state(0.0))
    good = c.step(_state(0.001))

    def singular(*args, **kwargs):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(c.impedance, "torque", singular)
    out = c.step(_state(0.002))
    assert out.faulted and "impedance solve failed" in c.safety.fault_reason
    assert np.all(np.abs(out.tau_cmd - good.tau_cmd) <= c.safety.max_step + 1e-9)  # the rate limit still applies


def test_a_failing_goal_of_the_next_movement_latches(robot):
    """The second movement's goal callable raises when the task advances to it: a fault, not an exception."""
    kin = robot.update(Q_START, np.zeros(7))
    # A 0.1 s, 1 mm movement; the robot state is held fixed, so no e_p coupling (it would chase the lag).
    short = min_jerk_demo(kin.p, kin.p + np.array([0.001, 0.0, 0.0]), q0=kin.Q, q_goal=kin.Q, duration=0.1)
    dmps = [VirtualDMP.learn(short, DMPParams(c_e=0.0)) for _ in range(2)]
    c = Controller(robot, dmps, avoidance=AvoidanceParams(), dt=DT, goals=[None, _raise])
    c.reset(_state(0.0))
    outs = [c.step(_state(k * DT)) for k in range(1, 600)]
    assert outs[-1].faulted and any(o.flags & SafetyFlag.GOAL_NONFINITE for o in outs)
    assert "starting movement 1" in c.safety.fault_reason
    assert c.index == 0  # the task did not switch to a movement that could not start
    assert all(np.all(np.isfinite(o.tau_cmd)) for o in outs)


def test_a_failing_goal_at_reset_names_the_goal(robot, reach_demo):
    c = _controller(robot, reach_demo, goals=[_raise])
    with pytest.raises(ConfigError, match="goals\\[0\\]"):
        c.reset(_state(0.0))


def test_outputs_are_read_only_so_callers_cannot_corrupt_the_next_tick(ctrl):
    """Arrays the controller keeps (the last command, gravity, shared zeros and NaNs) are handed out read-only."""
    out = ctrl.step(_state(0.001))
    for name in ("tau_cmd", "tau_gravity"):
        with pytest.raises(ValueError):
            getattr(out, name)[0] = 1e6
    held = ctrl.step(_state(0.002, q=np.full(7, np.nan)))
    for name in ("tau_cmd", "tau_gravity", "tau_task", "tau_null", "e_p", "Q"):
        with pytest.raises(ValueError):
            getattr(held, name)[0] = 1.0


# -- item 8: malformed obstacle observations (docs/algorithm.md §7.3) ---------------------------------------
#: A capsule whose axis is the line y = 0.2, z = 0.45 (it passes 3 cm from the arm) with endpoints at +-1e200 m.
#: Its squared length overflows: before the fix it gave NaN in dm/dq and latched a "non-finite torque" fault.
HUGE_CAPSULE = Obstacles(capsule_A=[[-1e200, 0.2, 0.45]], capsule_B=[[1e200, 0.2, 0.45]], capsule_radii=[0.05])


@pytest.mark.parametrize(
    "bad",
    [
        {"sphere_centers": [[0.5, 0.2, 0.45]], "sphere_radii": [0.05]},
        [[0.5, 0.2, 0.45]],
        "sphere",
        3,
        Obstacles(sphere_centers=[[0.5, 0.2, 0.45]], sphere_radii=[0.05], timestamp=float("nan")),
        Obstacles(sphere_centers=[[0.5, 0.2, 0.45]], sphere_radii=[0.05], timestamp=float("-inf")),
        Obstacles(sphere_centers=[[0.5, 0.2, 0.45]], sphere_radii=[0.05], timestamp="0.001"),  # type: ignore[arg-type]
        Obstacles(sphere_centers=[[0.5, 0.2, 0.45]], sphere_radii=[0.05], timestamp=1j),  # type: ignore[arg-type]
        HUGE_CAPSULE,
        Obstacles(capsule_A=[[1e200, 0, 0]], capsule_B=[[1e200, 1e200, 0]], capsule_radii=[0.05]),
        Obstacles(sphere_centers=[[1e308, 0.2, 0.45]], sphere_radii=[0.05]),
        Obstacles.trusted(*([np.zeros(3)] * 9), None),  # type: ignore[arg-type]
        Obstacles(sphere_centers=[[0.5, 0.2, 0.45]], sphere_radii=[0.05], timestamp=10**400),
        Obstacles(sphere_centers=[[0.5, 0.2, 0.45]], sphere_radii=[0.05], timestamp=-(10**309)),
        Obstacles(sphere_centers=np.tile([5.0, 5.0, 5.0], (2001, 1)), sphere_radii=np.full(2001, 0.05)),
    ],
    ids=[
        "dict", "list", "str", "int", "nan-stamp", "inf-stamp", "str-stamp", "complex-stamp", "huge-capsule",
        "huge-capsule-far", "huge-sphere", "trusted-garbage", "int-stamp-beyond-float", "negative-huge-int-stamp",
        "too-many-rows",
    ],
)  # fmt: skip
def test_a_bad_observation_is_rejected_not_stored_and_never_faults(ctrl, bad):
    """Rejected as a whole: counted, flagged OBSTACLES_DROPPED, the previous observation stays in force, no fault,
    and a later ``step(state, None)`` neither raises nor sees the bad observation."""
    good = sphere(CENTER, 0.05, timestamp=0.001)
    first = ctrl.step(_state(0.001), good)
    assert first.obstacles_rejected == 0 and not first.flags & SafetyFlag.OBSTACLES_DROPPED
    out = ctrl.step(_state(0.002), bad)  # type: ignore[arg-type]
    assert out.flags & SafetyFlag.OBSTACLES_DROPPED
    assert not out.faulted and not out.flags & SafetyFlag.TORQUE_NONFINITE
    assert out.obstacles_rejected == 1 and ctrl.obstacles_rejected == 1
    assert np.all(np.isfinite(out.tau_cmd))
    assert out.avoidance is not None and out.avoidance.closest[1] == "sphere"  # the good sphere, 1 ms older
    # Not stored: the estimator (the default path) holds the one good track, at the good sphere's centre, and the
    # bad observation opened nothing (the 2001-row one would open 2001 tracks, the 1e308 one a track at 1e308 m).
    est = ctrl.estimator
    assert est is not None and est.n_tracks == 1 and est.tracks_opened == 1
    np.testing.assert_array_equal(est.estimate.obstacles.sphere_centers[0], CENTER)
    # Seen 1 ms older: the radius grows by 2 sigma (docs/algorithm.md §9.4); the new track's position variance
    # after tau seconds without a frame is r^2 + tau^2 sigma_v0^2 + q tau^3 / 3 (its velocity starts at 0).
    k = ctrl.safety.params.inflation_sigmas
    growth = k * (_track_sigma(est.params, 0.001) - _track_sigma(est.params, 0.0))  # 0.1 mm
    assert out.avoidance.d_min == pytest.approx(first.avoidance.d_min - growth, abs=1e-9)
    later = ctrl.step(_state(0.003), None)
    assert not later.faulted and later.obstacles_rejected == 1
    assert later.avoidance is not None and later.avoidance.closest[1] == "sphere"
    assert np.all(np.isfinite(later.tau_cmd))
    assert est.n_tracks == 1


def _track_sigma(prm, tau):
    """Predicted position std [m] of a track opened by one frame, ``tau`` [s] after it (docs/algorithm.md §9.3)."""
    return float(
        np.sqrt(prm.measurement_std**2 + tau**2 * prm.initial_velocity_std**2 + prm.process_noise * tau**3 / 3)
    )


def test_a_bad_observation_is_rejected_on_the_age_path_too(robot, reach_demo):
    """The "age" switch (no estimator): the good sphere stays in force and is seen 1 ms older, grown by
    obstacle_speed_bound x 1 ms = 2 mm (docs/algorithm.md §7.3)."""
    c = Controller(
        robot, VirtualDMP.learn(reach_demo, DMPParams()), avoidance=AvoidanceParams(), dt=DT,
        safety=SafetyParams(obstacle_inflation="age"),
    )  # fmt: skip
    assert c.estimator is None
    c.reset(_state(0.0))
    first = c.step(_state(0.001), sphere(CENTER, 0.05, timestamp=0.001))
    out = c.step(_state(0.002), HUGE_CAPSULE)
    assert out.flags & SafetyFlag.OBSTACLES_DROPPED and out.obstacles_rejected == 1 and not out.faulted
    assert out.avoidance is not None and out.avoidance.closest[1] == "sphere"
    bound = c.safety.params.obstacle_speed_bound
    assert out.avoidance.d_min == pytest.approx(first.avoidance.d_min - bound * 0.001, abs=1e-9)


def test_a_bad_observation_before_any_good_one_leaves_the_cell_empty(ctrl):
    out = ctrl.step(_state(0.001), HUGE_CAPSULE)
    assert out.flags & SafetyFlag.OBSTACLES_DROPPED and not out.faulted
    assert out.avoidance is not None and out.avoidance.closest == (-1, "none", -1)
    assert not ctrl.step(_state(0.002), None).faulted


def test_huge_endpoints_give_finite_exact_parameters_in_the_geometry(robot, ctrl):
    """The root fix (geometry/segment.py, scale-safe): past the controller's bound the closest-point parameters
    are still exact and the avoidance signal finite (no NaN from an overflowing squared length). A witness point
    on a 1e200 m segment carries ~1e-16 x 1e200 m of round-off, which is why observations beyond 1e3 m are also
    rejected at the controller's door."""
    assert segment_segment_st(0, 0, 0, 1, 0, 0, 0.5, -1e200, 1, 0.5, 1e200, 1) == (0.5, 0.5)
    assert segment_segment_st(0.5, -1e200, 1, 0.5, 1e200, 1, 0, 0, 0, 1, 0, 0) == (0.5, 0.5)
    assert segment_segment_st(-1e200, 0, 0, 1e200, 0, 0, 0, -1e300, 1, 0, 1e300, 1) == (0.5, 0.5)
    assert point_segment_t(-1e200, 0, 0, 1e200, 0, 0, 0.0, 1.0, 0.0) == 0.5
    assert point_segment_t(0, 0, 0, 1, 0, 0, 1.7e308, 0, 0) == 1.0
    for big in (1e60, 1e100, 1e160, 1e200, 1e300, 8e307):
        s, t = segment_segment_st(0, 0, 0, 1, 0, 0, 0.25, -big, 1, 0.25, big, 1)
        assert s == pytest.approx(0.25, abs=1e-12) and t == pytest.approx(0.5, abs=1e-12)
    assert ctrl.avoidance is not None
    kin = robot.update(Q_START, np.zeros(7))
    for big in (1e100, 1e160, 1e200, 1e300):
        line = Obstacles(capsule_A=[[-big, 0.2, 0.45]], capsule_B=[[big, 0.2, 0.45]], capsule_radii=[0.05])
        sig = ctrl.avoidance.evaluate(kin, line)
        assert np.all(np.isfinite(sig.dm_dq)) and np.all(np.isfinite(sig.dq_obs)) and np.isfinite(sig.d_min)
    far = Obstacles(sphere_centers=[[1e200, 0.0, 0.0]], sphere_radii=[0.05])
    assert ctrl.avoidance.evaluate(kin, far).d_min > 1e150
    with np.errstate(over="ignore"):  # the reference squares 1e200
        assert point_segment_distance(np.array([1e200, 0.0, 0.0]), kin.capsules.A, kin.capsules.B).min() > 1e150


@pytest.mark.parametrize("layout", ["read-only", "strided"])
def test_read_only_or_strided_state_arrays_take_the_converted_path(ctrl, layout):
    """A state backed by a read-only buffer (``np.frombuffer`` of a UDP packet) or a strided view gets the same
    torque as a plain array, through a converted copy: the compiled kernels see only the one layout they were
    built for (another layout is a new numba signature, compiled mid-run: seconds with a cold cache)."""
    if layout == "read-only":
        q = np.frombuffer(Q_START.astype(np.float64).tobytes(), dtype=np.float64)
        assert not q.flags.writeable
    else:
        q = np.repeat(Q_START, 2)[::2]
        assert not q.flags.c_contiguous
    verdict = ctrl.safety.check_state(RobotState(0.001, q, np.zeros(7)))
    assert verdict.state is not None and verdict.state.q.flags.writeable and verdict.state.q.flags.c_contiguous
    ctrl.reset(_state(0.0))
    odd = ctrl.step(RobotState(0.001, q, np.zeros(7)))
    ctrl.reset(_state(0.0))
    plain = ctrl.step(_state(0.001))
    assert not odd.faulted
    np.testing.assert_allclose(odd.tau_cmd, plain.tau_cmd, atol=1e-12)
