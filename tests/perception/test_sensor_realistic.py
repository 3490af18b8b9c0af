"""The realistic sensor (issue 10): rates, jittered latency without reordering, outliers, scripted outliers, track
ids, positions without velocities, bit-identical defaults and the new fields' config errors."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from pliant.errors import ConfigError
from pliant.geometry.obstacles import Obstacles
from pliant.perception.motion import Sinusoid, Static
from pliant.perception.scene import ObstacleScene, ObstacleTrack
from pliant.perception.sensor import Perception, PerceptionModel

DT = 1e-3
MOTION = Sinusoid(a=[0.2, -0.3, 0.4], b=[0.8, 0.3, 0.6], frequency=0.4)
ROT = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
OFFSETS = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.5], [-0.5, 0.0, 0.0]])


def _legacy():
    """The sensor as it was before issue 10 (frozen copy beside this file)."""
    path = Path(__file__).with_name("_legacy_sensor.py")
    spec = importlib.util.spec_from_file_location("_legacy_sensor", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("_legacy_sensor", module)  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


_RADII, _CRADII = np.array([0.1, 0.2, 0.3]), np.array([0.05])
_BOX_ROT, _BOX_HALF = np.array([ROT, np.eye(3)]), np.array([[0.1, 0.2, 0.3], [0.05, 0.05, 0.05]])
_PLANE = Obstacles.workbench(0.0, math.nan)  # influence NaN: "use rho"


def truth(t: float) -> Obstacles:
    """Three spheres, one capsule and two boxes (one moving) with their true velocities; a plane."""
    c, v = MOTION.position(t), MOTION.velocity(t)
    assert _PLANE.plane_influence is not None
    return Obstacles.trusted(  # unvalidated: the long statistics runs build one per tick
        sphere_centers=c + OFFSETS,
        sphere_radii=_RADII,
        sphere_velocities=np.tile(v, (3, 1)),
        plane_points=_PLANE.plane_points,
        plane_normals=_PLANE.plane_normals,
        plane_influence=_PLANE.plane_influence,
        capsule_A=c[None, :],
        capsule_B=(c + np.array([0.0, 0.3, 0.0]))[None, :],
        capsule_radii=_CRADII,
        timestamp=t,
        box_centers=np.array([c + np.array([0.0, -0.4, 0.0]), [0.5, 0.5, 0.1]]),
        box_rotations=_BOX_ROT,
        box_half_extents=_BOX_HALF,
        capsule_velocities_A=v[None, :],
        capsule_velocities_B=v[None, :],
        box_velocities=np.array([v, [0.0, 0.0, 0.0]]),
    )


def points(o: Obstacles) -> np.ndarray:
    """Every sensed point of a frame, in the sensor's outlier row order: spheres, capsule A, capsule B, boxes."""
    return np.concatenate([o.sphere_centers, o.capsule_A, o.capsule_B, o.box_centers])


def run(model: PerceptionModel, seconds: float, **kwargs):
    per = Perception(model, **kwargs)
    ts = np.arange(round(seconds / DT)) * DT
    out = [per.step(float(t), truth(float(t))) for t in ts]
    return ts, out, per


def deliveries(ts, out):
    """(delivery tick time, frame) of every newly delivered frame after the first."""
    return [(ts[i], out[i]) for i in range(1, len(out)) if out[i] is not out[i - 1]]


# -- rate and delivery times ---------------------------------------------------------------------------------
@pytest.mark.parametrize("rate", [15.0, 30.0, 60.0])
@pytest.mark.parametrize("latency", [0.0, 0.05])
def test_frames_are_taken_at_the_rate_and_delivered_after_the_latency(rate, latency):
    ts, out, per = run(PerceptionModel(rate=rate, latency=latency), 2.0)
    got = deliveries(ts, out)
    stamps = np.array([o.timestamp for _, o in got])
    # Taken at the first tick at or after each k/rate ...
    expected_stamps = np.array([math.ceil(k / rate / DT - 1e-6) * DT for k in range(1, len(stamps) + 1)])
    np.testing.assert_allclose(stamps, expected_stamps, atol=1e-9)
    # ... delivered at the first tick at or after stamp + latency ...
    arrival = np.array([t for t, _ in got])
    np.testing.assert_allclose(arrival - stamps, latency, atol=DT + 1e-9)
    assert np.all(arrival - stamps >= latency - 1e-9)
    # ... every frame, all the frames of the run: rate * (T - latency) of them.
    assert len(got) == math.floor((2.0 - DT - latency) * rate + 1e-6)
    assert per.frames_late == 0 and per.frames_taken == math.floor((2.0 - DT) * rate + 1e-6) + 1


