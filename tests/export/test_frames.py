"""The frames both exporters draw: tick sampling, and forward kinematics of the logged q against the robot model's
own kinematics pass (numba kernel, itself checked against Pinocchio and MuJoCo)."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.errors import ConfigError
from pliant.export.frames import robot_frames, sample_ticks
from pliant.export.scene import obstacle_frames
from pliant.export.style import z_to
from pliant.geometry.quaternion import quat_to_rotmat


def test_sample_ticks_takes_one_tick_per_interval_and_the_last():
    t = np.arange(1001) * 0.001
    idx = sample_ticks(t, 50.0)
    assert idx[0] == 0 and idx[-1] == 1000
    assert np.allclose(np.diff(t[idx]), 0.02)
    assert len(idx) == 51
    assert len(sample_ticks(t, None)) == 1001
    assert len(sample_ticks(t, 1e6)) == 1001
    assert list(sample_ticks(np.arange(10) * 0.1, 3.0)) == [0, 4, 7, 9]


@pytest.mark.parametrize("rate", [0.0, -5.0, float("nan"), float("inf")])
def test_sample_ticks_rejects_a_bad_rate(rate):
    with pytest.raises(ConfigError, match="rate"):
        sample_ticks(np.arange(5) * 0.1, rate)


def test_frames_equal_the_model_kinematics(synthetic_log, robot):
    fr = robot_frames(synthetic_log, 50.0, robot)
    assert fr.count == 51
    assert fr.link_names[0] == "iiwa_link_0" and fr.link_names[-1] == "iiwa_link_ee"
    for f in (0, 17, 50):
        kin = robot.update(fr.q[f], np.zeros(7))
        np.testing.assert_allclose(fr.position[f, 1:], kin.origins, atol=1e-12)
        np.testing.assert_allclose(fr.rotation[f, -1], kin.R, atol=1e-12)
        np.testing.assert_allclose(fr.capsule_A[f], kin.capsules.A, atol=1e-12)
        np.testing.assert_allclose(fr.capsule_B[f], kin.capsules.B, atol=1e-12)
        np.testing.assert_allclose(fr.position[f, -1], synthetic_log["p"][fr.index[f]], atol=1e-12)
    np.testing.assert_array_equal(fr.q, synthetic_log["q"][fr.index])
    # parent-relative transforms compose to the world poses
    R, p = fr.rotation[:, :-1], fr.position[:, :-1]
    np.testing.assert_allclose(fr.position[:, 1:], p + np.einsum("flij,flj->fli", R, fr.local_position), atol=1e-12)
    np.testing.assert_allclose(fr.rotation[:, 1:], R @ fr.local_rotation, atol=1e-12)


def test_ticks_without_finite_q_are_left_out(synthetic_log, robot):
    import copy

    log = copy.deepcopy(synthetic_log)
    log.channels["q"][20, 3] = np.nan
    fr = robot_frames(log, 50.0, robot)
    assert 20 not in fr.index and fr.count == 50
    log.channels["q"][:] = np.nan
    with pytest.raises(ConfigError, match="finite joint positions"):
        robot_frames(log, 50.0, robot)


def test_a_log_without_q_is_an_error(synthetic_log, robot):
    import copy

    log = copy.deepcopy(synthetic_log)
    del log.channels["q"]
    with pytest.raises(ConfigError, match="'q'"):
        robot_frames(log, 50.0, robot)


def test_obstacles_by_shape(synthetic_log, truth):
    idx = np.array([0, 500, 1000])
    obs = obstacle_frames(synthetic_log, idx)
    assert obs.counts == (2, 1, 1) and obs.skipped == ()
    assert obs.sphere_names == ("ball", "hand") and list(obs.sphere_detected) == [True, False]
    np.testing.assert_array_equal(obs.sphere_centers, truth["sphere_centers"][idx])
    np.testing.assert_array_equal(obs.sphere_radii, truth["sphere_radii"][idx])
    assert obs.capsule_names == ("bar",) and obs.box_names == ("fixture",)
    np.testing.assert_allclose(obs.capsule_A[:, 0], truth["capsule_A"][idx], atol=1e-15)
    np.testing.assert_allclose(obs.capsule_B[:, 0], truth["capsule_B"][idx], atol=1e-15)
    np.testing.assert_array_equal(obs.box_centers[:, 0], truth["box_center"][idx])
    np.testing.assert_allclose(obs.box_rotations[:, 0], np.broadcast_to(truth["box_rotation"], (3, 3, 3)), atol=1e-15)
    np.testing.assert_allclose(obs.box_half_extents[:, 0], np.broadcast_to(truth["box_half_extents"], (3, 3)))


def test_capsule_endpoints_from_offsets_and_boxes_from_quat(synthetic_log):
    import copy

    log = copy.deepcopy(synthetic_log)
    log.config["obstacles"][2] = {
        "name": "bar",
        "shape": "capsule",
        "radius": 0.02,
        "endpoints": [[0, 0, 0], [0, 0, 0.5]],
    }
    log.config["obstacles"][3] = {"name": "fixture", "shape": "box", "size": [1, 1, 1], "quat": [0.0, 0.0, 0.0, 1.0]}
    obs = obstacle_frames(log, np.array([0]))
    mid = log["obstacle_centers"][0, 2]
    np.testing.assert_allclose(obs.capsule_A[0, 0], mid - np.array([0, 0, 0.25]))  # the logged centre is the mid point
    np.testing.assert_allclose(obs.capsule_B[0, 0], mid + np.array([0, 0, 0.25]))
    np.testing.assert_allclose(obs.box_rotations[0, 0], np.diag([-1.0, -1.0, 1.0]), atol=1e-15)


def test_a_column_without_geometry_is_skipped_and_a_log_without_obstacles_is_empty(synthetic_log):
    import copy

    log = copy.deepcopy(synthetic_log)
    log.config = {}
    obs = obstacle_frames(log, np.array([0, 1]))
    assert obs.counts == (2, 0, 0) and obs.skipped == ("bar", "fixture")
    empty = obstacle_frames(type(synthetic_log)({"t": synthetic_log["t"]}), np.array([0, 1]))
    assert empty.counts == (0, 0, 0)


def test_z_to_rotates_z_onto_the_direction():
    rng = np.random.default_rng(0)
    d = np.concatenate([rng.normal(size=(50, 3)), [[0, 0, 1.0], [0, 0, -2.0], [0, 0, 0]]])
    R = quat_to_rotmat(z_to(d))
    z = R[..., :, 2]
    unit = d[:-1] / np.linalg.norm(d[:-1], axis=1, keepdims=True)
    np.testing.assert_allclose(z[:-1], unit, atol=1e-12)
    np.testing.assert_allclose(z[-1], [0, 0, 1.0])
