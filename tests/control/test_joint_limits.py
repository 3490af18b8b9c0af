"""Soft joint limits in closed loop: a disturbance that drives a joint toward its stop leaves it inside its limit.

The disturbance is a constant joint torque the controller does not know about (a hand pressing on the arm),
added to the commanded torque during the reach. The soft joint limits (``ControllerParams.joint_limit_margin``,
docs/decisions.md "Soft joint limits") must keep every joint strictly inside its position limit; without them the
same disturbance puts the joint on its mechanical stop.
"""

from __future__ import annotations

import numpy as np
import pytest

from pliant.avoidance.params import AvoidanceParams
from pliant.body.flags import SafetyFlag
from pliant.control.controller import Controller
from pliant.control.params import ControllerParams
from pliant.dmp.params import DMPParams
from pliant.dmp.virtual import VirtualDMP
from pliant.robot.description import Q_START
from pliant.sim.plant import MuJoCoPlant
from pliant.sim.scene import PlantOptions, SceneBuilder

pytestmark = pytest.mark.slow
DURATION = 6.0  # [s] of the 10 s reach
#: (0-based joint, torque [Nm]): joint 4 pressed toward its -120 deg stop; joint 6 toward +120 deg through the
#: self-motion, which only the nullspace damping resists.
DISTURBANCES = {"joint4": (3, -20.0), "joint6": (5, 10.0)}


def _min_margin(robot, demo, workbench, joint: int, torque: float, params: ControllerParams) -> tuple[float, int]:
    """Smallest distance of any joint to its position limit over the run [rad] (< 0: beyond it), and the flags."""
    dt = 0.001
    ctrl = Controller(robot, VirtualDMP.learn(demo, DMPParams()), params, avoidance=AvoidanceParams(), dt=dt)
    plant = MuJoCoPlant(SceneBuilder(PlantOptions()).compile(), dt, robot.description.joint_names)
    plant.reset(Q_START)
    ctrl.reset(plant.read())
    lo, hi = robot.position_limits
    disturbance = np.zeros(robot.dof)
    disturbance[joint] = torque
    margin, flags = np.inf, 0
    for _ in range(round(DURATION / dt)):
        state = plant.read()
        margin = min(margin, float(np.min(np.minimum(state.q - lo, hi - state.q))))
        out = ctrl.step(state, workbench)
        flags |= out.flags
        plant.send(out.tau_cmd + disturbance)
    return margin, flags


@pytest.mark.parametrize("case", list(DISTURBANCES))
def test_soft_limits_keep_a_pressed_joint_inside_its_limit(robot, reaching_demo, workbench, case):
    margin, flags = _min_margin(robot, reaching_demo, workbench, *DISTURBANCES[case], ControllerParams())
    assert margin > 0.0
    assert not flags & SafetyFlag.FAULT


@pytest.mark.parametrize("case", list(DISTURBANCES))
def test_without_soft_limits_the_disturbance_reaches_the_stop(robot, reaching_demo, workbench, case):
    """The input check of the test above: the disturbance does drive the joint onto its stop."""
    margin, _ = _min_margin(
        robot, reaching_demo, workbench, *DISTURBANCES[case], ControllerParams(joint_limit_margin=0.0)
    )
    assert margin <= 0.0
