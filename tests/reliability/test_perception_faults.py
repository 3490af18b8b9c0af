"""Catalogue #15 (docs/safety.md §3; perception delay) and #17 (dropouts and blackouts).

#15 runs the paper's scenario 1 (three spheres at <= 0.24 m/s) through ``run_config`` with
``perception.latency`` overridden; the true clearance is MuJoCo's capsule geometry against the true spheres.
#17 uses s1 for random frame drops, and the reaching task with a :class:`Perception` for blackouts (the
config has no blackout key), checking the safety layer's inflation r + v_bound * age against an
independent distance.
"""

from __future__ import annotations

import numpy as np
import pytest
from reliability_fixtures import RATE_EPS, RATE_LIMIT, max_rate_step, run, sphere_clearance

from pliant.body.flags import SafetyFlag
from pliant.geometry.obstacles import Obstacles
from pliant.perception.sensor import Perception, PerceptionModel
from pliant.robot.model import RobotModel
from pliant.scenarios.config import apply_overrides, config_path, load_yaml, validate
from pliant.scenarios.runner import run_config

pytestmark = pytest.mark.slow
DT = 0.001
#: s1's spheres leave at 7 s; every close approach happens before 2.5 s.
S1_DURATION = 7.5
#: Fastest s1 sphere: 2 pi f a = 2 pi 0.0757576 0.5 m/s.
S1_SPEED = 2 * np.pi * 0.0757576 * 0.5
VELOCITY_LIMIT = RobotModel().velocity_limit


def _s1(*overrides):
    data = apply_overrides(load_yaml(config_path("s1_three_spheres")), [f"duration={S1_DURATION}", *overrides])
    log, _ = run_config(validate(data))
    return log


def _flags(log):
    return log["flags"].astype(np.int64)


def _assert_stable(log):
    assert np.all(np.isfinite(log["tau_cmd"])) and np.all(np.isfinite(log["q"]))
    assert max_rate_step(log["tau_cmd"]) <= RATE_LIMIT * DT + RATE_EPS
    assert not log.meta["warnings"]
    assert not np.any(_flags(log) & SafetyFlag.FAULT)
    # no run-away: every joint below 90 % of its velocity limit (catalogue #11; measured <= 0.7 rad/s)
    assert np.all(np.abs(log["dq"]) <= 0.9 * VELOCITY_LIMIT)


@pytest.fixture(scope="module")
def s1_delay():
    """Minimum true clearance [m] per latency, with the default inflation and with none (v_bound = 0)."""
    out = {}
    for inflate in (True, False):
        extra = [] if inflate else ["safety.obstacle_speed_bound=0.0"]
        for latency in (0.0, 0.033, 0.1):
            log = _s1(f"perception.latency={latency}", *extra)
            _assert_stable(log)
            out[inflate, latency] = (float(np.nanmin(log["true_clearance"])), log)
    return out


@pytest.mark.parametrize("latency", [0.0, 0.033, 0.1])
def test_delay_is_stable_and_contact_free(s1_delay, latency, record_property):
    for inflate in (True, False):
        clearance, log = s1_delay[inflate, latency]
        record_property(f"min_true_clearance_inflate={inflate}_L={latency}", clearance)
        assert clearance > 0.0  # measured: 0.140 / 0.138 / 0.132 m without inflation, >= 0.140 with it
        stale = np.mean(_flags(log) & SafetyFlag.OBSTACLES_STALE > 0)
        assert stale == (0.0 if latency == 0.0 else pytest.approx(1.0, abs=1e-3))  # every frame is L old
        assert not np.any(_flags(log) & SafetyFlag.DMP_PAUSED)


def test_delay_clearance_loss_is_bounded_by_speed_times_latency(s1_delay):
    """Without inflation the loss grows with L and stays below v_max L (measured 2.8 mm, 8.7 mm)."""
    base = s1_delay[False, 0.0][0]
    loss = {L: base - s1_delay[False, L][0] for L in (0.033, 0.1)}
    assert 0.0 < loss[0.033] < loss[0.1]
    for latency, value in loss.items():
        assert value <= S1_SPEED * latency
    # the default inflation (2 m/s x age) more than pays the delay back
    for latency in (0.033, 0.1):
        assert s1_delay[True, latency][0] >= base - 1e-6


