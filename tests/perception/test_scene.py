"""ObstacleScene: fixed slots, truth vs perceived, undetected bodies, S1 crossing spheres, contact data."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pliant.body.iso15066 import BodyRegion
from pliant.errors import ConfigError, PliantError
from pliant.perception.human import HumanWorker
from pliant.perception.motion import Conveyor, Sinusoid, Static
from pliant.perception.scene import ObstacleScene, ObstacleTrack
from pliant.perception.sensor import PerceptionModel

FAR = (5.0, 5.0, 5.0)


def s1_tracks():
    """S1 (docs/algorithm.md §8.2): c_k(t) = P_k - a u_k cos(2 pi f_k t), a = 0.5 m, parked far away at 7 s."""
    rows = [
        ((0.585, 0.091, 0.448), (0, 0, -1), 0.10, 1 / (4 * 3.3)),
        ((0.534, 0.223, 0.459), (0, 0, 1), 0.09, 0.05),
        ((0.494, 0.328, 0.446), (-1, 0, 0), 0.08, 0.04),
    ]
    return [
        ObstacleTrack(f"s{i + 1}", Sinusoid.centered(P, 0.5, u, f).parked(after=7.0, to=FAR), r)
        for i, (P, u, r, f) in enumerate(rows)
    ]


def human():
    return HumanWorker(start=(2.6, -1.6), work_position=(0.95, -0.55), reach_target=(0.55, -0.2, 0.85))


def test_s1_spheres_cross_the_nominal_flange_points_then_park():
    scene = ObstacleScene(s1_tracks())
    t_c = {"s1": (3.3, 1 / (4 * 3.3)), "s2": (5.0, 0.05), "s3": (6.3, 0.04)}
    P = {"s1": (0.585, 0.091, 0.448), "s2": (0.534, 0.223, 0.459), "s3": (0.494, 0.328, 0.446)}
    for name, (t, f) in t_c.items():
        c = scene.truth(t).sphere_centers[scene.sphere_index(name)]
        # |c(t_c) - P| = a |cos(2 pi f t_c)|: 0 for s1 and s2, 6.3 mm for s3 (t_c is rounded to 0.1 s).
        assert np.linalg.norm(c - P[name]) == pytest.approx(0.5 * abs(math.cos(2 * math.pi * f * t)), abs=1e-12)
    assert np.linalg.norm(scene.truth(6.3).sphere_centers[2] - P["s3"]) < 0.007
    after = scene.truth(7.5)
    assert np.allclose(after.sphere_centers, FAR) and np.all(after.sphere_velocities == 0.0)
    assert after.n_planes == 1 and after.plane_influence[0] == pytest.approx(0.10)


def test_fixed_slots_truth_has_everything_perceived_drops_undetected():
    tracks = [
        ObstacleTrack("box", Static([0.5, 0.0, 0.3]), 0.1),
        ObstacleTrack("ghost", Conveyor([0.0, -1.0, 0.5], [0.0, 0.5, 0.0]), 0.12, detected=False),
        ObstacleTrack("bar", Static([0.3, 0.3, 0.3]), 0.03, segment=[0.0, 0.2, 0.0]),
    ]
    scene = ObstacleScene(tracks, human(), perception=PerceptionModel(latency=0.05))
    assert scene.sphere_names[:2] == ("box", "ghost") and scene.sphere_names[2] == "human/head"
    for t in np.arange(0.0, 1.0, 1e-3):
        truth = scene.truth(float(t))
        seen = scene.perceived(float(t), truth)
        assert truth.n_spheres == 2 + 17 and seen.n_spheres == 1 + 17
        assert truth.n_capsules == 1 and seen.n_capsules == 1
    g = scene.sphere_index("ghost")
    assert truth.sphere_centers[g, 1] == pytest.approx(-1.0 + 0.5 * truth.timestamp)
    # The ghost's radius (0.12) never shows up; slot 1 of perceived is the human head.
    assert 0.12 not in seen.sphere_radii
    assert scene.perceived_index("human/head") == 1
    assert np.allclose(seen.sphere_centers[1], scene.truth(seen.timestamp).sphere_centers[2])
    assert np.allclose(truth.capsule_B - truth.capsule_A, [[0.0, 0.2, 0.0]])
    with pytest.raises(ConfigError, match="undetected"):
        scene.perceived_index("ghost")


def test_undetected_human_exists_only_in_truth():
    scene = ObstacleScene([ObstacleTrack("s", Static([1, 1, 1]), 0.1)], human(), human_detected=False)
    truth = scene.truth(2.0)
    seen = scene.perceived(2.0, truth)
    assert truth.n_spheres == 18 and seen.n_spheres == 1
    hand = scene.sphere_index("human/hand_r")
    _, _, v = scene.human.spheres(2.0)  # type: ignore[union-attr]
    assert np.array_equal(truth.sphere_velocities[hand], v[scene.human.sphere_index("hand_r")])  # type: ignore[union-attr]


def test_contact_model_per_slot():
    scene = ObstacleScene([ObstacleTrack("pad", Static([0, 0, 1]), 0.1, region="chest")], human())
    m, k = scene.contact_model()
    assert m[0] == 40.0 and k[0] == 25000.0
    assert m[scene.sphere_index("human/hand_l")] == 0.6
    assert k[scene.sphere_index("human/head")] == 150000.0
    assert scene.sphere_regions[scene.sphere_index("human/forearm_r")] is BodyRegion.LOWER_ARM
    plain = ObstacleScene([ObstacleTrack("ball", Static([0, 0, 1]), 0.1)])
    assert np.isnan(plain.contact_model()[0]).all()


@pytest.mark.parametrize(
    "make",
    [
        lambda: ObstacleTrack("a", Static([0, 0, 0]), -0.1),
        lambda: ObstacleTrack("a", Static([0, 0, 0]), 0.1, region="tentacle"),
        lambda: ObstacleTrack("", Static([0, 0, 0]), 0.1),
        lambda: ObstacleTrack("a", (0, 0, 0), 0.1),  # type: ignore[arg-type]
        lambda: ObstacleScene([ObstacleTrack("a", Static([0, 0, 0]), 0.1)] * 2),
        lambda: ObstacleScene(workbench_height=math.nan),
        lambda: ObstacleScene(["box"]),  # type: ignore[list-item]
    ],
)
def test_bad_scene_input_raises_config_error(make):
    with pytest.raises(ConfigError, match="expected"):
        make()


def test_bad_segment_shape_raises():
    with pytest.raises(PliantError):
        ObstacleTrack("a", Static([0, 0, 0]), 0.1, segment=[1.0, 0.0])


def test_scene_without_plane_or_obstacles():
    scene = ObstacleScene(workbench_height=None)
    obs = scene.perceived(0.0)
    assert obs.count == 0


def test_capsule_and_box_tracks_move_with_their_motion_and_keep_their_column_order():
    yaw = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    tracks = [
        ObstacleTrack(
            "fixture", Static([0.5, -0.3, 0.15]), 0.0, detected=False, half_extents=[0.1, 0.2, 0.15], rotation=yaw
        ),
        ObstacleTrack("ball", Static([0.5, 0.0, 0.3]), 0.1),
        ObstacleTrack(
            "bar", Conveyor([0.3, 0.0, 0.8], [0.0, 0.1, 0.0]), 0.03, segment=[0.0, 0.4, 0.0], offset=[0.0, 0.0, 0.1]
        ),
    ]
    scene = ObstacleScene(tracks, human())
    assert scene.obstacle_names[:3] == ("fixture", "ball", "bar") and scene.obstacle_names[3] == "human/head"
    assert scene.columns[:3] == (("box", 0), ("sphere", 0), ("capsule", 0)) and scene.columns[3] == ("sphere", 1)
    assert scene.obstacle_detected[:3] == (False, True, True)
    truth = scene.truth(2.0)
    mid = np.array([0.3, 0.2, 0.9])  # start + 2 s x 0.1 m/s, plus the offset
    np.testing.assert_allclose(truth.capsule_A, [mid - np.array([0.0, 0.2, 0.0])], atol=1e-12)
    np.testing.assert_allclose(truth.capsule_B, [mid + np.array([0.0, 0.2, 0.0])], atol=1e-12)
    np.testing.assert_array_equal(truth.box_centers, [[0.5, -0.3, 0.15]])
    np.testing.assert_array_equal(truth.box_rotations, [yaw])
    np.testing.assert_array_equal(truth.box_half_extents, [[0.1, 0.2, 0.15]])
    seen = scene.perceived(0.0)
    assert seen.n_boxes == 0 and seen.n_capsules == 1  # the fixture is undetected


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"half_extents": [0.1, 0.0, 0.1]}, "half_extents"),
        ({"half_extents": [0.1, 0.1, 0.1], "rotation": np.diag([1.0, 1.0, -1.0])}, "proper rotation"),
        ({"rotation": np.eye(3)}, "only a box"),
        ({"half_extents": [0.1, 0.1, 0.1], "segment": [0.0, 0.1, 0.0]}, "not both"),
    ],
)
def test_bad_box_tracks_raise(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        ObstacleTrack("b", Static([0, 0, 0]), 0.0, **kwargs)
