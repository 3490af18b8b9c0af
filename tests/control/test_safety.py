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
    out = layer.limit(tau)
    assert np.all(np.abs(out) <= LIMITS + 1e-12)
    assert np.all(np.abs(out - before) <= 1000.0 * DT + 1e-12)
    inside = (np.abs(tau) <= LIMITS) & (np.abs(tau - before) <= 1000.0 * DT - 1e-9)
    np.testing.assert_array_equal(out[inside], tau[inside])  # values inside the limits are unchanged


@given(arrays(np.float64, 7, elements=st.sampled_from([np.nan, np.inf, -np.inf, 1.0])))
def test_non_finite_torque_never_passes(tau):
    layer = SafetyLayer(SafetyParams(), LIMITS, DT)
    out = layer.limit(tau)
    assert np.all(np.isfinite(out))
    assert layer.fault == (not np.all(np.isfinite(tau)))


def _state(t, q=None, dq=None):
    return RobotState(t, np.zeros(7) if q is None else q, np.zeros(7) if dq is None else dq)


@pytest.mark.parametrize("field", ["q", "dq", "t"])
def test_non_finite_state_latches_until_reset(field):
    layer = SafetyLayer(SafetyParams(), LIMITS, DT)
    assert layer.check_state(_state(0.001))
    bad = np.zeros(7)
    bad[2] = np.nan
    state = {"q": _state(0.002, q=bad), "dq": _state(0.002, dq=bad), "t": _state(np.nan)}[field]
    assert not layer.check_state(state)
    assert layer.fault and layer.flags & SafetyFlag.STATE_NONFINITE
    for k in range(3, 50):  # good states afterwards do not clear the latch
        assert not layer.check_state(_state(k * DT))
        assert layer.flags & SafetyFlag.FAULT
    layer.reset()
    assert layer.check_state(_state(1.0)) and not layer.fault


def test_missed_cycles_latch_after_the_configured_count():
    layer = SafetyLayer(SafetyParams(max_missed_cycles=5), LIMITS, DT)
    assert layer.check_state(_state(0.001))
    for _ in range(4):
        assert not layer.check_state(None)
    assert not layer.fault
    assert layer.check_state(_state(0.002))  # a good packet resets the count
    for _ in range(4):
        layer.check_state(_state(0.002))  # repeated time stamp
    assert not layer.fault
    layer.check_state(None)
    assert layer.fault and "missed cycles" in layer.fault_reason


def test_stale_obstacles_grow_and_pause():
    layer = SafetyLayer(SafetyParams(obstacle_speed_bound=2.0, stale_timeout=0.5), LIMITS, DT)
    obs = Obstacles(sphere_centers=[[0.5, 0, 0.5]], sphere_radii=[0.1], timestamp=1.0)
    fresh, pause = layer.filter_obstacles(obs, 1.0)
    assert fresh.sphere_radii[0] == 0.1 and not pause
    stale, pause = layer.filter_obstacles(obs, 1.1)
    assert stale.sphere_radii[0] == pytest.approx(0.1 + 2.0 * 0.1) and not pause
    _, pause = layer.filter_obstacles(obs, 1.6)
    assert pause and layer.flags & SafetyFlag.DMP_PAUSED
    assert layer.filter_obstacles(Obstacles(sphere_centers=[[0, 0, 1]], sphere_radii=[0.1]), 9.0)[1] is False


def test_hold_torque_is_gravity_plus_damping():
    layer = SafetyLayer(SafetyParams(hold_damping=5.0), LIMITS, DT)
    g = np.arange(7.0)
    np.testing.assert_allclose(layer.hold_torque(g, np.ones(7)), g - 5.0)
    np.testing.assert_allclose(layer.hold_torque(g, np.full(7, np.nan)), g)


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
    ],
)
def test_bad_safety_params_raise(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        SafetyParams(**kwargs)