@pytest.mark.parametrize("dropout", [0.1, 0.5])
def test_random_dropouts_flag_stale_frames_without_pausing(dropout):
    log = _s1(f"perception.dropout={dropout}", "perception.seed=3")
    _assert_stable(log)
    flags = _flags(log)
    stale = np.mean(flags & SafetyFlag.OBSTACLES_STALE > 0)
    assert stale == pytest.approx(dropout, abs=0.03)  # a tick is stale when its frame was dropped
    assert not np.any(flags & SafetyFlag.DMP_PAUSED)  # gaps of a few ms never reach the 0.5 s timeout
    assert np.nanmin(log["true_clearance"]) > 0.0


# -- blackouts with the reaching task ------------------------------------------------------------------
SPHERE_C = np.array([0.55, 0.25, 0.40])
SPHERE_R = 0.05
BLACKOUT_START = 1.0


@pytest.fixture(scope="module")
def geo():
    return RobotModel()


def _blackout_run(loop_factory, length):
    ctrl, plant = loop_factory()
    sensor = Perception(PerceptionModel(blackouts=((BLACKOUT_START, BLACKOUT_START + length),)))
    seen, qs = [], []

    def hook(t, p):
        qs.append(p.data.qpos[:7].copy())
        truth_t = Obstacles(sphere_centers=[SPHERE_C], sphere_radii=[SPHERE_R], timestamp=t)
        obs = sensor.step(t, truth_t)
        seen.append(obs.timestamp)
        return obs

    outs = run(ctrl, plant, BLACKOUT_START + length + 0.5, hook)
    return ctrl, outs, np.array(seen), qs


@pytest.mark.parametrize("length", [0.5, 2.0])
def test_blackout_inflates_pauses_and_returns_within_the_rate_limit(loop_factory, geo, length):
    ctrl, outs, stamp, qs = _blackout_run(loop_factory, length)
    t = np.array([o.t for o in outs])
    flags = np.array([o.flags for o in outs], dtype=np.int64)
    age = t - stamp
    taus = np.array([o.tau_cmd for o in outs])
    assert np.all(np.isfinite(taus)) and not any(o.faulted for o in outs)
    # stale exactly when the held frame is older than now; that is the blackout (t sums dt: allow 2 ticks)
    blind = age > 1e-9
    np.testing.assert_array_equal((flags & SafetyFlag.OBSTACLES_STALE) > 0, blind)
    assert abs(blind.sum() - length / DT) <= 2
    assert t[blind].min() >= BLACKOUT_START - 2 * DT and t[blind].max() <= BLACKOUT_START + length + 2 * DT
    # radius growth: the controller's distances equal an independent one with r + 2 m/s * age
    bound = ctrl.safety.params.obstacle_speed_bound
    for k in np.flatnonzero(blind)[:: max(1, blind.sum() // 40)]:
        expected = sphere_clearance(geo, qs[k], SPHERE_C, SPHERE_R + bound * age[k])
        np.testing.assert_allclose(outs[k].avoidance.capsule_min_distance, expected, atol=1e-9)
    # past the stale timeout the DMP pauses and its phase freezes; it resumes once data returns
    timeout = ctrl.safety.params.stale_timeout
    paused = (flags & SafetyFlag.DMP_PAUSED) > 0
    np.testing.assert_array_equal(paused, age > timeout)
    assert paused.sum() >= (1 if length == 0.5 else 1400)
    x = np.array([o.reference.x for o in outs])
    assert np.all(np.diff(x)[paused[:-1]] == 0.0) and np.all(np.diff(x)[~paused[:-1]] < 0.0)
    # no torque step beyond the rate limit, also at the return of the data
    assert max_rate_step(taus) <= RATE_LIMIT * DT + RATE_EPS
    back = np.flatnonzero(blind)[-1] + 1  # first tick with fresh data
    assert not flags[back] & SafetyFlag.OBSTACLES_STALE
    assert np.abs(taus[back] - taus[back - 1]).max() <= RATE_LIMIT * DT + RATE_EPS
