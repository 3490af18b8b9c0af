"""The shipped URDF against the published iiwa14 figures (docs/algorithm.md §2.1-2.4)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from pliant.errors import ModelError
from pliant.robot.description import RobotDescription, default_urdf_path

SPEC_POSITION_DEG = [170, 120, 170, 120, 170, 120, 175]
SPEC_VELOCITY = [1.4835, 1.4835, 1.7453, 1.3090, 2.2689, 2.3562, 2.3562]
SPEC_EFFORT = [320, 320, 176, 176, 110, 40, 40]
SPEC_MASSES = {
    "iiwa_link_0": 5.0,
    "iiwa_link_1": 5.76,
    "iiwa_link_2": 6.35,
    "iiwa_link_3": 3.5,
    "iiwa_link_4": 3.5,
    "iiwa_link_5": 3.5,
    "iiwa_link_6": 1.8,
    "iiwa_link_7": 1.2,
}


def test_limits_equal_spec():
    d = RobotDescription.load()
    np.testing.assert_allclose(d.position_upper, np.radians(SPEC_POSITION_DEG), atol=1e-12)
    np.testing.assert_allclose(d.position_lower, -np.radians(SPEC_POSITION_DEG), atol=1e-12)
    np.testing.assert_allclose(d.velocity_limit, SPEC_VELOCITY, atol=1e-12)
    np.testing.assert_allclose(d.effort_limit, SPEC_EFFORT, atol=1e-12)


def test_link_masses_equal_spec():
    root = ET.parse(default_urdf_path()).getroot()
    masses = {link.get("name"): float(link.find("inertial/mass").get("value")) for link in root.findall("link")}
    for name, mass in SPEC_MASSES.items():
        assert masses[name] == pytest.approx(mass, abs=1e-12)
    assert sum(SPEC_MASSES[f"iiwa_link_{i}"] for i in range(1, 8)) == pytest.approx(25.61)


def test_capsule_cover_equals_spec():
    d = RobotDescription.load()
    assert [c.link_index for c in d.capsules] == [2, 3, 4, 5, 6, 7]
    np.testing.assert_allclose([c.radius for c in d.capsules], [0.135, 0.12, 0.125, 0.11, 0.115, 0.07])
    np.testing.assert_allclose([c.weight for c in d.capsules], [1, 1, 2, 2, 2, 2])
    lengths = [np.linalg.norm(c.b - c.a) for c in d.capsules]
    np.testing.assert_allclose(lengths, [0.2045, 0.2155, 0.1845, 0.2155, 0.081, 0.045], atol=1e-12)
    np.testing.assert_allclose(d.flange_offset, [0, 0, 0.045])


def test_tool_length_extends_last_capsule():
    d = RobotDescription.load(tool_length=0.1)
    assert math.isclose(float(np.linalg.norm(d.capsules[-1].b)), 0.145)


def test_missing_urdf_raises(tmp_path):
    with pytest.raises(ModelError, match="URDF not found"):
        RobotDescription.load(tmp_path / "nope.urdf")


def test_flange_offset_and_names_come_from_the_description():
    d = RobotDescription.load("iiwa14")
    assert d.flange_frame == "iiwa_link_ee" and d.base_frame == "iiwa_link_0" and d.elbow_link == "iiwa_link_4"
    np.testing.assert_array_equal(d.flange_rotation, np.eye(3))
    np.testing.assert_array_equal(d.start_q, [0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
    np.testing.assert_array_equal(d.armature, np.full(7, 0.1))
    assert d.self_pairs == ((1, 5), (1, 6), (2, 5), (2, 6))
