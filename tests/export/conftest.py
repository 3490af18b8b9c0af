"""A short synthetic run log for the export tests: a moving arm (p, Q from its forward kinematics), two spheres
(one undetected), a capsule bar and a box (as the ground truth logs them: one column each, geometry in the config),
clearance and time-scaling channels."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel
from pliant.sim.log import RunLog

DT = 0.001
TICKS = 1001  # 0 .. 1.0 s
TAU0 = 2.5
BOX_YAW = 0.3  # [rad]


def box_rotation() -> np.ndarray:
    c, s = np.cos(BOX_YAW), np.sin(BOX_YAW)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    return RobotModel()


def make_log(robot: RobotModel, ticks: int = TICKS) -> RunLog:
    t = np.arange(ticks) * DT
    log = RunLog.allocate(
        ticks,
        extra={
            "true_clearance": (6,),
            "obstacle_centers": (4, 3),  # ball, hand (spheres), bar (a capsule's mid point), fixture (a box)
            "obstacle_radii": (4,),
        },
    )
    ch = log.channels
    phase = 2 * np.pi * t
    q = Q_START[None] + 0.3 * np.sin(phase[:, None] * np.arange(1, 8)[None] / 3.0)
    ch["t"][:] = t
    ch["q"][:] = q
    ch["dq"][:] = np.gradient(q, DT, axis=0)
    ch["tau_cmd"][:] = 10.0 * np.cos(phase[:, None] + np.arange(7))
    for k in range(ticks):
        kin = robot.update(q[k], np.zeros(7))
        ch["p"][k], ch["Q"][k] = kin.p, kin.Q
    ch["y"][:] = ch["p"] + np.array([0.01, -0.02, 0.005]) * np.sin(phase)[:, None]
    ch["Q_d"][:] = ch["Q"][::-1]  # some other unit quaternions
    ch["e_p"][:] = ch["y"] - ch["p"]
    ch["time_scale"][:] = TAU0 * (1.0 + 4.0 * np.sin(phase / 2) ** 2)
    ch["d_min"][:] = 0.2 + 0.1 * np.cos(phase)
    ch["true_clearance"][:] = 0.15 + 0.05 * np.sin(phase[:, None] + np.arange(6))
    ch["true_clearance"][10:20, :] = np.nan  # a gap: not exported for those ticks
    ch["obstacle_centers"][:, 0] = np.array([0.5, 0.2, 0.4]) + np.outer(np.sin(phase), [0.0, 0.0, 0.3])
    ch["obstacle_centers"][:, 1] = np.array([0.4, -0.3, 0.6]) + np.outer(t, [0.1, 0.0, 0.0])
    ch["obstacle_centers"][:, 2] = [0.3, 0.0, 0.2]
    ch["obstacle_centers"][:, 3] = np.array([0.6, 0.0, 0.05]) + np.outer(t, [0.0, 0.2, 0.0])
    ch["obstacle_radii"][:] = [0.1, 0.05, 0.02, np.nan]
    log.length = ticks
    log.finish()
    log.meta.update(
        scenario="synthetic",
        tau0=[TAU0],
        obstacle_names=["ball", "hand", "bar", "fixture"],
        obstacle_detected=[True, False, True, True],
        obstacle_shapes=["sphere", "sphere", "capsule", "box"],
    )
    log.config = {
        "obstacles": [
            {"name": "ball", "shape": "sphere", "radius": 0.1},
            {"name": "hand", "shape": "sphere", "radius": 0.05, "detected": False},
            {"name": "bar", "shape": "capsule", "radius": 0.02, "length": 0.8, "axis": [0.0, 2.0, 0.0]},
            {"name": "fixture", "shape": "box", "size": [0.2, 0.1, 0.1], "rpy": [0.0, 0.0, BOX_YAW]},
        ]
    }
    log.static["demo_p"] = ch["p"][::50].copy()
    return log


@pytest.fixture(scope="session")
def synthetic_log(robot: RobotModel) -> RunLog:
    return make_log(robot)


@pytest.fixture(scope="session")
def log_file(synthetic_log: RunLog, tmp_path_factory: pytest.TempPathFactory):
    return synthetic_log.save(tmp_path_factory.mktemp("export") / "log.h5")


@pytest.fixture(scope="session")
def truth(synthetic_log: RunLog) -> dict[str, np.ndarray]:
    """What the exports must draw, per tick, written out from the synthetic log's construction."""
    c, r = synthetic_log["obstacle_centers"], synthetic_log["obstacle_radii"]
    half = np.array([0.0, 0.4, 0.0])
    return {
        "sphere_centers": c[:, :2],
        "sphere_radii": r[:, :2],
        "capsule_A": c[:, 2] - half,
        "capsule_B": c[:, 2] + half,
        "capsule_radius": r[:, 2],
        "box_center": c[:, 3],
        "box_rotation": box_rotation(),
        "box_half_extents": np.array([0.1, 0.05, 0.05]),
    }
