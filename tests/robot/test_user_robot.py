"""A user's own robot: a URDF + description YAML written here, with every name changed, runs S1 unchanged (issue 11).

The robot is the iiwa14 with each joint, link and the flange renamed (``arm_*``, flange ``tool0``), so the same
physics must give the same run: any name still hard-coded to the iiwa14 would fail to load or move the flange.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from pliant.robot.description import default_urdf_path
from pliant.robot.model import RobotModel
from pliant.robot.spec import shipped_robot_path
from pliant.scenarios import registry


def _renamed(text: str) -> str:
    return text.replace("iiwa_link_ee", "tool0").replace("iiwa_link_", "arm_link_").replace("iiwa_joint_", "arm_j")


@pytest.fixture(scope="module")
def user_robot(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("my_robot")
    (folder / "my_arm.urdf").write_text(_renamed(default_urdf_path().read_text()).replace("iiwa14", "my_arm"))
    data = yaml.safe_load(_renamed(shipped_robot_path("iiwa14").read_text()))
    data.update(name="my_arm", urdf="my_arm.urdf")
    (folder / "my_arm.yaml").write_text(yaml.safe_dump(data))
    scenario = registry.default_config("s1_three_spheres")
    scenario["robot"] = "my_arm.yaml"  # relative to the scenario file
    (folder / "s1_my_arm.yaml").write_text(yaml.safe_dump(scenario))
    return folder


def test_the_user_robot_loads_with_its_names(user_robot):
    model = RobotModel.from_description(user_robot / "my_arm.yaml")
    assert model.name == "my_arm" and model.description.flange_frame == "tool0"
    assert model.description.joint_names[0] == "arm_j1" and model.description.elbow_link == "arm_link_4"
    q = model.description.start_q
    np.testing.assert_allclose(model.update(q, np.zeros(7)).p, RobotModel().update(q, np.zeros(7)).p, atol=1e-15)


@pytest.mark.slow
def test_s1_runs_on_the_user_robot_as_on_the_iiwa(user_robot):
    mine = registry.run_file(user_robot / "s1_my_arm.yaml", figures=False)
    assert mine.setup.robot.name == "my_arm" and mine.log.meta["joint_names"][0] == "arm_j1"
    assert all(mine.report["passed"].values()), mine.report["passed"]
    short = registry.run("s1_three_spheres", ["duration=1.0"], figures=False)
    n = short.log.length
    np.testing.assert_allclose(mine.log["p"][:n], short.log["p"], atol=1e-12)
    np.testing.assert_allclose(mine.log["elbow"][:n], short.log["elbow"], atol=1e-12)
