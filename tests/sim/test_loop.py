"""The closed loop passes data one way: the world is a function of time returning values, the sim layer applies
them, the controller gets (state, observation) only, and the log holds what each stage returned."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from pliant.avoidance.params import AvoidanceParams
from pliant.control.controller import Controller
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel
from pliant.sim.cell import SphereBody, build_cell
from pliant.sim.log import CHANNELS
from pliant.sim.loop import WorldSample, run_closed_loop

DT = 0.002
DURATION = 0.3


class _Spy(Controller):
    """A controller that records how the loop called it."""

    calls: list[tuple[int, tuple[str, ...]]]

    def step(self, *args, **kwargs):  # type: ignore[override]
        self.calls.append((len(args), tuple(kwargs)))
        return super().step(*args, **kwargs)


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def _controller(robot):
    kin = robot.update(Q_START, np.zeros(7))
    goal0 = kin.p + np.array([0.0, 0.1, 0.0])
    demo = min_jerk_demo(kin.p, goal0, q0=kin.Q, q_goal=kin.Q, duration=1.0)
    goal_velocity = np.array([0.0, 0.05, 0.0])
    ctrl = _Spy(
        robot, VirtualDMP.learn(demo), avoidance=AvoidanceParams(), dt=DT,
        goals=[lambda t: (goal0 + goal_velocity * t, goal_velocity)],
    )  # fmt: skip
    ctrl.calls = []
    return ctrl, goal0, goal_velocity


def _ball(t):
    return np.array([[0.5, 0.35 + 0.1 * t, 0.5]])


def test_world_values_reach_plant_log_and_controller(robot):
    ctrl, goal0, goal_velocity = _controller(robot)
    cell = build_cell([SphereBody("ball", 0.06)], boxes={"box": [0.05, 0.05, 0.05]})
    plant = cell.make_plant(DT, Q_START)
    ctrl.reset(plant.read())
    push = np.array([0.0, 0.0, -15.0])

    def world(t):
        truth = Obstacles.workbench().with_spheres(_ball(t), [0.06])
        return WorldSample(truth, truth, np.array([[1.0, -0.5, 0.1 + t]]), push if t >= 0.1 else None)

    log = run_closed_loop(ctrl, plant, DURATION, world=world, ground_truth=cell.ground_truth)
    t = log["t"]
    assert log.length == round(DURATION / DT)
    # the controller got (state, observation) and nothing else: the moving goal enters through goals= only
    assert set(ctrl.calls) == {(2, ())}
    np.testing.assert_allclose(log["goal"], goal0 + goal_velocity * t[:, None], atol=1e-12)
    # the ground truth placed the true ball (and the box) and the loop stored what it measured
    np.testing.assert_array_equal(log["obstacle_centers"][:, 0], np.concatenate([_ball(x) for x in t]))
    np.testing.assert_array_equal(plant.data.mocap_pos[plant.mocap_index("ball")], _ball(t[-1])[0])
    np.testing.assert_array_equal(plant.data.mocap_pos[plant.mocap_index("box")], [1.0, -0.5, 0.1 + t[-1]])
    assert np.all(np.isfinite(log["true_clearance"])) and np.all(np.isfinite(log["table_clearance"]))
    # the push is held by the plant during the periods it was given, and logged
    np.testing.assert_array_equal(log["push_force"][t >= 0.1], np.tile(push, (int(np.sum(t >= 0.1)), 1)))
    np.testing.assert_array_equal(log["push_force"][t < 0.1], 0.0)
    assert plant.data.qfrc_applied.any()
    # the avoidance saw the ball (its observation is the one the world returned)
    assert np.all(log["d_min"] < 0.5) and np.all(np.isfinite(log["m"]))


def test_a_push_moves_the_robot(robot):
    """The push of a WorldSample acts on the physics: the flange ends lower than without it."""
    ends = []
    for force in (None, np.array([0.0, 0.0, -40.0])):
        ctrl, _, _ = _controller(robot)
        plant = build_cell([]).make_plant(DT, Q_START)
        ctrl.reset(plant.read())
        sample = WorldSample(Obstacles.workbench(), push=force)
        log = run_closed_loop(ctrl, plant, DURATION, world=lambda t, s=sample: s)
        ends.append(log["p"][-1, 2])
    assert ends[1] < ends[0] - 0.02  # 40 N on a 200 N/m-class compliant robot: centimetres


def test_without_world_or_ground_truth_the_log_has_the_control_channels_only(robot):
    ctrl, _, _ = _controller(robot)
    plant = build_cell([]).make_plant(DT, Q_START)
    ctrl.reset(plant.read())
    log = run_closed_loop(ctrl, plant, 0.05)
    assert set(log.channels) == set(CHANNELS)
    assert np.all(np.isfinite(log["tau_cmd"])) and np.all(log["push_force"] == 0.0)
    assert not plant.data.qfrc_applied.any()


def test_the_loop_has_no_callbacks_into_the_plant_and_no_goal_door():
    params = set(inspect.signature(run_closed_loop).parameters)
    assert {"world", "ground_truth"} <= params
    assert not params & {"on_tick", "record", "goal", "extra_channels"}
