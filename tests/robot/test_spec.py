"""Bad robot descriptions: each is a ModelError that says what was expected and lists what exists (issue 11)."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from pliant.errors import ModelError
from pliant.robot.description import RobotDescription, default_urdf_path
from pliant.robot.model import RobotModel
from pliant.robot.spec import load_robot_spec, resolve_robot, shipped_robot_path


def _robot(tmp_path: Path, edit: dict[str, Any] | None = None, urdf_text: str | None = None) -> Path:
    """A copy of the iiwa14's URDF and YAML in ``tmp_path`` with the YAML's keys replaced by ``edit``."""
    urdf = tmp_path / "arm.urdf"
    if urdf_text is None:
        shutil.copy(default_urdf_path(), urdf)
    else:
        urdf.write_text(urdf_text)
    data = yaml.safe_load(shipped_robot_path("iiwa14").read_text())
    data.update({"urdf": "arm.urdf", **(edit or {})})
    path = tmp_path / "arm.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_copy_loads_like_the_shipped_robot(tmp_path):
    d = RobotDescription.load(_robot(tmp_path))
    ref = RobotDescription.load()
    np.testing.assert_array_equal(d.effort_limit, ref.effort_limit)
    assert [c.name for c in d.capsules] == [c.name for c in ref.capsules]
    # a URDF path finds its YAML beside it
    assert RobotDescription.load(tmp_path / "arm.urdf").joint_names == ref.joint_names


def test_wrong_flange_frame_lists_the_links(tmp_path):
    with pytest.raises(ModelError, match=r"flange_frame 'tool0' is not a frame.*iiwa_link_7"):
        RobotDescription.load(_robot(tmp_path, {"flange_frame": "tool0"}))


def test_flange_must_be_on_the_last_link(tmp_path):
    with pytest.raises(ModelError, match="flange_frame 'iiwa_link_5': expected a frame on the last link"):
        RobotDescription.load(_robot(tmp_path, {"flange_frame": "iiwa_link_5"}))


def test_wrong_base_and_elbow_frames(tmp_path):
    with pytest.raises(ModelError, match="base_frame 'iiwa_link_3': expected fixed to the base"):
        RobotDescription.load(_robot(tmp_path, {"base_frame": "iiwa_link_3"}))
    with pytest.raises(ModelError, match="elbow_link 'elbow' is not a frame"):
        RobotDescription.load(_robot(tmp_path, {"elbow_link": "elbow"}))


def test_capsule_on_a_missing_link_lists_the_links(tmp_path):
    caps = yaml.safe_load(shipped_robot_path("iiwa14").read_text())["capsules"]
    caps[2]["link"] = "iiwa_link_42"
    with pytest.raises(ModelError, match=r"capsule C3: link 'iiwa_link_42' is not a frame.*iiwa_link_4"):
        RobotDescription.load(_robot(tmp_path, {"capsules": caps}))


def test_capsule_on_the_base_is_rejected(tmp_path):
    caps = yaml.safe_load(shipped_robot_path("iiwa14").read_text())["capsules"]
    caps[0]["link"] = "iiwa_link_0"
    with pytest.raises(ModelError, match="capsule C1: link 'iiwa_link_0': expected a moving link"):
        RobotDescription.load(_robot(tmp_path, {"capsules": caps}))


def test_capsule_by_frames_equals_the_endpoints(tmp_path):
    caps = yaml.safe_load(shipped_robot_path("iiwa14").read_text())["capsules"]
    caps[1] = {"name": "C2", "link": "iiwa_link_3", "frames": ["iiwa_link_3", "iiwa_link_4"], "radius": 0.12}
    d = RobotDescription.load(_robot(tmp_path, {"capsules": caps}))
    ref = RobotDescription.load()
    np.testing.assert_allclose(d.capsules[1].b, ref.capsules[1].b, atol=1e-12)
    np.testing.assert_allclose(d.capsules[1].a, ref.capsules[1].a, atol=1e-12)


def test_capsule_frame_off_the_link_is_rejected(tmp_path):
    caps = yaml.safe_load(shipped_robot_path("iiwa14").read_text())["capsules"]
    caps[1] = {"name": "C2", "link": "iiwa_link_3", "frames": ["iiwa_link_3", "iiwa_link_6"], "radius": 0.12}
    with pytest.raises(ModelError, match="frame 'iiwa_link_6' is not on link 'iiwa_link_3'"):
        RobotDescription.load(_robot(tmp_path, {"capsules": caps}))


def test_a_urdf_with_six_joints_is_rejected(tmp_path):
    text = default_urdf_path().read_text()
    # make joint 7 fixed: 6 revolute joints remain
    text = text.replace('<joint name="iiwa_joint_7" type="revolute">', '<joint name="iiwa_joint_7" type="fixed">')
    with pytest.raises(ModelError, match=r"expected 7 revolute joints, found 6 \['iiwa_joint_1'"):
        RobotDescription.load(_robot(tmp_path, urdf_text=text))


def test_a_joint_about_another_axis_is_rejected(tmp_path):
    text = default_urdf_path().read_text()
    head, tail = text.split('<joint name="iiwa_joint_3"', 1)
    tail = tail.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 1 0"/>', 1)
    with pytest.raises(ModelError, match="joint iiwa_joint_3: expected a revolute joint about its frame's z axis"):
        RobotDescription.load(_robot(tmp_path, urdf_text=head + '<joint name="iiwa_joint_3"' + tail))


def test_missing_yaml_beside_a_urdf(tmp_path):
    shutil.copy(default_urdf_path(), tmp_path / "lonely.urdf")
    with pytest.raises(ModelError, match="expected a robot description YAML beside the URDF"):
        RobotDescription.load(tmp_path / "lonely.urdf")


def test_unknown_robot_name():
    with pytest.raises(ModelError, match=r"unknown robot 'ur5': expected one of \['iiwa14', 'fr3'\]"):
        resolve_robot("ur5")


def test_schema_errors_name_the_field(tmp_path):
    with pytest.raises(ModelError, match=r"capsules\.0\.radius: Input should be greater than 0"):
        caps = yaml.safe_load(shipped_robot_path("iiwa14").read_text())["capsules"]
        caps[0]["radius"] = -0.1
        load_robot_spec(_robot(tmp_path, {"capsules": caps}))
    with pytest.raises(ModelError, match="flange: Extra inputs are not permitted"):
        load_robot_spec(_robot(tmp_path, {"flange": "x"}))
    with pytest.raises(ModelError, match=r"self_collision_pairs name unknown capsules \['C9'\]"):
        load_robot_spec(_robot(tmp_path, {"self_collision_pairs": [["C1", "C9"]]}))
    with pytest.raises(ModelError, match="URDF not found"):
        load_robot_spec(_robot(tmp_path, {"urdf": "missing.urdf"}))


def test_start_q_outside_the_limits_and_wrong_armature(tmp_path):
    inside = r"start_q: expected a configuration inside the URDF limits, \['iiwa_joint_4'\]"
    with pytest.raises(ModelError, match=inside):
        RobotDescription.load(_robot(tmp_path, {"start_q": [0, 0.6, 0, -2.5, 0, 1.0, 0]}))
    with pytest.raises(ModelError, match="armature: expected 7 finite values"):
        RobotDescription.load(_robot(tmp_path, {"armature": [0.1, 0.1]}))


def test_a_turned_flange_frame_turns_the_controlled_orientation(tmp_path):
    text = (
        default_urdf_path()
        .read_text()
        .replace('<origin xyz="0 0 0.045" rpy="0 0 0"/>', '<origin xyz="0 0 0.045" rpy="0 0 0.7853981633974483"/>')
    )
    model = RobotModel(_robot(tmp_path, urdf_text=text))
    q = np.array([0.3, 0.5, -0.2, -1.2, 0.4, 0.9, 0.1])
    kin = model.update(q, np.zeros(7))
    p, R, J = model.reference_flange(q)
    np.testing.assert_allclose(kin.R, R, atol=1e-12)
    np.testing.assert_allclose(kin.p, p, atol=1e-12)
    np.testing.assert_allclose(kin.J, J, atol=1e-12)
