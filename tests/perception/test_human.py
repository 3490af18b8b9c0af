"""The scripted human worker: speed limits, ISO regions, floor, script targets, FD velocities."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.body import iso15066
from pliant.body.iso15066 import BodyRegion
from pliant.errors import ConfigError
from pliant.perception.human import JOINTS, HumanWorker

DT = 1e-3


def worker(**kw):
    args = {"start": (2.6, -1.6), "work_position": (0.95, -0.55), "reach_target": (0.55, -0.2, 0.85)}
    args.update(kw)
    return HumanWorker(**args)


@pytest.fixture(scope="module")
def human():
    return worker()


@pytest.fixture(scope="module")
def grid(human):
    t = np.arange(-0.5, human.timeline["work_start"] + 2.5, DT)
    c, r, v = human.spheres(t)
    return t, c, r, v


def test_about_17_spheres_each_with_an_iso_region(human):
    assert human.n_spheres == 17 and len(set(human.names)) == 17
    table = iso15066.table()
    for name, region in zip(human.names, human.regions, strict=True):
        assert region in table, name
    assert {BodyRegion.HAND, BodyRegion.SKULL_FOREHEAD, BodyRegion.CHEST, BodyRegion.UPPER_ARM} <= set(human.regions)
    assert human.regions[human.sphere_index("hand_r")] is BodyRegion.HAND
    assert human.stiffnesses[human.sphere_index("chest")] == 25000.0
    assert human.effective_masses[human.sphere_index("hand_l")] == 0.6
    assert np.all(human.radii > 0.0)


def test_speeds_measured_by_finite_differences_stay_within_the_limits(human, grid):
    _, c, _, _ = grid
    speed = np.linalg.norm(np.diff(c, axis=0), axis=2).max(axis=0) / DT
    hands = np.array([r is BodyRegion.HAND for r in human.regions])
    assert speed[~hands].max() <= 1.6, dict(zip(human.names, speed.round(3), strict=True))
    assert speed[hands].max() <= 2.0
    # ... and the worker really moves: walking near the peak speed, the hand reaching at ~reach_speed.
    assert speed[human.sphere_index("pelvis")] == pytest.approx(1.0, abs=0.01)
    assert speed[human.sphere_index("hand_r")] > 1.4


def test_velocities_match_central_differences(human, grid):
    t, _, _, v = grid
    h = 1e-6
    cp, _, _ = human.spheres(t + h)
    cm, _, _ = human.spheres(t - h)
    assert np.abs((cp - cm) / (2 * h) - v).max() < 1e-6
    # Scalar and array calls agree.
    c1, _, v1 = human.spheres(float(t[1234]))
    assert np.abs(c1 - grid[1][1234]).max() < 1e-12 and np.abs(v1 - v[1234]).max() < 1e-9


def test_table_matches_the_exact_pose(human, grid):
    t, c, _, v = grid
    ce, ve = human.exact_spheres(t[::7])
    assert np.abs(c[::7] - ce).max() < 1e-7
    assert np.abs(v[::7] - ve).max() < 1e-4


def test_skeleton_and_spheres_stay_above_the_floor(human, grid):
    t, c, r, _ = grid
    joints = human.joints(t[::5])
    assert joints.shape == (t[::5].size, len(JOINTS), 3)
    assert joints[..., 2].min() > 0.0
    assert (c[..., 2] - r).min() > 0.0
    # The stance ankle keeps its height while walking (pelvis drop); the head stays near stature.
    ankle = joints[:, [JOINTS.index("ankle_l"), JOINTS.index("ankle_r")], 2]
    assert ankle.min() == pytest.approx(0.06, abs=1e-9)
    assert 1.45 < joints[:, JOINTS.index("head"), 2].max() < 1.75


def test_script_walks_in_reaches_the_target_and_works(human):
    tl = human.timeline
    pelvis = human.sphere_index("pelvis")
    c0, _, _ = human.spheres(-1.0)
    assert np.allclose(c0[pelvis, :2], (2.6, -1.6))
    c_end, _, _ = human.spheres(tl["walk_end"])
    assert np.allclose(c_end[pelvis, :2], (0.95, -0.55), atol=1e-9)
    hand = human.sphere_index("hand_r")
    c_work, _, v_work = human.spheres(tl["work_start"])
    assert np.abs(c_work[hand] - (0.55, -0.2, 0.85)).max() < 1e-9
    assert np.abs(v_work).max() < 1e-6  # at rest between reach and work
    # Working: the hand oscillates 3 cm peak-to-peak around the target, the body stays put.
    t = tl["work_start"] + np.linspace(0.0, 3.0, 301)
    c, _, _ = human.spheres(t)
    excursion = np.linalg.norm(c[:, hand] - (0.55, -0.2, 0.85), axis=1)
    assert excursion.max() == pytest.approx(0.03, abs=1e-6)
    assert np.ptp(c[:, pelvis], axis=0).max() < 1e-9
    # Arm segments keep their lengths (two-link IK), and the lean is what the target needs.
    j = human.joints(t[:50])
    ua = np.linalg.norm(j[:, JOINTS.index("elbow_r")] - j[:, JOINTS.index("shoulder_r")], axis=1)
    assert np.allclose(ua, 0.30, atol=1e-9)
    assert 0.0 < tl["lean"] < 0.7


def test_close_target_needs_no_lean_and_heading_param():
    h = worker(work_position=(0.8, -0.45), reach_target=(0.55, -0.3, 1.0))
    assert h.timeline["lean"] == 0.0
    h2 = worker(heading=np.pi / 2, reach_target=(0.95, -0.15, 1.1))
    assert h2.spheres(10.0)[0].shape == (17, 3)


@pytest.mark.parametrize(
    "kw",
    [
        {"walk_speed": 1.7},  # body > 1.6 m/s
        {"reach_speed": 2.5},  # hand > 2.0 m/s
        {"walk_speed": -1.0},
        {"reach_pause": -0.1},
        {"work_frequency": 0.0},
        {"arm": "middle"},
        {"stature": 3.0},
        {"reach_target": (3.0, 3.0, 0.8)},  # out of reach
        {"work_direction": (0.0, 0.0, 0.0)},
    ],
)
def test_bad_configurations_raise_config_error(kw):
    with pytest.raises(ConfigError, match=r"expected|reaches|reach"):
        worker(**kw)


def test_unknown_sphere_name_raises(human):
    with pytest.raises(ConfigError, match="expected one of"):
        human.sphere_index("tail")
