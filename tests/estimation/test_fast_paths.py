"""The per-tick fast paths give the general paths' numbers: ``update`` of a frame with the current tracks (one kernel
call) and the fused prediction + inflation of the control tick (docs/algorithm.md §9)."""

from __future__ import annotations

import numpy as np

from pliant.control.params import SafetyParams
from pliant.control.safety import SafetyLayer
from pliant.estimation import EstimatorParams, ObstacleEstimator
from pliant.geometry.obstacles import Obstacles
from pliant.perception.sensor import Perception, PerceptionModel

PARAMS = EstimatorParams(lost_timeout=0.45)  # a missing track is deleted 14 frames (30 Hz) after its last one
LIMITS = np.array([320.0, 320, 176, 176, 110, 40, 40])
SPHERE_IDS = np.array([4, 7, 9], dtype=np.int64)  # a sensor's id array: the same object every frame
BOX_IDS = np.array([2], dtype=np.int64)
PLANES = Obstacles.workbench()
RZ = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])


def _frame(t: float, rng: np.random.Generator, **change) -> Obstacles:
    """3 spheres (ids), 2 capsules (no ids: the row index), 1 box (ids), the workbench; ``change`` replaces arrays."""
    a = {
        "sc": np.array([[0.5, 0.2 * t, 0.4], [0.6, 0.0, 0.4], [0.7, -0.3 * t, 0.5]]) + rng.normal(0, 0.003, (3, 3)),
        "sr": np.array([0.05, 0.06, 0.07]),
        "ca": np.array([[0.8, 0.1, 0.3 + 0.2 * t], [0.8, 0.3, 0.3]]) + rng.normal(0, 0.003, (2, 3)),
        "cr": np.array([0.04, 0.05]),
        "bc": np.array([[0.3, -0.4, 0.1 + 0.05 * t]]) + rng.normal(0, 0.003, (1, 3)),
        "br": RZ[None].copy(),
        "bh": np.array([[0.1, 0.2, 0.05]]),
        "s_ids": SPHERE_IDS,
        "b_ids": BOX_IDS,
        "planes": PLANES,
    }
    jump, f32, nan, flip = (change.pop(key, False) for key in ("jump", "f32", "nan", "flip"))
    a.update(change)
    if nan:
        a["sc"][0, 1] = np.nan
    if flip:  # the same tracks, rows in reverse order
        a["sc"], a["s_ids"] = a["sc"][::-1].copy(), SPHERE_IDS[::-1].copy()
    if jump:  # sphere 4 is 1 m above where it was
        a["sc"][0, 2] += 1.0
    if f32:
        a["sc"] = a["sc"].astype(np.float32)
    p = a["planes"]
    return Obstacles.trusted(
        a["sc"], a["sr"], np.zeros_like(a["sc"]), p.plane_points, p.plane_normals, p.plane_influence,
        a["ca"], a["ca"] + np.array([0.0, 0.0, 0.3]), a["cr"], t, a["bc"], a["br"], a["bh"],
        sphere_ids=a["s_ids"], box_ids=a["b_ids"],
    )  # fmt: skip


def _stream() -> list[tuple[Obstacles, bool]]:
    """(frame, whether the fast path may take it): steady frames between every kind of frame it must refuse."""
    rng = np.random.default_rng(7)
    out: list[tuple[Obstacles, bool]] = []
    t = [0.0]

    def add(fast: bool, **change: object) -> None:
        t[0] += 1 / 30
        out.append((_frame(t[0], rng, **change), fast))

    add(False)  # opens the tracks
    for _ in range(10):
        add(True)
    add(False, nan=True)
    add(True)
    add(False, sr=np.array([0.05, -0.01, 0.07]))  # a negative radius
    add(True)
    add(False, cr=np.array([0.04, np.inf]))
    add(True)
    add(False, br=(2.0 * RZ)[None])  # not a rotation
    add(False, bh=np.array([[0.1, np.nan, 0.05]]))
    add(True)
    add(False, flip=True)  # the same tracks in another order
    add(False, s_ids=np.array([4, 7, 8], dtype=np.int64))  # 9 missing, 8 new
    for _ in range(14):  # 9 is back; 8 coasts, missing from every frame, until its track is deleted
        add(False)
    add(True)
    add(True, planes=Obstacles.workbench(height=0.1))  # new planes: the same tracks, a new output layout
    add(True)
    for _ in range(4):  # outliers, then a re-initialisation: the filter's own logic, on the fast path
        add(True, jump=True)
    add(True, jump=True)
    add(False, jump=True, f32=True)  # float32 centres: the general path reads them
    add(False, s_ids=None)  # no ids on tracks 4, 7, 9: rows 0, 1, 2 are new tracks
    return out


