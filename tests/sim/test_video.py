"""Offscreen rendering to MP4: frame count, readable file, frames that follow the logged motion."""

from __future__ import annotations

import imageio.v2 as imageio
import numpy as np
import pytest

from pliant.errors import ConfigError, ShapeError
from pliant.sim import video
from pliant.sim.log import RunLog
from pliant.sim.scene import SceneBuilder

W, H = 160, 120


@pytest.fixture(scope="module")
def model():
    b = SceneBuilder()
    b.add_virtual_sphere("ball", 0.12, rgba=(0.1, 0.3, 1.0, 1.0))
    b.add_compliant_sphere("hand", 0.05, mass=1.0, stiffness=1000.0)
    b.spec.compiler.discardvisual = False  # the URDF import drops contact-free (virtual) geoms otherwise
    return b.compile()


def _frames(path):
    reader = imageio.get_reader(path, "ffmpeg")
    try:
        return np.stack([f for f in reader.iter_data()])  # len(reader) is inf: no list()
    finally:
        reader.close()


def _log(duration: float, dt: float = 0.002) -> RunLog:
    n = round(duration / dt)
    log = RunLog.allocate(n, {"obstacle_centers": (2, 3), "obstacle_radii": (2,)})
    log.length = n
    t = np.arange(n) * dt
    log.channels["t"][:] = t
    q = np.tile([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0], (n, 1))
    q[:, 0] = 1.5 * t  # swing joint 1
    log.channels["q"][:] = q
    centres = log.channels["obstacle_centers"]
    centres[:, 0] = [0.6, -0.4, 0.5]
    centres[:, 0, 1] += 0.5 * t
    centres[:, 1] = [0.4, 0.4, 0.3]
    log.channels["obstacle_radii"][:] = [0.12, 0.05]
    log.meta["obstacle_names"] = ["ball", "hand"]
    return log


def test_frame_ticks_zero_order_hold():
    t = np.arange(1000) * 0.001
    ticks = video.frame_ticks(t, 30.0)
    assert len(ticks) == 30
    np.testing.assert_array_equal(ticks, np.floor(np.arange(30) / 30 / 0.001 + 1e-9).astype(int))


def test_replay_log_frame_count_and_motion(model, tmp_path):
    log = _log(1.5)
    size0, samples0 = model.geom_size.copy(), model.vis.quality.offsamples
    out = video.replay_log(model, log, tmp_path / "run.mp4", fps=20, width=W, height=H, progress=False)
    frames = _frames(out)
    assert frames.shape == (30, H, W, 3)  # 1.5 s at 20 fps
    # the arm swings: consecutive frames differ and the last is far from the first
    assert np.abs(frames[-1].astype(int) - frames[0]).mean() > 2.0
    assert all(np.any(frames[i] != frames[i + 1]) for i in range(0, 29, 5))
    np.testing.assert_array_equal(model.geom_size, size0)
    assert model.vis.quality.offsamples == samples0


def test_obstacle_radius_is_drawn(model, tmp_path):
    log = _log(0.2)
    log.channels["q"][:, 0] = 0.0
    small = _frames(video.replay_log(model, log, tmp_path / "a.mp4", fps=10, width=W, height=H, progress=False))
    log.channels["obstacle_radii"][:, 0] = 0.3
    big = _frames(video.replay_log(model, log, tmp_path / "b.mp4", fps=10, width=W, height=H, progress=False))
    blue = lambda f: ((f[..., 2].astype(int) - f[..., 0]) > 60).sum()  # noqa: E731
    assert blue(big[0]) > 2 * blue(small[0]) > 0


def test_render_video_from_qpos_and_mocap(model, tmp_path):
    n = 12
    qpos = np.tile(model.qpos0, (n, 1))
    mocap = np.zeros((n, model.nmocap, 3))
    mocap[:, 0] = np.linspace([0.6, -0.8, 0.5], [0.6, 0.8, 0.5], n)  # only the ball moves
    mocap[:, 1] = [0.0, 0.0, -10.0]
    frames = _frames(
        video.render_video(model, qpos, tmp_path / "v.mp4", mocap_pos=mocap, fps=30, width=W, height=H, progress=False)
    )
    assert len(frames) == n
    assert np.abs(frames[0].astype(int) - frames[-1]).max() > 100


def test_render_video_rejects_bad_input(model, tmp_path):
    with pytest.raises(ConfigError, match="even"):
        video.render_video(model, np.tile(model.qpos0, (2, 1)), tmp_path / "x.mp4", width=161, height=H)
    with pytest.raises(ConfigError, match="n_frames"):
        video.render_video(model, lambda i, d: None, tmp_path / "x.mp4", width=W, height=H)
    with pytest.raises(ShapeError, match="qpos"):
        video.render_video(model, np.zeros((3, model.nq + 1)), tmp_path / "x.mp4", width=W, height=H)
    with pytest.raises(ConfigError, match="camera"):
        video.render_video(model, np.tile(model.qpos0, (2, 1)), tmp_path / "x.mp4", width=W, height=H, camera="nope")
