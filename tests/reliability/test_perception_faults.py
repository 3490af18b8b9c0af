"""Catalogue #15 (docs/safety.md §3; perception delay) and #17 (dropouts and blackouts).

#15 runs the paper's scenario 1 (three spheres at <= 0.24 m/s) through ``run_config`` with
``perception.latency`` overridden; the true clearance is MuJoCo's capsule geometry against the true spheres. Both
obstacle rules run: the default (the estimator predicts to the tick, radii grow by min(2 sigma, 0.2 m),
docs/algorithm.md §9) and the ``"age"`` switch (the frame as received, radii grow by 2 m/s x age, §7.3).
#17 uses s1 for random frame drops, and the reaching task with a :class:`Perception` for blackouts (the
config has no blackout key), checking the safety layer's inflation min(k sigma, inflation_bound) against an
independent distance to the estimate, and the age rule r + v_bound * age on the ``"age"`` path.
"""

from __future__ import annotations

import numpy as np
import pytest
from reliability_fixtures import RATE_EPS, RATE_LIMIT, max_rate_step, sphere_clearance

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


#: The obstacle rules: the default (estimator + uncertainty inflation) and the "age" switch; per rule the override
#: that turns its inflation off (the rule otherwise unchanged: the estimator still predicts to the tick).
RULES = {
    "uncertainty": ([], ["safety.inflation_bound=0.0"]),
    "age": (["safety.obstacle_inflation=age"], ["safety.obstacle_inflation=age", "safety.obstacle_speed_bound=0.0"]),
}
LATENCIES = (0.0, 0.033, 0.1)


@pytest.fixture(scope="module")
def s1_delay():
    """Minimum true clearance [m] per (rule, inflated, latency), and the log."""
    out = {}
    for rule, (inflated, bare) in RULES.items():
        for inflate, extra in ((True, inflated), (False, bare)):
            for latency in LATENCIES:
                log = _s1(f"perception.latency={latency}", *extra)
                _assert_stable(log)
                out[rule, inflate, latency] = (float(np.nanmin(log["true_clearance"])), log)
    return out


@pytest.mark.parametrize("rule", list(RULES))
@pytest.mark.parametrize("latency", LATENCIES)
def test_delay_is_stable_and_contact_free(s1_delay, rule, latency, record_property):
    for inflate in (True, False):
        clearance, log = s1_delay[rule, inflate, latency]
        record_property(f"min_true_clearance_{rule}_inflate={inflate}_L={latency}", clearance)
        # measured (uncertainty) 0.142 / 0.143 / 0.145 m inflated, 0.140 / 0.140 / 0.139 m without inflation;
        # (age) 0.141 / 0.152 / 0.152 m inflated, 0.141 / 0.138 / 0.132 m without
        assert clearance > 0.0
        stale = np.mean(_flags(log) & SafetyFlag.OBSTACLES_STALE > 0)
        assert stale == (0.0 if latency == 0.0 else pytest.approx(1.0, abs=1e-3))  # every frame is L old
        assert not np.any(_flags(log) & SafetyFlag.DMP_PAUSED)


def _loss(s1_delay, rule):
    """Clearance lost to each latency without inflation [m] (the same rule at L = 0 as the base)."""
    base = s1_delay[rule, False, 0.0][0]
    return base, {L: base - s1_delay[rule, False, L][0] for L in LATENCIES[1:]}


def test_delay_clearance_loss_is_bounded_by_speed_times_latency(s1_delay):
    """The default path (estimator): without inflation the loss grows with L and stays below v_max L; the
    prediction to the tick's time pays most of it back (measured 0.3 mm and 1.1 mm at 33 and 100 ms, against
    v_max L = 7.9 and 23.8 mm; the age path without prediction loses 2.8 and 8.7 mm)."""
    base, loss = _loss(s1_delay, "uncertainty")
    _, loss_age = _loss(s1_delay, "age")
    assert 0.0 < loss[0.033] < loss[0.1]
    for latency, value in loss.items():
        assert value <= S1_SPEED * latency
        assert value < 0.5 * loss_age[latency]  # the estimator predicts the spheres to now
    # the default inflation (2 sigma of the prediction) more than pays the rest back
    for latency in (0.033, 0.1):
        assert s1_delay["uncertainty", True, latency][0] >= base - 1e-6


def test_delay_clearance_loss_on_the_age_path(s1_delay):
    """The age rule itself (kept as a switch): the observation as received, so the loss grows with L and stays
    below v_max L; the age inflation (2 m/s x age) more than pays the delay back."""
    base, loss = _loss(s1_delay, "age")
    assert 0.0 < loss[0.033] < loss[0.1]
    for latency, value in loss.items():
        assert value <= S1_SPEED * latency
    for latency in (0.033, 0.1):
        assert s1_delay["age", True, latency][0] >= base - 1e-6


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


def _blackout_run(loop_factory, length, **kwargs):
    """Closed loop with a blackout of ``length`` [s] from 1 s; per tick also the estimate the avoidance saw (its
    centre and position std, copied after the tick) when the controller has an estimator."""
    ctrl, plant = loop_factory(**kwargs)
    sensor = Perception(PerceptionModel(blackouts=((BLACKOUT_START, BLACKOUT_START + length),)))
    seen, qs, centers, sigmas, outs = [], [], [], [], []
    for _ in range(round((BLACKOUT_START + length + 0.5) / DT)):
        state = plant.read()
        qs.append(plant.data.qpos[:7].copy())
        truth_t = Obstacles(sphere_centers=[SPHERE_C], sphere_radii=[SPHERE_R], timestamp=state.t)
        obs = sensor.step(state.t, truth_t)
        seen.append(obs.timestamp)
        out = ctrl.step(state, obs)
        plant.send(out.tau_cmd)
        outs.append(out)
        if ctrl.estimator is not None:
            est = ctrl.estimator.estimate
            centers.append(est.obstacles.sphere_centers[0].copy())
            sigmas.append(float(est.sphere_sigma[0]))
    return ctrl, outs, np.array(seen), qs, np.array(centers), np.array(sigmas)


