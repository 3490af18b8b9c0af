"""Track management: association by id, new and lost tracks, time stamps, bad rows, pass-through of sizes."""

from __future__ import annotations

import numpy as np

from pliant.estimation import EstimatorParams, ObstacleEstimator
from pliant.geometry.obstacles import Obstacles

EYE = np.eye(3)


def _frame(t: float, ids: list[int], centers: list[list[float]] | np.ndarray, radii: list[float] | None = None):
    c = np.asarray(centers, dtype=float)
    r = np.full(c.shape[0], 0.1) if radii is None else np.asarray(radii, dtype=float)
    return Obstacles(sphere_centers=c, sphere_radii=r, sphere_ids=np.array(ids, dtype=np.int64), timestamp=t)


def _centers_by_id(est: ObstacleEstimator, t: float) -> dict[int, np.ndarray]:
    out = est.predict(t).obstacles
    assert out.sphere_ids is not None
    return {int(i): out.sphere_centers[r].copy() for r, i in enumerate(out.sphere_ids)}


def test_new_ids_open_tracks_and_missing_ids_coast_then_are_deleted():
    prm = EstimatorParams(lost_timeout=0.5, coast_time=0.2)
    est = ObstacleEstimator(prm)
    for k in range(30):  # id 7 moves at 0.3 m/s along x, id 9 stands still
        t = k * 0.01
        est.update(_frame(t, [7, 9], [[0.3 * t, 0, 0], [1, 1, 1]]))
    assert est.tracks_opened == 2 and est.n_tracks == 2
    t_last = 0.29
    est.update(_frame(0.30, [9, 4], [[1, 1, 1], [2, 2, 2]]))  # 7 missing, 4 new
    assert est.tracks_opened == 3 and est.n_tracks == 3
    out = est.predict(0.30).obstacles
    assert sorted(out.sphere_ids.tolist()) == [4, 7, 9]
    new = _centers_by_id(est, 0.30)[4]
    np.testing.assert_allclose(new, [2, 2, 2])  # opened at the measurement, velocity 0
    # 7 coasts: extrapolated at its velocity up to coast_time, then held there with velocity 0
    c7 = _centers_by_id(est, t_last + 0.1)[7]
    np.testing.assert_allclose(c7[0], 0.3 * (t_last + 0.1), atol=2e-3)
    far = _centers_by_id(est, t_last + 1.0)[7]
    np.testing.assert_allclose(far[0], 0.3 * (t_last + prm.coast_time), atol=2e-3)
    row = list(est.predict(t_last + 1.0).obstacles.sphere_ids).index(7)
    np.testing.assert_array_equal(est.estimate.obstacles.sphere_velocities[row], 0.0)
    # frames keep arriving without 7: deleted once its last good row is older than lost_timeout
    t = 0.30
    while t < t_last + prm.lost_timeout - 0.02:
        t += 0.01
        est.update(_frame(t, [9, 4], [[1, 1, 1], [2, 2, 2]]))
    assert 7 in _centers_by_id(est, t)
    est.update(_frame(t_last + prm.lost_timeout + 0.011, [9, 4], [[1, 1, 1], [2, 2, 2]]))
    assert sorted(_centers_by_id(est, t).keys()) == [4, 9] and est.tracks_deleted == 1


def test_an_outage_deletes_nothing():
    est = ObstacleEstimator(EstimatorParams(lost_timeout=0.5))
    est.update(_frame(0.0, [1], [[0, 0, 0]]))
    out = est.predict(10.0)  # no frame for 10 s: the track stays, its sigma grows
    assert out.obstacles.n_spheres == 1 and out.sphere_sigma[0] > 1.0


def test_association_by_id_does_not_depend_on_the_row_order():
    rng = np.random.default_rng(3)
    a, b = ObstacleEstimator(), ObstacleEstimator()
    ids = [11, 22, 33, 44]
    base = rng.random((4, 3))
    vel = rng.standard_normal((4, 3)) * 0.2
    for k in range(40):
        t = k / 30
        c = base + vel * t + rng.standard_normal((4, 3)) * 0.003
        a.update(_frame(t, ids, c))
        perm = rng.permutation(4)
        b.update(_frame(t, [ids[i] for i in perm], c[perm]))
    ca, cb = _centers_by_id(a, 1.5), _centers_by_id(b, 1.5)
    for i in ids:
        np.testing.assert_allclose(ca[i], cb[i], atol=1e-12)
        np.testing.assert_allclose(ca[i], base[ids.index(i)] + vel[ids.index(i)] * 1.5, atol=0.02)


def test_out_of_order_and_repeated_stamps_are_ignored_and_counted():
    est = ObstacleEstimator()
    assert est.update(_frame(1.0, [0], [[0, 0, 0]]))
    assert est.update(_frame(1.1, [0], [[0.01, 0, 0]]))
    before = _centers_by_id(est, 1.2)[0]
    assert not est.update(_frame(1.05, [0], [[5, 5, 5]]))  # taken before the last one
    assert not est.update(_frame(1.1, [0], [[5, 5, 5]]))  # the same stamp again
    assert not est.update(Obstacles(sphere_centers=[[5, 5, 5]], sphere_radii=[0.1]))  # no stamp, no receive time
    assert est.stamps_ignored == 3
    np.testing.assert_array_equal(_centers_by_id(est, 1.2)[0], before)