def _same(a: ObstacleEstimator, b: ObstacleEstimator, t: float) -> None:
    for name in ("outliers", "reinitialised", "bad_rows", "frame_bad_rows", "stamps_ignored", "tracks_opened"):
        assert getattr(a, name) == getattr(b, name), name
    assert a.tracks_deleted == b.tracks_deleted
    np.testing.assert_array_equal(a._ws, b._ws)  # state, predictions, sigmas, sizes, seen: bit for bit
    oa, ob = a.predict(t).obstacles, b.predict(t).obstacles
    for name in ("sphere_centers", "capsule_A", "capsule_B", "box_centers", "box_rotations", "box_half_extents"):
        np.testing.assert_array_equal(getattr(oa, name), getattr(ob, name), err_msg=name)
    for name in ("sphere_ids", "capsule_ids", "box_ids", "plane_points", "plane_influence"):
        np.testing.assert_array_equal(getattr(oa, name), getattr(ob, name), err_msg=name)


def test_the_fast_update_gives_the_general_paths_numbers_and_refuses_every_other_frame():
    fast, general = ObstacleEstimator(PARAMS), ObstacleEstimator(PARAMS)
    general.fast_path = False
    expected = 0
    for frame, may in _stream():
        before = fast.fast_frames
        assert fast.update(frame) and general.update(frame)
        assert fast.fast_frames - before == int(may), frame.timestamp
        expected += int(may)
        _same(fast, general, frame.timestamp + 0.05)
    assert general.fast_frames == 0 and fast.fast_frames == expected > 20
    assert fast.outliers == 3 and fast.reinitialised == 1  # the jump, taken on the fast path
    assert fast.bad_rows == 5 and fast.tracks_deleted == 1 and fast.tracks_opened == 6 + 1 + 3


def test_a_sensor_stream_takes_the_fast_path():
    """Frames of the scenarios' perception (ids on every kind, the scene's planes) after the first one."""
    truth = Obstacles(
        sphere_centers=[[0.5, 0.3, 0.4], [0.6, -0.2, 0.5]],
        sphere_radii=[0.1, 0.05],
        capsule_A=[[0.8, 0.0, 0.2]],
        capsule_B=[[0.8, 0.0, 0.6]],
        capsule_radii=[0.04],
        plane_points=[[0, 0, 0]],
        plane_normals=[[0, 0, 1]],
        plane_influence=[0.1],
    )
    sensor, est = Perception(PerceptionModel(rate=1000.0, noise_std=0.002, seed=3)), ObstacleEstimator()
    last, frames = None, 0
    for i in range(300):
        seen = sensor.step(i * 1e-3, truth)
        if seen is not last:
            assert est.update(seen, received=i * 1e-3)
            last, frames = seen, frames + 1
    assert frames > 250 and est.fast_frames == frames - 1 and est.bad_rows == 0


def test_the_fused_prediction_and_inflation_equals_predict_then_filter_estimated():
    params = SafetyParams()
    fused_est, two_est = ObstacleEstimator(PARAMS), ObstacleEstimator(PARAMS)
    fused, two = SafetyLayer(params, LIMITS, 1e-3), SafetyLayer(params, LIMITS, 1e-3)
    times = [0.0, 0.02, 0.05, 0.3, 1.5, 10.0, -1.0, np.nan]  # fresh, stale, past coast_time, an outage, before t_k
    for frame, _ in _stream():
        for est in (fused_est, two_est):
            est.update(frame)
        assert frame.timestamp is not None
        for dt in times:
            t = frame.timestamp + dt
            a = fused.predict_estimated(fused_est, t)
            b = two.filter_estimated(two_est.predict(t), t)
            assert (a.pause, a.flags) == (b.pause, b.flags)
            oa, ob = a.obstacles, b.obstacles
            assert oa.timestamp == ob.timestamp or (np.isnan(oa.timestamp) and np.isnan(ob.timestamp))
            np.testing.assert_array_equal(fused_est._ws, two_est._ws)
            for name in ("sphere_radii", "capsule_radii", "box_half_extents", "sphere_centers", "box_velocities"):
                np.testing.assert_array_equal(getattr(oa, name), getattr(ob, name), err_msg=name)
    # the inflation acted (the layers' sizes are grown, not the estimate's)
    assert np.all(a.obstacles.sphere_radii > fused_est.estimate.obstacles.sphere_radii)


def test_a_thousand_tracks_with_outliers_give_the_general_paths_numbers():
    """The fast path's two-pass update (inliers without a call per point, then the outliers one by one) against the
    general path's per-point update, bit for bit, on 1000 tracks whose every 37th row jumps for 4 frames (outliers,
    then re-initialisations)."""
    rng = np.random.default_rng(11)
    centres = rng.uniform(-1.0, 1.0, (1000, 3))
    fast, general = ObstacleEstimator(PARAMS), ObstacleEstimator(PARAMS)
    general.fast_path = False
    for frame in range(20):
        t = frame / 30
        sc = centres + 0.1 * t + rng.normal(0, 0.003, centres.shape)
        if 8 <= frame < 12:
            sc[::37] += 1.0
        obs = Obstacles.trusted(
            sc, np.full(1000, 0.05), np.zeros_like(sc), PLANES.plane_points, PLANES.plane_normals,
            PLANES.plane_influence, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), t, np.zeros((0, 3)),
            np.zeros((0, 3, 3)), np.zeros((0, 3)),
        )  # fmt: skip
        assert fast.update(obs) and general.update(obs)
        _same(fast, general, t + 0.02)
    assert fast.fast_frames == 19 and fast.outliers > 0 and fast.reinitialised > 0