@pytest.fixture(scope="module")
def blackout(loop_factory):
    """The blackout runs, per (rule, length): the default path and the "age" switch."""
    cache = {}

    def get(rule, length):
        if (rule, length) not in cache:
            kwargs = {} if rule == "uncertainty" else {"estimator": None}
            cache[rule, length] = _blackout_run(loop_factory, length, **kwargs)
        return cache[rule, length]

    return get


def _check_blackout_common(ctrl, outs, stamp, length):
    """What both rules guarantee: stale exactly while blind, the pause past stale_timeout with the phase frozen,
    the rate limit held also when the data return. Returns (t, flags, age, blind)."""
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
    return t, flags, age, blind


@pytest.mark.parametrize("length", [0.5, 2.0])
def test_blackout_inflates_pauses_and_returns_within_the_rate_limit(blackout, geo, length, record_property):
    """The default path: during the gap the estimate coasts and its radius grows by min(k sigma, inflation_bound)
    (docs/algorithm.md §9.4), sigma the predicted position std, growing with the time since the last frame; once the
    newest frame is older than outage_after, by obstacle_speed_bound x (age - outage_after) on top (catalogue #17:
    a body that starts moving while the sensor is silent is covered by the speed bound)."""
    ctrl, outs, stamp, qs, centers, sigmas = blackout("uncertainty", length)
    assert ctrl.estimator is not None
    _, _, age, blind = _check_blackout_common(ctrl, outs, stamp, length)
    prm = ctrl.safety.params
    outage = prm.obstacle_speed_bound * np.maximum(age - prm.outage_after, 0.0)
    grow = np.minimum(prm.inflation_sigmas * sigmas, prm.inflation_bound) + outage
    # the controller's distances equal an independent one to the estimate with r + min(k sigma, bound)
    for k in np.flatnonzero(blind)[:: max(1, blind.sum() // 40)]:
        expected = sphere_clearance(geo, qs[k], centers[k], SPHERE_R + grow[k])
        np.testing.assert_allclose(outs[k].avoidance.capsule_min_distance, expected, atol=1e-9)
    # a static sphere: the estimate stays on it (velocity 0), so the growth alone covers the gap
    np.testing.assert_allclose(centers[blind], np.broadcast_to(SPHERE_C, centers[blind].shape), atol=1e-9)
    # the radius grows through the gap; the sigma part never beyond its bound, the outage part at the speed bound
    g = grow[blind]
    assert np.all(np.diff(g) >= -1e-15) and g[-1] > grow[np.flatnonzero(blind)[0] - 1]
    assert np.all(grow - outage <= prm.inflation_bound + 1e-15)
    gap_end = float(age[blind][-1])
    assert g[-1] >= prm.obstacle_speed_bound * (gap_end - prm.outage_after) - 1e-9  # 0.5 m after 0.5 s, 3.5 m after 2 s
    record_property("growth_at_the_end_of_the_gap_m", float(g[-1]))


def test_a_blackout_longer_than_stale_timeout_pauses_the_dmp_with_the_estimator_on(blackout):
    """The estimator coasts through a 2 s gap and would keep predicting, but no frame for stale_timeout (0.5 s) is
    an outage: the DMP pauses from age > 0.5 s to the first fresh frame, whatever sigma says."""
    ctrl, outs, _, _, _, _ = blackout("uncertainty", 2.0)
    assert ctrl.estimator is not None and ctrl.estimator.n_tracks == 1  # the track survived the outage
    t = np.array([o.t for o in outs])
    paused = (np.array([o.flags for o in outs], dtype=np.int64) & SafetyFlag.DMP_PAUSED) > 0
    timeout = ctrl.safety.params.stale_timeout
    assert t[paused].min() == pytest.approx(BLACKOUT_START + timeout, abs=2 * DT)
    assert t[paused].max() == pytest.approx(BLACKOUT_START + 2.0, abs=2 * DT)
    assert np.all(paused[(t > BLACKOUT_START + timeout + 2 * DT) & (t < BLACKOUT_START + 2.0 - 2 * DT)])


@pytest.mark.parametrize("length", [0.5, 2.0])
def test_blackout_on_the_age_path_grows_radii_by_speed_bound_times_age(blackout, geo, length):
    """The age rule itself (kept as a switch, no estimator): the held frame is used as received, its radius grown
    by obstacle_speed_bound x age (docs/algorithm.md §7.3)."""
    ctrl, outs, stamp, qs, _, _ = blackout("age", length)
    assert ctrl.estimator is None
    _, _, age, blind = _check_blackout_common(ctrl, outs, stamp, length)
    bound = ctrl.safety.params.obstacle_speed_bound
    for k in np.flatnonzero(blind)[:: max(1, blind.sum() // 40)]:
        expected = sphere_clearance(geo, qs[k], SPHERE_C, SPHERE_R + bound * age[k])
        np.testing.assert_allclose(outs[k].avoidance.capsule_min_distance, expected, atol=1e-9)
