"""Video frames of the four scenarios show the cell: every obstacle inside the image, in its colour, the robot
in its colours, the frames differ; in S4 the worker's spheres, the chassis, the belt and the boards are in view.

The logs are synthetic and cheap: each scenario's scene is posed at a few times (the true obstacles from the
scenario's world, the robot swinging about its start pose) and measured by the ground truth, as the closed
loop would; the frames are rendered at 320x240. Pixel positions come from the camera model
(:func:`pliant.sim.camera.project`): a world point's projection with the rendered camera's pose and fovy.
"""

from __future__ import annotations

import colorsys
import itertools

import matplotlib.colors
import mujoco
import numpy as np
import pytest

from pliant.errors import ConfigError
from pliant.scenarios import registry
from pliant.scenarios.build import ScenarioSetup, build
from pliant.sim import video
from pliant.sim.camera import camera_pose, project
from pliant.sim.cell import SEEN_RGBA, UNSEEN_RGBA
from pliant.sim.furniture import FIXTURE_PREFIX
from pliant.sim.log import RunLog
from pliant.sim.loop import store
from pliant.sim.scene import ROBOT_RGBA

W, H = 320, 240
SCENARIOS = ("s1_three_spheres", "s2_elbow", "s3_push", "s4_assembly")
#: Times [s] at which each scenario's obstacles are near the robot (S1's spheres leave at 7 s, S2's sphere
#: passes between 8 and 18 s, S3's hand presses from 7.6 s, S4's worker reaches from 3 s on).
TIMES = {
    "s1_three_spheres": (1.0, 3.0, 5.0),
    "s2_elbow": (9.0, 12.0, 15.0),
    "s3_push": (2.0, 8.0, 9.5),
    "s4_assembly": (2.0, 6.0, 12.0),
}


def _synthetic_log(setup: ScenarioSetup, times: tuple[float, ...]) -> RunLog:
    """The scene at ``times``: true obstacles and chassis placed, the robot at its start pose turned towards the
    obstacles near it and swinging by 0.3 rad per sample, measured by the ground truth (pose channels included)."""
    from pliant.scenarios.runner import scenario_world

    cfg, gt, plant = setup.config, setup.ground_truth, setup.plant
    world = scenario_world(setup)
    setup.scene.reset()
    log = RunLog.allocate(len(times), gt.channels)
    for k, t in enumerate(times):
        sample = world(t)
        c = sample.truth.sphere_centers
        c = c[np.linalg.norm(c, axis=1) < video.FRAME_RANGE].mean(axis=0)
        q = np.array(cfg.start_q, dtype=float)
        q[0] = np.arctan2(c[1], c[0]) - 0.3 + 0.3 * k
        q[3] += 0.2 * k
        plant.reset(q)
        gt.place(plant, sample.truth.sphere_centers, sample.boxes)
        mujoco.mj_forward(plant.model, plant.data)
        store(log, k, gt.measure(plant, sample.truth))
        log.channels["t"][k] = t
        log.channels["q"][k] = q
        log.channels["time_scale"][k] = 1.0 + k
        log.channels["dmp_index"][k] = 0
        log.length = k + 1
    log.finish()
    log.meta.update(
        scenario=cfg.name,
        obstacle_names=list(setup.scene.sphere_names),
        mocap_bodies=list(gt.mocap_body_names),
        dmp_timing={"tau0": [1.0]},
    )
    return log


def _hue(rgb) -> float:
    return colorsys.rgb_to_hsv(*(np.asarray(rgb, dtype=float)[:3] / 255.0))[0] * 360.0


def _hue_distance(a: float, b: float) -> float:
    d = abs(a - b) % 360.0
    return min(d, 360.0 - d)


def _colour_near(frame, u: float, v: float, rgba, radius: int = 2, tol: float = 25.0) -> bool:
    """Whether a pixel within ``radius`` of (u, v) has the hue of ``rgba`` (saturated, not grey)."""
    target = _hue(np.asarray(rgba[:3]) * 255.0)
    r0, c0 = round(v), round(u)
    for r in range(max(r0 - radius, 0), min(r0 + radius + 1, frame.shape[0])):
        for c in range(max(c0 - radius, 0), min(c0 + radius + 1, frame.shape[1])):
            px = frame[r, c].astype(float)
            if px.max() - px.min() > 40 and _hue_distance(_hue(px), target) < tol:
                return True
    return False


