"""``pliant view``: the replay in MuJoCo's passive viewer, driven by a stand-in viewer (no display in CI)."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.errors import ConfigError
from pliant.robot.description import RobotDescription
from pliant.sim import viewer
from pliant.sim.cell import SphereBody, build_cell
from pliant.sim.log import RunLog


class FakeViewer:
    """What ``mujoco.viewer.launch_passive`` returns: runs for ``frames`` syncs and records qpos / mocap_pos."""

    def __init__(self, model, data, frames: int) -> None:
        self.data, self.left, self.seen = data, frames, []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def is_running(self) -> bool:
        return self.left > 0

    def lock(self):
        return self

    def sync(self) -> None:
        self.seen.append((self.data.qpos.copy(), self.data.mocap_pos.copy()))
        self.left -= 1


def _log(n: int = 50) -> RunLog:
    log = RunLog.allocate(n)
    log.channels["t"][:] = np.arange(n) * 0.001
    log.channels["q"][:] = np.linspace(0.0, 0.5, n)[:, None]
    centres = np.zeros((n, 2, 3))
    centres[:, 0] = [0.5, 0.1, 0.4]
    centres[:, 1] = [0.3, -0.2, 0.6]
    log.channels["obstacle_centers"] = centres
    log.meta["obstacle_names"] = ["ball", "human/head"]
    log.length = n
    return log.finish()


def test_view_log_shows_the_logged_robot_and_obstacles(monkeypatch):
    import mujoco.viewer

    cell = build_cell([SphereBody("ball", 0.08), SphereBody("human/head", 0.1)])
    made: list[FakeViewer] = []

    def launch_passive(model, data):
        made.append(FakeViewer(model, data, frames=5))
        return made[-1]

    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(mujoco.viewer, "launch_passive", launch_passive)
    monkeypatch.setattr(viewer.time, "sleep", lambda s: None)
    missing = viewer.view_log(cell.model, _log(), tracks={"no_such_body": np.zeros((50, 3))})
    assert missing == ["no_such_body"]
    seen = made[0].seen
    assert len(seen) == 5
    model = cell.model
    qadr = [model.joint(n).qposadr[0] for n in RobotDescription.load().joint_names]
    for qpos, mocap in seen:
        assert np.all(qpos[qadr] >= 0.0) and np.all(qpos[qadr] <= 0.5)
        assert np.allclose(qpos[qadr], qpos[qadr][0])  # one logged tick: all joints share the ramp value
        ball = model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "ball")]
        head = model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "human_head")]
        assert np.allclose(mocap[ball], [0.5, 0.1, 0.4]) and np.allclose(mocap[head], [0.3, -0.2, 0.6])


def test_view_log_needs_a_display(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert not viewer.display_available()
    with pytest.raises(ConfigError, match="no display"):
        viewer.view_log(None, _log())
    monkeypatch.setenv("WAYLAND_DISPLAY", "wayland-0")
    assert viewer.display_available()


def test_tick_at_holds_the_last_tick():
    t = np.array([0.0, 0.1, 0.2])
    assert [viewer._tick_at(t, x) for x in (-1.0, 0.0, 0.15, 0.2, 5.0)] == [0, 0, 1, 2, 2]
