"""Every obstacle shape end to end: YAML keys per shape, perception rows, MuJoCo bodies and the true clearance.

The example scenario file docs/examples/cell_bar_box.yaml (a capsule bar coming down across the arm, a box
fixture beside the path) runs through ``pliant run`` for 5 s of its 12 s; its report must have finite true
clearances to both, at least ``checks.min_perceived_clearance`` = 0.03 m to every perceived obstacle, and the
recorded clearance of the bar and the box must equal the capsule-capsule and capsule-box distances of the robot's
capsules (the controller's Pinocchio model at the logged q) to the scene's true rows, within 1e-6 m.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pliant import cli
from pliant.errors import ScenarioError
from pliant.geometry.box import capsule_box
from pliant.geometry.distances import capsule_capsule
from pliant.perception.scene import ObstacleScene
from pliant.robot.model import RobotModel
from pliant.scenarios import config, registry
from pliant.scenarios.build import make_track
from pliant.sim.log import RunLog

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "cell_bar_box.yaml"
SECONDS = 5.0  # simulated [s]: the bar comes down at 2.5 s and is gone by 6 s
STATIC = {"type": "static", "position": [0.5, 0.0, 0.5]}


def _validate(*obstacles: dict) -> config.ScenarioConfig:
    data = config.load_yaml(EXAMPLE)
    data["obstacles"] = list(obstacles)
    return config.validate(data)


# -- YAML: each shape takes its own keys ----------------------------------------------------------------
def test_a_key_of_another_shape_is_an_error_naming_the_allowed_keys():
    with pytest.raises(ScenarioError) as err:
        _validate({"name": "s", "radius": 0.1, "size": [0.1, 0.1, 0.1], "motion": STATIC})
    msg = str(err.value)
    assert "obstacles.0.size" in msg and "'sphere'" in msg and "radius" in msg and "motion" in msg
    with pytest.raises(ScenarioError, match=r"obstacles\.0\.radius.*'box'.*size"):
        _validate({"name": "b", "shape": "box", "radius": 0.1, "size": [0.1, 0.1, 0.1], "motion": STATIC})


@pytest.mark.parametrize(
    "obstacle, match",
    [
        ({"shape": "capsule", "radius": 0.03, "physical": True, "region": "hand"}, "must be a sphere"),
        ({"shape": "box", "size": [0.1, 0.1, 0.1], "physical": True, "region": "hand"}, "must be a sphere"),
        ({"shape": "capsule", "radius": 0.03}, "either 'length'"),
        ({"shape": "capsule", "radius": 0.03, "length": 0.5}, "either 'length'"),
        (
            {"shape": "capsule", "radius": 0.03, "length": 0.5, "axis": [0, 1, 0], "endpoints": [[0, 0, 0], [0, 1, 0]]},
            "either 'length'",
        ),
        ({"shape": "capsule", "radius": 0.03, "length": 0.5, "axis": [0, 0, 0]}, "non-zero direction"),
        ({"shape": "capsule", "length": 0.5, "axis": [0, 1, 0]}, "needs 'radius'"),
        ({"shape": "box", "size": [0.1, 0.0, 0.1]}, "three full side lengths > 0"),
        ({"shape": "box", "size": [0.1, 0.1, 0.1], "rpy": [0, 0, 1], "quat": [1, 0, 0, 0]}, "not both"),
        ({"shape": "box", "size": [0.1, 0.1, 0.1], "quat": [1, 1, 0, 0]}, "unit quaternion"),
    ],
)
def test_incomplete_or_contradictory_shapes_are_errors(obstacle, match):
    with pytest.raises(ScenarioError, match=match):
        _validate({"name": "o", "motion": STATIC, **obstacle})


def test_capsule_and_box_geometry_from_yaml():
    half = 0.5 * 0.3
    cfg = _validate(
        {"name": "bar", "shape": "capsule", "radius": 0.03, "length": 0.6, "axis": [0, 2, 0], "motion": STATIC},
        {
            "name": "offsets",
            "shape": "capsule",
            "radius": 0.02,
            "endpoints": [[0, 0, 0.1], [0.2, 0, 0.1]],
            "motion": STATIC,
        },
        {"name": "by_rpy", "shape": "box", "size": [0.2, 0.4, 0.6], "rpy": [0.0, 0.0, half], "motion": STATIC},
        {
            "name": "by_quat",
            "shape": "box",
            "size": [0.2, 0.4, 0.6],
            "quat": [math.cos(half / 2), 0, 0, math.sin(half / 2)],
            "motion": STATIC,
        },
        {"name": "tilted", "shape": "box", "size": [0.2, 0.4, 0.6], "rpy": [0.3, -0.2, 0.1], "motion": STATIC},
    )
    scene = ObstacleScene([make_track(o) for o in cfg.obstacles])
    truth = scene.truth(1.0)
    c = np.array([0.5, 0.0, 0.5])
    np.testing.assert_allclose(truth.capsule_A, c + np.array([[0, -0.3, 0], [0, 0, 0.1]]), atol=1e-12)
    np.testing.assert_allclose(truth.capsule_B, c + np.array([[0, 0.3, 0], [0.2, 0, 0.1]]), atol=1e-12)
    np.testing.assert_allclose(truth.box_half_extents[0], [0.1, 0.2, 0.3])
    np.testing.assert_allclose(truth.box_rotations[0], truth.box_rotations[1], atol=1e-12)  # rpy == quat
    np.testing.assert_allclose(truth.box_rotations[0][:, 0], [math.cos(half), math.sin(half), 0.0], atol=1e-12)
    r, p = 0.3, -0.2  # R = Rz(yaw) Ry(pitch) Rx(roll): its last row does not depend on the yaw
    rot = truth.box_rotations[2]
    np.testing.assert_allclose(rot[2], [-math.sin(p), math.cos(p) * math.sin(r), math.cos(p) * math.cos(r)], atol=1e-12)
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)
    assert math.isclose(float(np.linalg.det(rot)), 1.0)
    assert scene.obstacle_names == ("bar", "offsets", "by_rpy", "by_quat", "tilted")


# -- the example scenario end to end ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def example_run(tmp_path_factory):
    """``pliant run docs/examples/cell_bar_box.yaml --set duration=5`` -> (exit code, report, log, config)."""
    out = tmp_path_factory.mktemp("cell_bar_box")
    overrides = [f"duration={SECONDS}"]
    args = ["run", str(EXAMPLE), "--out", str(out), "--no-figures", "--quiet"]
    code = cli.main(args + [a for o in overrides for a in ("--set", o)])
    report = json.loads((out / "report.json").read_text())
    return code, report, RunLog.load(out / "log.h5"), registry.load(EXAMPLE, overrides)


def test_the_example_has_finite_true_clearances_to_the_bar_and_the_box(example_run):
    code, report, log, cfg = example_run
    assert log.meta["obstacle_names"] == ["bar", "fixture"] and log.meta["obstacle_shapes"] == ["capsule", "box"]
    assert log["t"][-1] == pytest.approx(SECONDS - 1e-3)
    clear = report["obstacle_clearance_m"]
    assert set(clear) == {"bar", "fixture"}
    assert all(math.isfinite(v) for v in clear.values())
    assert np.isfinite(log["obstacle_clearance"]).all() and np.isfinite(log["true_clearance"]).all()
    # The perceived obstacles (both, and the workbench) keep the required clearance.
    need = cfg.checks.min_perceived_clearance
    assert need == pytest.approx(0.03)
    assert report["perceived_clearance_m"] >= need
    assert clear["bar"] >= need and clear["fixture"] >= need
    # The bar did come close: within its influence distance at its lowest (it would cut into the arm unavoided).
    assert clear["bar"] < cfg.avoidance.rho
    assert report["passed"]["perceived_clearance"]
    # The CLI contract: exit 0 exactly when every check passed (the goal check fails on a cut run).
    assert code == (cli.EXIT_OK if all(report["passed"].values()) else cli.EXIT_FAILED)


def test_the_recorded_clearance_of_the_bar_and_the_box_is_the_distance_to_the_robot_capsules(example_run):
    _, _, log, cfg = example_run
    scene = ObstacleScene([make_track(o) for o in cfg.obstacles])  # the true rows, without MuJoCo
    robot = RobotModel(armature=cfg.plant.armature)
    oc, t, q = log["obstacle_clearance"], log["t"], log["q"]
    k_bar = int(np.argmin(oc[:, 0]))
    for k in sorted({0, k_bar, len(t) // 3, len(t) - 1}):
        caps = robot.update(q[k], np.zeros(7)).capsules  # the logged q: the state the physics step started from
        truth = scene.truth(float(t[k]))
        bar = capsule_capsule(caps.A, caps.B, caps.radius, truth.capsule_A, truth.capsule_B, truth.capsule_radii)
        box = capsule_box(caps.A, caps.B, caps.radius, truth.box_centers, truth.box_rotations, truth.box_half_extents)
        assert abs(oc[k, 0] - bar.distance.min()) < 1e-6, f"bar at t = {t[k]:.3f} s"
        assert abs(oc[k, 1] - box.distance.min()) < 1e-6, f"box at t = {t[k]:.3f} s"
        ref = np.minimum(bar.distance[:, 0], box.distance[:, 0])
        np.testing.assert_allclose(log["true_clearance"][k], ref, atol=1e-6)


def test_the_video_shows_the_bar_and_the_box(example_run):
    """Frames of the example's video: the bar's middle and the box's centre project inside every frame (the
    camera model of :func:`pliant.sim.camera.project`), and where a ray from the camera reaches them first their
    pixel has the perceived-obstacle colour."""
    import mujoco

    from pliant.scenarios.build import build
    from pliant.sim import video
    from pliant.sim.camera import camera_pose, project
    from pliant.sim.cell import SEEN_RGBA

    _, _, log, cfg = example_run
    setup = build(cfg)
    model, w, h = setup.model, 320, 240
    ticks = np.searchsorted(log["t"], [1.0, 3.0, 4.5])
    frames, cam = video.render_log_frames(model, log, ticks, width=w, height=h)
    pose = camera_pose(model, mujoco.MjData(model), cam)
    scene = ObstacleScene([make_track(o) for o in cfg.obstacles])
    target = np.asarray(SEEN_RGBA[:3]) * 255.0
    coloured = 0
    for frame, k in zip(frames, ticks, strict=True):
        truth = scene.truth(float(log["t"][k]))
        points = np.vstack([(truth.capsule_A + truth.capsule_B) / 2.0, truth.box_centers])
        u, v, depth = project(pose, points, w, h)
        assert ((u >= 0) & (u < w) & (v >= 0) & (v < h) & (depth > 0)).all(), f"outside at t = {log['t'][k]}"
        data = mujoco.MjData(model)
        setter, restore = video.pose_setter(model, log)
        setter(int(k), data)
        mujoco.mj_forward(model, data)
        restore()
        for point, uu, vv in zip(points, u, v, strict=True):
            ray = (point - pose.pos) / np.linalg.norm(point - pose.pos)
            geom = np.array([-1], dtype=np.int32)
            mujoco.mj_ray(model, data, pose.pos, ray, np.array([1, 1, 1, 0, 0, 0], np.uint8), 1, -1, geom)
            if geom[0] < 0 or model.body(int(model.geom_bodyid[geom[0]])).name not in ("bar", "fixture"):
                continue  # the robot is in front of it in this frame
            px = frame[round(vv), round(uu)].astype(float)
            hue = np.argmax(px) == np.argmax(target) and px.max() - px.min() > 40
            assert hue, f"t = {log['t'][k]}: pixel {px} at the obstacle is not the perceived colour {target}"
            coloured += 1
    assert coloured >= len(ticks), "the bar and the box were hidden in most frames"
    assert np.abs(frames[0].astype(int) - frames[-1]).mean() > 1.0
