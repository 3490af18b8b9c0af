"""Perception faults: rate, latency, Gaussian noise, dropouts, blackouts, undetected rows, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pliant.errors import ConfigError
from pliant.geometry.obstacles import Obstacles
from pliant.perception.motion import Sinusoid
from pliant.perception.sensor import Perception, PerceptionModel

DT = 1e-3
MOTION = Sinusoid(a=[0.2, -0.3, 0.4], b=[0.8, 0.3, 0.6], frequency=0.4)  # peak speed ~0.8 m/s
V_MAX = 2 * math.pi * 0.4 * 0.5 * np.linalg.norm(np.array([0.6, 0.6, 0.2]))


def truth(t: float) -> Obstacles:
    c = MOTION.position(t)
    two = np.array([c, c + np.array([0.0, 0.0, 0.5]), c - np.array([0.5, 0.0, 0.0])])
    return Obstacles(
        sphere_centers=two,
        sphere_radii=[0.1, 0.2, 0.3],
        sphere_velocities=np.tile(MOTION.velocity(t), (3, 1)),
        capsule_A=[c],
        capsule_B=[c + np.array([0.0, 0.3, 0.0])],
        capsule_radii=[0.05],
        plane_points=[[0.0, 0.0, 0.0]],
        plane_normals=[[0.0, 0.0, 1.0]],
        timestamp=t,
    )


def run(model: PerceptionModel, seconds: float, detected=None):
    per = Perception(model, detected)
    ts = np.arange(round(seconds / DT)) * DT
    out = [per.step(float(t), truth(float(t))) for t in ts]
    return ts, out, per


@pytest.mark.parametrize("latency", [0.0, 0.033, 0.1, 0.3])
def test_latency_delivers_the_truth_of_t_minus_latency(latency):
    model = PerceptionModel(rate=1000.0, latency=latency)
    ts, out, _ = run(model, 1.5)
    for t, obs in zip(ts, out, strict=True):
        if t < latency:
            assert obs.timestamp == 0.0  # before the first delivery the first frame is held
            continue
        # The delivered sample was taken within one sample period before t - L ...
        assert t - latency - model.period - 1e-9 < obs.timestamp <= t - latency + 1e-9
        # ... and equals the truth at its timestamp, hence the truth at t - L within v_max * period.
        assert np.abs(obs.sphere_centers[0] - MOTION.position(obs.timestamp)).max() < 1e-12
        err = np.linalg.norm(obs.sphere_centers[0] - MOTION.position(t - latency))
        assert err <= V_MAX * model.period + 1e-9


def test_rate_changes_values_only_at_sample_instants():
    model = PerceptionModel(rate=30.0)
    _, out, _ = run(model, 2.0)
    stamps = np.array([o.timestamp for o in out])
    changed = np.flatnonzero(np.diff(stamps) != 0.0) + 1
    # A new value appears exactly at the first tick at or after each k/30 s, and nowhere else.
    expected = np.array([math.ceil(k / 30.0 / DT - 1e-6) for k in range(1, 60)])
    assert np.array_equal(changed, expected)
    # The values change exactly where the stamp does (the sphere never stops, so a new sample differs).
    value_changed = [not np.array_equal(out[i].sphere_centers, out[i - 1].sphere_centers) for i in range(1, len(out))]
    assert np.array_equal(np.flatnonzero(value_changed) + 1, expected)


def test_noise_std_matches_the_setting():
    sigma = 0.02
    model = PerceptionModel(noise_std=sigma, seed=3)
    _, out, _ = run(model, 8.0)
    err = np.array(
        [o.sphere_centers - MOTION.position(o.timestamp) - [[0, 0, 0], [0, 0, 0.5], [-0.5, 0, 0]] for o in out]
    )
    assert err.std() == pytest.approx(sigma, rel=0.10)
    assert np.abs(err.reshape(-1, 3).std(axis=0) / sigma - 1.0).max() < 0.05  # each axis
    assert abs(err.mean()) < 0.05 * sigma
    cap_err = np.array([o.capsule_A[0] - MOTION.position(o.timestamp) for o in out])
    assert cap_err.std() == pytest.approx(sigma, rel=0.10)
    assert all(np.array_equal(o.sphere_radii, [0.1, 0.2, 0.3]) for o in out)  # radii are not perturbed


@pytest.mark.parametrize("p", [0.1, 0.5])
def test_dropout_fraction_and_hold_last_good_sample(p):
    model = PerceptionModel(dropout=p, seed=11)
    ts, out, per = run(model, 6.0)
    stamps = np.array([o.timestamp for o in out])
    held = stamps[1:] < ts[1:] - 1e-12  # every tick samples (1 kHz); a stale stamp means the frame was lost
    assert held.mean() == pytest.approx(p, abs=0.03)
    assert per.dropout_fraction == pytest.approx(p, abs=0.03)
    for i in np.flatnonzero(held) + 1:
        # The held value is the last good sample: same timestamp and values as the previous tick, and the
        # truth at that stamp.
        assert stamps[i] == stamps[i - 1]
        assert np.array_equal(out[i].sphere_centers, out[i - 1].sphere_centers)
        assert np.abs(out[i].sphere_centers[0] - MOTION.position(stamps[i])).max() < 1e-12


def test_blackout_holds_the_last_frame_then_recovers():
    model = PerceptionModel(rate=100.0, latency=0.05, blackouts=((0.5, 1.0),))
    ts, out, _ = run(model, 1.5)
    stamps = np.array([o.timestamp for o in out])
    during = (ts >= 0.55) & (ts < 1.05)
    assert stamps[during].max() < 0.5 and stamps[during].min() >= 0.49 - 1e-9
    after = ts >= 1.06
    assert np.all(stamps[after] >= 1.0)
    # Staleness is visible: the age t - timestamp grows to ~0.5 s + latency during the blackout.
    assert (ts - stamps)[during].max() == pytest.approx(0.5 + 0.05 + 0.01, abs=0.012)


def test_undetected_rows_are_removed_and_the_rest_keep_their_order():
    det = np.array([True, False, True])
    _, out, _ = run(PerceptionModel(latency=0.01), 0.2, detected=det)
    for o in out:
        assert o.n_spheres == 2 and o.n_capsules == 1 and o.n_planes == 1
        assert np.array_equal(o.sphere_radii, [0.1, 0.3])
    o = out[-1]
    ref = truth(o.timestamp)
    assert np.array_equal(o.sphere_centers, ref.sphere_centers[det])


def test_same_seed_same_output_different_seed_different_noise():
    def series(seed):
        _, out, _ = run(PerceptionModel(noise_std=0.01, dropout=0.2, latency=0.02, seed=seed), 0.5)
        return np.array([o.sphere_centers for o in out]), np.array([o.timestamp for o in out])

    a, sa = series(5)
    b, sb = series(5)
    c, _ = series(6)
    assert np.array_equal(a, b) and np.array_equal(sa, sb)
    assert np.abs(a - c).max() > 1e-3


def test_reset_replays_the_same_stream():
    per = Perception(PerceptionModel(noise_std=0.01, seed=1))
    first = [per.step(t, truth(t)).sphere_centers.copy() for t in (0.0, 0.001, 0.002)]
    per.reset()
    again = [per.step(t, truth(t)).sphere_centers.copy() for t in (0.0, 0.001, 0.002)]
    assert all(np.array_equal(x, y) for x, y in zip(first, again, strict=True))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"rate": -1.0},
        {"rate": 0.0},
        {"rate": math.inf},
        {"latency": -0.01},
        {"latency": math.nan},
        {"noise_std": -0.1},
        {"dropout": -0.1},
        {"dropout": 1.5},
        {"blackouts": ((1.0, 0.5),)},
        {"blackouts": ((1.0,),)},
        {"seed": -1},
        {"seed": 1.5},
    ],
)
def test_bad_model_parameters_raise_config_error(kwargs):
    with pytest.raises(ConfigError, match="expected"):
        PerceptionModel(**kwargs)


def test_bad_calls_raise_config_error():
    per = Perception(PerceptionModel())
    per.step(1.0, truth(1.0))
    with pytest.raises(ConfigError, match="non-decreasing"):
        per.step(0.5, truth(0.5))
    with pytest.raises(ConfigError, match="fixed slot layout"):
        per.step(1.1, Obstacles.none())
    with pytest.raises(ConfigError, match="boolean mask"):
        Perception(PerceptionModel(), detected_spheres=[1, 0, 1]).step(0.0, truth(0.0))
    with pytest.raises(ConfigError, match="PerceptionModel"):
        Perception({"rate": 10})  # type: ignore[arg-type]


# -- oriented boxes -----------------------------------------------------------------------------------
ROT = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 degrees about z


def truth_with_boxes(t: float) -> Obstacles:
    """:func:`truth` plus two boxes: one moving with the sphere, one fixed."""
    c = MOTION.position(t)
    return truth(t).with_boxes(
        [c + np.array([0.0, -0.4, 0.0]), [0.5, 0.5, 0.1]], [ROT, np.eye(3)], [[0.1, 0.2, 0.3], [0.05, 0.05, 0.05]]
    )


def test_box_centres_get_the_latency_and_noise_orientation_and_extents_pass_through():
    sigma = 0.02
    per = Perception(PerceptionModel(latency=0.05, noise_std=sigma, seed=4))
    ts = np.arange(4000) * DT
    out = [per.step(float(t), truth_with_boxes(float(t))) for t in ts]
    late = [o for t, o in zip(ts, out, strict=True) if t > 0.06]
    assert all(o.n_boxes == 2 for o in out)
    assert all(t - 0.05 - 1e-9 <= o.timestamp <= t - 0.05 + 1e-9 for t, o in zip(ts, out, strict=True) if t > 0.06)
    err = np.array([o.box_centers[0] - MOTION.position(o.timestamp) - [0.0, -0.4, 0.0] for o in late])
    assert err.std() == pytest.approx(sigma, rel=0.10) and abs(err.mean()) < 0.1 * sigma
    assert all(np.array_equal(o.box_rotations, [ROT, np.eye(3)]) for o in out)
    assert all(np.array_equal(o.box_half_extents, [[0.1, 0.2, 0.3], [0.05, 0.05, 0.05]]) for o in out)


def test_boxes_leave_the_sphere_and_capsule_noise_stream_unchanged():
    """Box noise is drawn after the sphere and capsule rows: adding boxes changes none of their values."""

    def series(make):
        per = Perception(PerceptionModel(noise_std=0.01, dropout=0.1, seed=9))
        out = [per.step(t, make(t)) for t in np.arange(300) * DT]
        return np.array([np.concatenate([o.sphere_centers, o.capsule_A, o.capsule_B]) for o in out])

    assert np.array_equal(series(truth), series(truth_with_boxes))


def test_an_undetected_box_is_not_perceived_and_the_other_keeps_its_values():
    per = Perception(PerceptionModel(), detected_boxes=np.array([False, True]))
    for t in (0.0, 0.001, 0.002):
        o = per.step(t, truth_with_boxes(t))
        assert o.n_boxes == 1
        np.testing.assert_array_equal(o.box_centers, [[0.5, 0.5, 0.1]])
        np.testing.assert_array_equal(o.box_half_extents, [[0.05, 0.05, 0.05]])
    with pytest.raises(ConfigError, match="fixed slot layout"):
        per.step(0.003, truth(0.003))  # the boxes vanished from the truth
