"""Tabulated truth: the motion kernels and the scene table repeat the per-tick Python path bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.perception.human import HumanWorker
from pliant.perception.motion import Conveyor, Motion, Park, Sinusoid, Static, Waypoints
from pliant.perception.scene import ObstacleScene, ObstacleTrack
from pliant.perception.tabulate import tabulate_motion, truth_table

FIELDS = (
    "sphere_centers", "sphere_radii", "sphere_velocities", "plane_points", "plane_normals", "plane_influence",
    "capsule_A", "capsule_B", "capsule_radii", "box_centers", "box_rotations", "box_half_extents",
    "capsule_velocities_A", "capsule_velocities_B", "box_velocities",
)  # fmt: skip


def _ticks(n: int, dt: float = 1e-3, t0: float = 0.0) -> np.ndarray:
    """Tick times as a loop sums them (t += dt)."""
    out, t = [], t0
    for _ in range(n):
        out.append(t)
        t += dt
    return np.array(out)


def _motions() -> dict[str, Motion]:
    sin = Sinusoid(a=[0.5, 0.1, 0.2], b=[0.6, -0.3, 0.9], frequency=0.7, phase=0.3)
    way = Waypoints(times=[0.5, 1.0, 2.5, 4.0], points=[[0, 0, 0], [1, 0, 0.5], [1, 1, 0.5], [0.2, 0.4, 1.0]])
    return {
        "static": Static([0.1, 0.2, 0.3]),
        "sinusoid": sin,
        "centered": Sinusoid.centered([0.5, 0.1, 0.4], 0.5, [0, 0, -1], 0.0757576),
        "waypoints": way,
        "conveyor": Conveyor(start=[0, 0, 1], belt_velocity=[0.3, -0.2, 0.0], t_start=1.0, t_stop=3.0),
        "park_jump": Park(sin, after=2.0, to=[5.0, 5.0, 5.0]),
        "park_smooth": Park(way, after=2.0, to=[5.0, -5.0, 5.0], duration=0.8),
        "park_conveyor": Park(Conveyor([0, 0, 0], [0.1, 0, 0]), after=3.0, to=[1, 1, 1], duration=0.5),
    }


@pytest.mark.parametrize("name", list(_motions()))
def test_motion_table_is_the_scalar_path_bit_for_bit(name):
    motion = _motions()[name]
    t = np.concatenate([_ticks(5000), [-1.0, 0.0, 2.0, 2.8, 4.0, 1e3]])
    table = tabulate_motion(motion, t)
    assert table is not None
    p, v = table
    for k, tk in enumerate(t.tolist()):
        pk, vk = motion.state(tk)
        assert np.array_equal(p[k], pk) and np.array_equal(v[k], vk), (name, tk)


def test_unknown_motion_has_no_table():
    class Custom(Static):
        pass

    assert tabulate_motion(Custom([0.0, 0.0, 0.0]), np.zeros(3)) is None
    scene = ObstacleScene([ObstacleTrack("c", Custom([0.0, 0.0, 1.0]), 0.1)])
    assert truth_table(scene, np.zeros(3)) is None


def test_scene_table_is_scene_truth_bit_for_bit():
    m = _motions()
    tracks = [
        ObstacleTrack("s", m["park_smooth"], 0.1),
        ObstacleTrack("cap", m["sinusoid"], 0.05, segment=[0.0, 0.2, 0.0], offset=[0.1, 0.0, 0.0]),
        ObstacleTrack("box", m["conveyor"], 0.0, half_extents=[0.1, 0.2, 0.05], offset=[0.0, 0.0, 0.3]),
        ObstacleTrack("hidden", m["centered"], 0.08, detected=False),
    ]
    human = HumanWorker(start=[1.40, -0.90], work_position=[0.95, -0.30], reach_target=[0.56, -0.32, 1.19])
    scene = ObstacleScene(tracks, human, human_floor=-0.75)
    t = np.concatenate([_ticks(3000, 3e-3), [40.0, 123.456]])  # past the worker's table: its periodic wrap
    table = truth_table(scene, t)
    assert table is not None and len(table) == t.shape[0]
    for k in range(0, t.shape[0], 3):
        a, b = scene.truth(float(t[k])), table.obstacles(k)
        assert a.timestamp == b.timestamp
        for f in FIELDS:
            x, y = getattr(a, f), getattr(b, f)
            assert x.dtype == y.dtype and np.array_equal(x, y), (k, f)
    rows = [table.obstacles(k).sphere_centers for k in range(3)]
    assert not np.shares_memory(rows[0], rows[1])  # each tick its own rows: a held frame keeps its values