@pytest.fixture(scope="module", params=SCENARIOS)
def rendered(request):
    setup = build(registry.load(request.param))
    log = _synthetic_log(setup, TIMES[request.param])
    frames, cam = video.render_log_frames(setup.model, log, np.arange(log.length), width=W, height=H)
    return request.param, setup, log, frames, cam


def _posed(setup: ScenarioSetup, log: RunLog, k: int) -> mujoco.MjData:
    setter, restore = video.pose_setter(setup.model, log)
    data = mujoco.MjData(setup.model)
    setter(k, data)
    mujoco.mj_forward(setup.model, data)
    restore()
    return data


def _first_hit(model: mujoco.MjModel, data: mujoco.MjData, origin, point) -> tuple[int, float]:
    """The geom a ray from ``origin`` towards ``point`` hits first among drawn groups 0-2, and its distance [m]."""
    direction = np.asarray(point, dtype=float) - origin
    geomid = np.array([-1], dtype=np.int32)
    groups = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)
    dist = mujoco.mj_ray(model, data, origin, direction / np.linalg.norm(direction), groups, 1, -1, geomid)
    return int(geomid[0]), float(dist)


def _in_image(u, v, depth) -> np.ndarray:
    return (u >= 0) & (u < W) & (v >= 0) & (v < H) & (depth > 0)


def test_every_obstacle_is_inside_the_image_in_its_colour(rendered):
    name, setup, log, frames, cam = rendered
    model = setup.model
    pose = camera_pose(model, mujoco.MjData(model), cam)
    seen = np.asarray(setup.scene.detected_spheres, dtype=bool)
    sampled = 0
    for k in range(log.length):
        centres = log["obstacle_centers"][k]
        near = np.linalg.norm(centres, axis=1) < video.FRAME_RANGE  # not parked away
        assert near.any(), f"{name}: no obstacle near the robot at t = {log['t'][k]}"
        u, v, depth = project(pose, centres[near], W, H)
        inside = _in_image(u, v, depth)
        assert inside.all(), f"{name} t={log['t'][k]}: obstacle centres outside the image at {np.c_[u, v][~inside]}"
        data = _posed(setup, log, k)
        for i, uu, vv in zip(np.flatnonzero(near), u, v, strict=True):
            geom, _ = _first_hit(model, data, pose.pos, centres[i])
            body = model.body(int(model.geom_bodyid[geom])).name if geom >= 0 else ""
            if body.replace("_anchor", "") != setup.scene.sphere_names[i].replace("/", "_"):
                continue  # hidden behind the robot or another obstacle here: its pixel shows that one
            rgba = SEEN_RGBA if seen[i] else UNSEEN_RGBA
            assert _colour_near(frames[k], uu, vv, rgba), f"{name}: {setup.scene.sphere_names[i]} not in its colour"
            sampled += 1
    assert sampled >= log.length, f"{name}: fewer visible obstacles ({sampled}) than frames"


def test_robot_is_drawn_in_its_colours(rendered):
    name, setup, log, frames, cam = rendered
    model = setup.model
    pose = camera_pose(model, mujoco.MjData(model), cam)
    for k in range(log.length):
        data = _posed(setup, log, k)
        hits = 0
        for j in range(1, 6):  # the middle of each orange link body (link 6 and 7 are mostly housing)
            link = f"iiwa_link_{j}"
            b, child = model.body(link).id, model.body(f"iiwa_link_{j + 1}").id
            mid = (data.xpos[b] + data.xpos[child]) / 2.0
            geom, _ = _first_hit(model, data, pose.pos, mid)
            if geom < 0 or model.geom_bodyid[geom] != b or not np.allclose(model.geom_rgba[geom], ROBOT_RGBA):
                continue  # an obstacle or a joint housing in front of it
            (u,), (v,), _ = project(pose, mid[None], W, H)
            assert _colour_near(frames[k], u, v, ROBOT_RGBA, tol=15.0), f"{name} t={log['t'][k]}: {link} not orange"
            hits += 1
        assert hits >= 1, f"{name} t={log['t'][k]}: the robot's arm is hidden in every sample"


def test_frames_differ(rendered):
    name, _, _, frames, _ = rendered
    for a, b in itertools.pairwise(frames):
        assert np.abs(a.astype(int) - b).mean() > 1.0, f"{name}: consecutive frames look the same"