# -- jittered latency ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("rate", [30.0, 100.0])
def test_jittered_latency_has_the_stated_mean_and_spread_and_never_reorders(rate):
    latency, jitter = 0.1, 0.01
    seconds = 30.0 if rate == 30.0 else 10.0  # 900 and 1000 frames
    ts, out, per = run(PerceptionModel(rate=rate, latency=latency, latency_jitter=jitter, seed=2), seconds)
    got = deliveries(ts, out)
    stamps = np.array([o.timestamp for o in out])
    assert np.all(np.diff(stamps) >= 0.0)  # never an older frame after a newer one
    delay = np.array([t - o.timestamp for t, o in got])
    assert delay.min() >= 0.0
    # Reordered frames were dropped and counted; each frame taken is delivered, late, lost or still on its way.
    assert per.frames_late > 0
    in_flight = len(per._heap)
    assert len(got) + 1 + per.frames_late + per.frames_dropped + in_flight == per.frames_taken
    if rate == 30.0:
        # Period 33 ms >> jitter: ~1 % late, the delivered delays are the drawn ones, delivered at the first tick
        # at or after the arrival (+ U(0, dt): dt / 2 on average).
        assert per.frames_late / per.frames_taken < 0.03
        assert delay.mean() == pytest.approx(latency + DT / 2, abs=1e-3)
        assert delay.std() == pytest.approx(math.sqrt(jitter**2 + DT**2 / 12), rel=0.1)
    else:
        # Period 10 ms = jitter: a frame is often overtaken (~28 % late); the slow ones are the ones dropped.
        assert 0.15 < per.frames_late / per.frames_taken < 0.4
        assert latency - jitter < delay.mean() < latency


def test_a_jittered_delay_is_never_negative_and_the_first_frame_comes_at_once():
    ts, out, _ = run(PerceptionModel(rate=100.0, latency=0.0, latency_jitter=0.02, seed=1), 5.0)
    stamps = np.array([o.timestamp for o in out])
    assert out[0].timestamp == 0.0
    assert np.all(stamps <= ts + 1e-12) and np.all(np.diff(stamps) >= 0.0)
    # Truncated at zero: the mean delay of N(0, s^2) truncated to >= 0 is s sqrt(2 / pi), for the delivered frames a
    # little less (the late ones are the slow ones); far from 0 and from the untruncated mean 0.
    delay = np.array([t - o.timestamp for t, o in deliveries(ts, out)])
    assert 0.005 < delay.mean() < 0.02 * math.sqrt(2 / math.pi) + DT


def test_jitter_leaves_the_noise_and_dropout_streams_unchanged():
    base = PerceptionModel(rate=1000.0, latency=0.05, noise_std=0.01, dropout=0.2, seed=7)
    jit = PerceptionModel(rate=1000.0, latency=0.05, noise_std=0.01, dropout=0.2, seed=7, latency_jitter=0.005)
    _, a, _ = run(base, 1.0)
    _, b, _ = run(jit, 1.0)
    by_stamp = {o.timestamp: points(o) for o in a}
    common = [o for o in b if o.timestamp in by_stamp]
    assert len(common) > 500
    assert all(np.array_equal(points(o), by_stamp[o.timestamp]) for o in common)