def test_a_stamp_after_its_arrival_counts_from_the_arrival():
    est = ObstacleEstimator()
    est.update(_frame(1e6, [0], [[0, 0, 0]]), received=2.0)
    assert est.estimate.measured == 2.0


def test_nan_rows_are_skipped_and_do_not_poison_a_track():
    est = ObstacleEstimator()
    for k in range(20):
        est.update(_frame(k / 30, [1, 2], [[0.1 * k / 30, 0, 0], [1, 0, 0]]))
    good = _centers_by_id(est, 25 / 30)
    t = 20 / 30
    est.update(_frame(t, [1, 2, 3], [[np.nan, 0, 0], [1, 0, 0], [0, np.inf, 0]]))  # 1 bad, 3 bad and new
    est.update(_frame(t + 1 / 30, [1, 2], [[0.1 * (t + 1 / 30), 0, 0], [1, 0, 0]], radii=[-1.0, 0.1]))
    assert est.bad_rows == 3 and est.frame_bad_rows == 1
    out = est.predict(25 / 30)
    assert np.all(np.isfinite(out.obstacles.sphere_centers)) and np.all(np.isfinite(out.row_sigma))
    assert sorted(out.obstacles.sphere_ids.tolist()) == [1, 2]  # the bad new row opened nothing
    np.testing.assert_allclose(_centers_by_id(est, 25 / 30)[1], good[1], atol=1e-3)  # track 1 coasted
    np.testing.assert_array_equal(out.obstacles.sphere_radii, [0.1, 0.1])  # the bad radius did not pass through


def test_sizes_planes_and_rotations_pass_through_and_capsules_track_both_endpoints():
    est = ObstacleEstimator()
    rz = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    for k in range(30):
        t = k / 30
        est.update(
            Obstacles(
                capsule_A=[[0, 0, t]],
                capsule_B=[[1, 0, 0]],
                capsule_radii=[0.04 + 0.01 * (k == 29)],
                box_centers=[[t, 0, 0]],
                box_rotations=[rz],
                box_half_extents=[[0.1, 0.2, 0.3]],
                plane_points=[[0, 0, 0]],
                plane_normals=[[0, 0, 1]],
                plane_influence=[0.1],
                timestamp=t,
            )
        )
    out = est.predict(29 / 30 + 0.1)
    o = out.obstacles
    np.testing.assert_allclose(o.capsule_A[0], [0, 0, 29 / 30 + 0.1], atol=2e-3)  # moving endpoint predicted
    np.testing.assert_allclose(o.capsule_B[0], [1, 0, 0], atol=2e-3)
    np.testing.assert_allclose(o.capsule_velocities_A[0], [0, 0, 1], atol=0.02)
    np.testing.assert_allclose(o.box_velocities[0], [1, 0, 0], atol=0.02)
    assert o.capsule_radii[0] == 0.05  # the latest frame's
    np.testing.assert_array_equal(o.box_rotations[0], rz)
    np.testing.assert_array_equal(o.box_half_extents[0], [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(o.plane_normals, [[0, 0, 1]])
    assert out.capsule_sigma.shape == (1,) and out.box_sigma.shape == (1,)


def test_predict_reuses_its_arrays_until_the_track_set_changes():
    est = ObstacleEstimator()
    est.update(_frame(0.0, [1], [[0, 0, 0]]))
    first = est.predict(0.01)
    arrays = first.obstacles.sphere_centers
    est.update(_frame(0.02, [1], [[0.001, 0, 0]]))
    second = est.predict(0.03)
    assert second is first and second.obstacles.sphere_centers is arrays and second.obstacles.timestamp == 0.03
    est.update(_frame(0.04, [1, 2], [[0.002, 0, 0], [1, 1, 1]]))
    third = est.predict(0.05)
    assert third is not first and third.version != first.version


def test_a_copied_or_pickled_estimator_goes_on_as_the_original():
    """A copy's arrays are copies, not views of its workspace: it lays them out again and does not predict from a
    frozen state (a deep-copied controller avoided with stale obstacles before)."""
    import copy
    import pickle

    est = ObstacleEstimator()
    for k in range(20):
        t = k * 0.01
        est.update(_frame(t, [1, 2], [[0.5 * t, 0, 0], [1, 0.2 * t, 1]]))
    twins = [copy.deepcopy(est), pickle.loads(pickle.dumps(est))]
    for k in range(20, 40):
        t = k * 0.01
        frame = _frame(t, [1, 2], [[0.5 * t, 0, 0], [1, 0.2 * t, 1]])
        for e in (est, *twins):
            e.update(frame)
        want = est.predict_inflated(t + 0.005, 2.0, 0.1)
        for twin in twins:
            got = twin.predict_inflated(t + 0.005, 2.0, 0.1)
            np.testing.assert_array_equal(got.obstacles.sphere_centers, want.obstacles.sphere_centers)
            np.testing.assert_array_equal(got.inflated, want.inflated)