def test_robot_fills_a_fair_part_of_the_frame(rendered):
    """The fitted camera frames the cell: the box around the robot's orange pixels covers at least 5 % of every
    frame (the old fixed far camera ``overview``: 2 % in S4, 4.6 % in S1; the fitted one 6-10 %)."""
    name, _, _, frames, _ = rendered
    target = _hue(np.asarray(ROBOT_RGBA[:3]) * 255.0)
    for k, f in enumerate(frames):
        hsv = matplotlib.colors.rgb_to_hsv(f / 255.0)
        orange = (np.abs(hsv[..., 0] * 360.0 - target) < 15.0) & (hsv[..., 1] > 0.6) & (hsv[..., 2] > 0.3)
        rows, cols = np.flatnonzero(orange.any(axis=1)), np.flatnonzero(orange.any(axis=0))
        assert len(rows), f"{name} frame {k}: no robot pixel"
        box = (rows[-1] - rows[0]) * (cols[-1] - cols[0]) / (W * H)
        assert box >= 0.05, f"{name} frame {k}: the robot's box covers {box:.1%} of the frame"


def test_s4_worker_chassis_belt_and_boards_are_in_the_frames(rendered):
    name, setup, log, frames, cam = rendered
    if name != "s4_assembly":
        pytest.skip("S4 only")
    model = setup.model
    pose = camera_pose(model, mujoco.MjData(model), cam)
    human = [i for i, n in enumerate(setup.scene.sphere_names) if n.startswith("human/")]
    assert len(human) == 17
    fixtures = [model.geom(g).name for g in range(model.ngeom) if model.geom(g).name.startswith(FIXTURE_PREFIX)]
    boards = [n for n in fixtures if "board_" in n and "pedestal" not in n]
    assert len(boards) == 2 and any(n.endswith("belt") for n in fixtures)
    chassis = model.body("chassis").id
    for k in range(log.length):
        data = _posed(setup, log, k)
        u, v, d = project(pose, log["obstacle_centers"][k][human], W, H)
        assert _in_image(u, v, d).all(), f"t={log['t'][k]}: worker spheres outside the image"
        # the chassis rides the belt: where the log put it, drawn in its grey
        np.testing.assert_allclose(data.xpos[chassis], log["mocap_pos"][k][model.body_mocapid[chassis]])
        for geom_name in [*boards, FIXTURE_PREFIX + "belt"]:
            g = model.geom(geom_name).id
            (uu,), (vv,), (dd,) = project(pose, data.geom_xpos[g][None], W, H)
            assert _in_image(uu, vv, dd), f"{geom_name} outside the image"
        top = data.geom_xpos[model.body_geomadr[chassis]] + [0.0, 0.0, model.geom_size[model.body_geomadr[chassis], 2]]
        geom, _ = _first_hit(model, data, pose.pos, top)
        (uu,), (vv,), _ = project(pose, top[None], W, H)
        if geom >= 0 and model.geom_bodyid[geom] == chassis:
            px = frames[k][int(vv), int(uu)].astype(int)
            assert px.max() - px.min() < 40 and px.mean() > 60, f"chassis pixel {px} is not grey"
    # the human's head is seen (nothing of the cell stands between it and the camera)
    head = setup.scene.sphere_names.index("human/head")
    (u,), (v,), _ = project(pose, log["obstacle_centers"][-1][head][None], W, H)
    assert _colour_near(frames[-1], u, v, SEEN_RGBA)


def test_a_missing_body_is_an_error(rendered, tmp_path):
    _, setup, log, _, _ = rendered
    legacy = RunLog({k: v for k, v in log.channels.items() if k not in video.POSE_CHANNELS}, meta=dict(log.meta))
    legacy.length = log.length
    # an older log (no pose channels) still replays from obstacle_centers, by obstacle name
    frames, _ = video.render_log_frames(setup.model, legacy, [0], width=W, height=H)
    assert frames.shape == (1, H, W, 3)
    legacy.meta["obstacle_names"] = ["nobody", *legacy.meta["obstacle_names"][1:]]
    with pytest.raises(ConfigError, match="nobody"):
        video.replay_log(setup.model, legacy, tmp_path / "x.mp4", width=W, height=H, progress=False)
    assert not (tmp_path / "x.mp4").exists()
    wrong = RunLog(dict(log.channels), meta={**log.meta, "mocap_bodies": ["other", *log.meta["mocap_bodies"][1:]]})
    wrong.length = log.length
    with pytest.raises(ConfigError, match="mocap_bodies"):
        video.replay_log(setup.model, wrong, tmp_path / "y.mp4", width=W, height=H, progress=False)