# -- random outliers ----------------------------------------------------------------------------------------
def test_outliers_have_the_stated_frequency_and_magnitude_in_random_directions():
    p, jump = 0.05, 0.3
    _, out, per = run(PerceptionModel(outlier_probability=p, outlier_magnitude=jump, seed=5), 6.0)
    err = np.array([points(o) - points(truth(o.timestamp)) for o in out])  # (frames, 7 points, 3)
    size = np.linalg.norm(err, axis=2)
    hit = size > 1e-9
    assert hit.mean() == pytest.approx(p, abs=0.005)  # 7 points x 6000 frames
    assert np.abs(size[hit] - jump).max() < 1e-9  # exactly the magnitude
    assert np.all(hit.mean(axis=0) > 0.03)  # every point kind jumps: spheres, both capsule endpoints, boxes
    unit = err[hit] / size[hit][:, None]
    assert np.abs(unit.mean(axis=0)).max() < 0.06  # directions uniform on the sphere: mean ~ 0 (n ~ 2100)
    assert np.abs((unit**2).mean(axis=0) - 1.0 / 3.0).max() < 0.03
    assert per.outliers == int(hit.sum())
    # One frame only: a point that jumped is back at the truth in the next frame unless it jumps again.
    both = hit[1:] & hit[:-1]
    assert both.mean() == pytest.approx(p * p, abs=0.002)


def test_outliers_leave_the_noise_stream_unchanged():
    """With the same seed, turning outliers on changes no noise value: a point differs by the jump or not at all."""
    _, a, _ = run(PerceptionModel(noise_std=0.02, dropout=0.1, latency=0.01, seed=3), 2.0)
    _, b, _ = run(PerceptionModel(noise_std=0.02, dropout=0.1, latency=0.01, seed=3, outlier_probability=0.1), 2.0)
    d = np.linalg.norm(np.array([points(x) - points(y) for x, y in zip(a, b, strict=True)]), axis=2)
    assert np.all((d < 1e-12) | (np.abs(d - 0.3) < 1e-9))
    assert 0.05 < (d > 1e-12).mean() < 0.15
    assert [o.timestamp for o in a] == [o.timestamp for o in b]  # same drops


# -- scripted outliers --------------------------------------------------------------------------------------
@pytest.mark.parametrize("latency", [0.0, 0.1])
def test_a_scripted_outlier_displaces_exactly_one_frame(latency):
    disp = np.array([0.0, 0.3, 0.0])
    model = PerceptionModel(rate=30.0, latency=latency, outlier_events=((0.51, "sphere:1", tuple(disp)),))
    ts, out, per = run(model, 1.5)
    frames = deliveries(ts, out)
    for t, o in frames:
        err = points(o) - points(truth(o.timestamp))
        if o.timestamp == pytest.approx(16 / 30, abs=DT):  # the first frame taken at or after 0.51 s: 16/30 s
            assert t == pytest.approx(16 / 30 + latency, abs=DT + 1e-9)
            np.testing.assert_allclose(err[1], disp, atol=1e-12)
            err[1] = 0.0
        assert np.abs(err).max() < 1e-12, o.timestamp
    assert per.outlier_events_applied == 1
    assert sum(1 for _, o in frames if np.abs(o.sphere_centers[1] - truth(o.timestamp).sphere_centers[1]).max()) == 1


def test_scripted_outliers_by_name_move_a_whole_body_and_undetected_targets_are_refused():
    tracks = [
        ObstacleTrack("ball", Static([0.5, 0.0, 0.5]), 0.1),
        ObstacleTrack("hidden", Static([0.5, 0.2, 0.5]), 0.1, detected=False),
        ObstacleTrack("bar", Static([0.4, 0.0, 0.6]), 0.04, segment=np.array([0.0, 0.3, 0.0])),
        ObstacleTrack("crate", Static([0.3, -0.3, 0.1]), 0.0, half_extents=np.array([0.1, 0.1, 0.1])),
    ]
    events = ((0.002, "bar", (0.0, 0.0, 0.3)), (0.004, "crate", (0.1, 0.0, 0.0)), (0.004, "ball", (0.0, 0.1, 0.0)))
    scene = ObstacleScene(tracks, perception=PerceptionModel(outlier_events=events), workbench_height=None)
    seen = [scene.perceived(t) for t in np.arange(7) * DT]
    a = np.array([o.capsule_A[0] for o in seen]) - [0.4, -0.15, 0.6]
    b = np.array([o.capsule_B[0] for o in seen]) - [0.4, 0.15, 0.6]
    np.testing.assert_allclose(a[:, 2], [0, 0, 0.3, 0, 0, 0, 0], atol=1e-12)  # both endpoints, one frame
    np.testing.assert_allclose(b[:, 2], a[:, 2], atol=1e-12)
    box = np.array([o.box_centers[0] for o in seen]) - [0.3, -0.3, 0.1]
    np.testing.assert_allclose(box[:, 0], [0, 0, 0, 0, 0.1, 0, 0], atol=1e-12)
    ball = np.array([o.sphere_centers[0] for o in seen]) - [0.5, 0.0, 0.5]
    np.testing.assert_allclose(ball[:, 1], [0, 0, 0, 0, 0.1, 0, 0], atol=1e-12)
    assert scene.perception.outlier_events_applied == 3
    with pytest.raises(ConfigError, match="undetected"):
        ObstacleScene(tracks, perception=PerceptionModel(outlier_events=((1.0, "hidden", (0.1, 0.0, 0.0)),)))
    with pytest.raises(ConfigError, match="one of the names"):
        ObstacleScene(tracks, perception=PerceptionModel(outlier_events=((1.0, "nobody", (0.1, 0.0, 0.0)),)))
    with pytest.raises(ConfigError, match="slot below 2"):
        ObstacleScene(tracks, perception=PerceptionModel(outlier_events=((1.0, "sphere:2", (0.1, 0.0, 0.0)),)))
    without_names = Perception(PerceptionModel(outlier_events=((1.0, "box:2", (0.1, 0.0, 0.0)),)))
    with pytest.raises(ConfigError, match="slot below 2"):
        without_names.step(0.0, truth(0.0))  # the layout is known at the first frame


