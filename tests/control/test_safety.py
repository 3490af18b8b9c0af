"""The safety layer: finite outputs under bad input, saturation, rate limit, stale obstacles, the fault latch."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pliant.body.flags import SafetyFlag
from pliant.control.fake_driver import FaultInjectingDriver
from pliant.control.params import SafetyParams
from pliant.control.safety import SafetyLayer
from pliant.control.state import RobotState
from pliant.errors import ConfigError
from pliant.geometry.obstacles import Obstacles

LIMITS = np.array([320.0, 320, 176, 176, 110, 40, 40])
DT = 0.001

torques = arrays(np.float64, 7, elements=st.floats(-1e4, 1e4, allow_nan=False))


@given(torques, torques)
def test_torque_within_limits_and_rate(prev, tau):
    layer = SafetyLayer(SafetyParams(), LIMITS, DT)
    layer.limit(np.clip(prev, -LIMITS, LIMITS))
    before = layer.last_tau.copy()
    out = layer.limit(tau).tau
    assert np.all(np.abs(out) <= LIMITS + 1e-12)
    assert np.all(np.abs(out - before) <= 1000.0 * DT + 1e-12)
    inside = (np.abs(tau) <= LIMITS) & (np.abs(tau - before) <= 1000.0 * DT - 1e-9)
    np.testing.assert_array_equal(out[inside], tau[inside])  # values inside the limits are unchanged


@given(arrays(np.float64, 7, elements=st.sampled_from([np.nan, np.inf, -np.inf, 1.0])))
def test_non_finite_torque_never_passes(tau):
    layer = SafetyLayer(SafetyParams(), LIMITS, DT)
    shaped = layer.limit(tau)
    assert np.all(np.isfinite(shaped.tau))
    assert layer.fault == (not np.all(np.isfinite(tau)))
    assert bool(shaped.flags & SafetyFlag.TORQUE_NONFINITE) == layer.fault
    assert bool(shaped.flags & SafetyFlag.FAULT) == layer.fault


def _state(t, q=None, dq=None):
    return RobotState(t, np.zeros(7) if q is None else q, np.zeros(7) if dq is None else dq)


@pytest.mark.parametrize("field", ["q", "dq", "t"])
def test_non_finite_state_latches_until_reset(field):
    layer = SafetyLayer(SafetyParams(), LIMITS, DT)
    assert layer.check_state(_state(0.001)).state is not None
    bad = np.zeros(7)
    bad[2] = np.nan
    state = {"q": _state(0.002, q=bad), "dq": _state(0.002, dq=bad), "t": _state(np.nan)}[field]
    verdict = layer.check_state(state)
    assert verdict.state is None and verdict.measured is None
    assert layer.fault and verdict.flags & SafetyFlag.STATE_NONFINITE and verdict.flags & SafetyFlag.FAULT
    assert verdict.t == (0.001 if field == "t" else 0.002)  # a NaN time stamp reports the last accepted one
    for k in range(3, 50):  # good states afterwards do not clear the latch, but are sound for the hold
        verdict = layer.check_state(_state(k * DT))
        assert verdict.state is None and verdict.measured is not None
        assert verdict.flags & SafetyFlag.FAULT
    layer.reset()
    assert layer.check_state(_state(1.0)).state is not None and not layer.fault


def test_missed_cycles_latch_after_the_configured_count():
    layer = SafetyLayer(SafetyParams(max_missed_cycles=5), LIMITS, DT)
    assert layer.check_state(_state(0.001)).state is not None
    for _ in range(4):
        verdict = layer.check_state(None)
        assert verdict.state is None and verdict.flags == SafetyFlag.PACKET_LOST
    assert not layer.fault
    assert layer.check_state(_state(0.002)).state is not None  # a good packet resets the count
    for _ in range(4):
        verdict = layer.check_state(_state(0.002))  # repeated time stamp: no control, but sound for the hold
        assert verdict.state is None and verdict.measured is not None
        assert verdict.flags == SafetyFlag.TIMESTAMP_STALE
    assert not layer.fault
    verdict = layer.check_state(None)
    assert layer.fault and "missed cycles" in layer.fault_reason
    assert verdict.flags == SafetyFlag.PACKET_LOST | SafetyFlag.FAULT


def test_stale_obstacles_grow_and_pause():
    layer = SafetyLayer(SafetyParams(obstacle_inflation="age", obstacle_speed_bound=2.0, stale_timeout=0.5), LIMITS, DT)
    obs = Obstacles(sphere_centers=[[0.5, 0, 0.5]], sphere_radii=[0.1], timestamp=1.0)
    fresh, pause, flags = layer.filter_obstacles(obs, 1.0)
    assert fresh.sphere_radii[0] == 0.1 and not pause and flags == 0
    stale, pause, flags = layer.filter_obstacles(obs, 1.1)
    assert stale.sphere_radii[0] == pytest.approx(0.1 + 2.0 * 0.1) and not pause
    assert flags == SafetyFlag.OBSTACLES_STALE
    _, pause, flags = layer.filter_obstacles(obs, 1.6)
    assert pause and flags == SafetyFlag.OBSTACLES_STALE | SafetyFlag.DMP_PAUSED
    assert layer.filter_obstacles(Obstacles(sphere_centers=[[0, 0, 1]], sphere_radii=[0.1]), 9.0).pause is False


def test_a_time_stamp_from_the_future_ages_from_its_arrival():
    """A reused observation stamped later than it arrived must still age (else it would never go stale)."""
    layer = SafetyLayer(SafetyParams(obstacle_inflation="age", obstacle_speed_bound=2.0, stale_timeout=0.5), LIMITS, DT)
    obs = Obstacles(sphere_centers=[[0.5, 0, 0.5]], sphere_radii=[0.1], timestamp=1e6)
    view = layer.filter_obstacles(obs, 1.6, received=1.0)
    assert view.pause and view.obstacles.sphere_radii[0] == pytest.approx(0.1 + 2.0 * 0.6)


def _trusted_capsule(velocities_A: np.ndarray) -> Obstacles:
    """One capsule built without validation, with the given endpoint-A velocity rows."""
    e = np.zeros((0, 3))
    return Obstacles.trusted(
        e, np.zeros(0), e, e, e, np.zeros(0), np.array([[0, 0, 1.0]]), np.array([[0, 0, 1.2]]), np.array([0.1]),
        None, capsule_velocities_A=velocities_A,
    )  # fmt: skip


@pytest.mark.parametrize(
    ("obstacles", "why"),
    [
        ({"sphere_centers": [[0.5, 0, 0.5]]}, "not an Obstacles"),
        ([[0.5, 0, 0.5]], "not an Obstacles"),
        ("spheres", "not an Obstacles"),
        (3, "not an Obstacles"),
        (Obstacles(timestamp=float("nan")), "time stamp"),
        (Obstacles(timestamp=float("inf")), "time stamp"),
        (Obstacles(timestamp="1.0"), "time stamp"),  # type: ignore[arg-type]
        (Obstacles(timestamp=True), "time stamp"),
        (Obstacles(capsule_A=[[1e200, 0, 0]], capsule_B=[[0, 0, 0]], capsule_radii=[0.1]), "physical bound"),
        (Obstacles(sphere_centers=[[0, 0, 1.0]], sphere_radii=[1e4]), "physical bound"),
        (Obstacles(sphere_centers=[[0, 0, 1.0]], sphere_radii=[0.1], sphere_velocities=[[0, 2e3, 0]]), "bound"),
        # capsule endpoint and box centre speeds are bounded like sphere speeds (the same "physical bound")
        (
            Obstacles(
                capsule_A=[[0, 0, 1.0]],
                capsule_B=[[0, 0, 1.2]],
                capsule_radii=[0.1],
                capsule_velocities_B=[[0, 0, 5e3]],
            ),
            "bound",
        ),
        (Obstacles().with_boxes([[0.5, 0, 0.5]], [np.eye(3)], [[0.1] * 3], [[2e3, 0, 0]]), "bound"),
        (_trusted_capsule(velocities_A=np.zeros((2, 3))), "malformed"),  # rows that do not match the capsules
        (Obstacles.trusted(*([np.zeros(3)] * 9), None), "malformed"),  # type: ignore[arg-type]
        (Obstacles.trusted(*([np.zeros((2, 3))] * 9), None), "malformed"),  # type: ignore[arg-type]
    ],
)
def test_bad_observations_are_rejected_with_a_reason(obstacles, why):
    layer = SafetyLayer(SafetyParams(), LIMITS, DT)
    assert why in layer.check_obstacles(obstacles)


@pytest.mark.parametrize(
    "obstacles",
    [
        Obstacles(),
        Obstacles.workbench(),
        Obstacles(sphere_centers=[[0, 0, 999.0], [np.nan, 0, 0]], sphere_radii=[0.1, -1.0], timestamp=3),
        Obstacles(capsule_A=[[np.inf, 0, 0]], capsule_B=[[0, 0, 0]], capsule_radii=[0.1], timestamp=np.float64(2)),
    ],
)
def test_plausible_observations_are_accepted(obstacles):
    """Finite values within 1e3 m pass; NaN/inf rows are left to the avoidance kernel, which drops them."""
    assert SafetyLayer(SafetyParams(), LIMITS, DT).check_obstacles(obstacles) == ""


def test_hold_torque_is_gravity_plus_damping():
    layer = SafetyLayer(SafetyParams(hold_damping=5.0), LIMITS, DT)
    g = np.arange(7.0)
    np.testing.assert_allclose(layer.hold_torque(g, np.ones(7)), g - 5.0)
    np.testing.assert_allclose(layer.hold_torque(g, np.full(7, np.nan)), g)


def test_hold_repeats_the_last_command_until_faulted_and_is_rate_limited():
    layer = SafetyLayer(SafetyParams(hold_damping=5.0), LIMITS, DT)
    g = np.full(7, 10.0)
    first = layer.limit(np.full(7, 20.0)).tau.copy()
    np.testing.assert_array_equal(layer.hold(g, np.ones(7)).tau, first)  # a missed cycle: the last command again
    layer.latch("test")
    for _ in range(30):
        before = layer.last_tau.copy()
        shaped = layer.hold(g, np.ones(7))
        assert np.abs(shaped.tau - before).max() <= layer.max_step + 1e-12
    np.testing.assert_allclose(shaped.tau, g - 5.0)  # converged to g - D dq at 1 Nm per tick


class _Robot:
    def __init__(self):
        self.t = 0.0

    def read(self):
        self.t += DT
        return _state(self.t, q=np.full(7, 0.1))

    def send(self, tau):
        pass


def test_fake_driver_injects_each_fault():
    drv = FaultInjectingDriver(_Robot(), {1: "lost", 2: "repeat", 3: "nan_q", 4: "nan_dq", 5: "inf_q", 6: "nan_t"})
    s0 = drv.read()
    assert drv.read() is None
    assert drv.read() is s0
    assert np.isnan(drv.read().q[0])
    assert np.isnan(drv.read().dq[2])
    assert np.isinf(drv.read().q[-1])
    assert np.isnan(drv.read().t)
    with pytest.raises(ConfigError, match="faults"):
        FaultInjectingDriver(_Robot(), {0: "cosmic ray"})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"torque_limit_fraction": 0.0}, "torque_limit_fraction"),
        ({"torque_rate_limit": -1}, "torque_rate_limit"),
        ({"stale_timeout": 0}, "stale_timeout"),
        ({"max_missed_cycles": 0}, "max_missed_cycles"),
        ({"hold_damping": np.nan}, "hold_damping"),
        ({"obstacle_bound": np.inf}, "obstacle_bound"),
        ({"obstacle_bound": 0.0}, "obstacle_bound"),
    ],
)
def test_bad_safety_params_raise(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        SafetyParams(**kwargs)