# -- track ids ----------------------------------------------------------------------------------------------
def test_frames_carry_the_truth_slots_as_track_ids():
    det_s, det_b = np.array([True, False, True]), np.array([False, True])
    _, out, _ = run(PerceptionModel(rate=30.0, latency=0.02), 0.3, detected_spheres=det_s, detected_boxes=det_b)
    for o in out:
        assert o.sphere_ids is not None and o.capsule_ids is not None and o.box_ids is not None
        assert o.sphere_ids.dtype == np.int64 and o.sphere_ids.tolist() == [0, 2]
        assert o.capsule_ids.tolist() == [0] and o.box_ids.tolist() == [1]
        assert o.sphere_ids.shape[0] == o.n_spheres and o.box_ids.shape[0] == o.n_boxes
        np.testing.assert_array_equal(o.sphere_radii, [0.1, 0.3])  # the rows are those slots


def test_scene_ids_skip_the_undetected_human_sphere():
    from pliant.perception.human import HumanWorker

    human = HumanWorker(start=[1.4, -0.9], work_position=[0.95, -0.3], reach_target=[0.56, -0.32, 1.19])
    tracks = [ObstacleTrack("ball", Static([0.5, 0.0, 0.5]), 0.1)]
    scene = ObstacleScene(tracks, human, human_undetected=("hand_r",))
    o = scene.perceived(0.0)
    hand = scene.sphere_index("human/hand_r")
    assert o.sphere_ids is not None
    assert hand not in o.sphere_ids.tolist() and o.sphere_ids.tolist() == [i for i in range(18) if i != hand]


# -- velocities ---------------------------------------------------------------------------------------------
def test_positions_only_by_default_true_velocities_on_request():
    _, out, _ = run(PerceptionModel(latency=0.01), 0.2)
    for o in out:
        assert not o.sphere_velocities.any() and not o.capsule_velocities_A.any()  # type: ignore[union-attr]
        assert not o.capsule_velocities_B.any() and not o.box_velocities.any()  # type: ignore[union-attr]
    _, out, _ = run(PerceptionModel(latency=0.01, velocities=True), 0.2, detected_boxes=np.array([True, False]))
    for o in out:
        ref = truth(o.timestamp)
        np.testing.assert_array_equal(o.sphere_velocities, ref.sphere_velocities)
        np.testing.assert_array_equal(o.capsule_velocities_A, ref.capsule_velocities_A)
        np.testing.assert_array_equal(o.capsule_velocities_B, ref.capsule_velocities_B)
        np.testing.assert_array_equal(o.box_velocities, ref.box_velocities[:1])  # type: ignore[index]


# -- bit-identical defaults ---------------------------------------------------------------------------------
FIELDS = (
    "sphere_centers",
    "sphere_radii",
    "plane_points",
    "plane_normals",
    "plane_influence",
    "capsule_A",
    "capsule_B",
    "capsule_radii",
    "box_centers",
    "box_rotations",
    "box_half_extents",
)
LEGACY_CASES = [
    ({"rate": 1000.0}, {}),
    ({"rate": 30.0, "latency": 0.1, "noise_std": 0.01, "seed": 4}, {}),
    ({"noise_std": 0.02, "dropout": 0.3, "latency": 0.033, "seed": 9}, {}),
    ({"rate": 60.0, "latency": 0.05, "blackouts": ((0.2, 0.4),), "noise_std": 0.005}, {}),
    ({"noise_std": 0.01, "dropout": 0.1, "seed": 2}, {"detected_spheres": np.array([False, True, True])}),
    ({"rate": 15.0, "noise_std": 0.01}, {"detected_boxes": np.array([True, False])}),
]


@pytest.mark.parametrize(("kwargs", "masks"), LEGACY_CASES)
def test_new_fields_at_their_defaults_give_todays_frames_bit_for_bit(kwargs, masks):
    legacy = _legacy()
    old = legacy.Perception(legacy.PerceptionModel(**kwargs), **masks)
    new = Perception(PerceptionModel(**kwargs), **masks)
    full = Perception(PerceptionModel(**kwargs, velocities=True), **masks)  # today's behaviour: true velocities
    for t in np.arange(600) * DT:
        tr = truth(float(t))
        a, b, c = old.step(float(t), tr), new.step(float(t), tr), full.step(float(t), tr)
        assert a.timestamp == b.timestamp == c.timestamp
        for name in FIELDS:
            assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
            assert np.array_equal(getattr(a, name), getattr(c, name), equal_nan=True), name
        assert np.array_equal(a.sphere_velocities, c.sphere_velocities)  # velocities=True: as today
        assert not b.sphere_velocities.any()  # type: ignore[union-attr]  # the default: positions only
    assert (old.frames_taken, old.frames_dropped) == (new.frames_taken, new.frames_dropped)


# -- configuration errors, one test per new field --------------------------------------------------------------
@pytest.mark.parametrize("value", [-0.01, math.nan, math.inf, "fast", True])
def test_bad_latency_jitter(value):
    with pytest.raises(ConfigError, match="latency_jitter: expected a finite standard deviation >= 0 s"):
        PerceptionModel(latency_jitter=value)


@pytest.mark.parametrize("value", [-0.1, 1.5, math.nan, None])
def test_bad_outlier_probability(value):
    with pytest.raises(ConfigError, match=r"outlier_probability: expected a probability in \[0, 1\]"):
        PerceptionModel(outlier_probability=value)


@pytest.mark.parametrize("value", [-0.3, math.inf, math.nan, "far"])
def test_bad_outlier_magnitude(value):
    with pytest.raises(ConfigError, match="outlier_magnitude: expected a finite distance >= 0 m"):
        PerceptionModel(outlier_magnitude=value)


@pytest.mark.parametrize(
    ("event", "why"),
    [
        ((1.0, "sphere:0"), "t"),  # no displacement
        ((1.0, "sphere:0", (0.1, 0.0)), "displacement"),
        ((1.0, "sphere:0", (0.1, 0.0, math.nan)), "displacement"),
        ((-1.0, "sphere:0", (0.1, 0.0, 0.0)), "time"),
        ((math.inf, "sphere:0", (0.1, 0.0, 0.0)), "time"),
        ((1.0, "", (0.1, 0.0, 0.0)), "target"),
        ((1.0, 3, (0.1, 0.0, 0.0)), "target"),
        ("1.0 sphere:0", "t"),
    ],
)
def test_bad_outlier_events(event, why):
    with pytest.raises(ConfigError, match=f"outlier_events: expected.*{why}"):
        PerceptionModel(outlier_events=(event,))


def test_bad_outlier_event_target_form():
    with pytest.raises(ConfigError, match="outlier_events: expected a target 'sphere:i'"):
        Perception(PerceptionModel(outlier_events=((1.0, "sphere-0", (0.1, 0.0, 0.0)),)))


@pytest.mark.parametrize("value", ["yes", 1, None])
def test_bad_velocities(value):
    with pytest.raises(ConfigError, match="velocities: expected a bool"):
        PerceptionModel(velocities=value)
