"""The implausible-state fault: a finite measured state far outside the joint limits latches a fault at once.

A position beyond a limit by more than ``SafetyParams.state_position_margin`` (0.2 rad) or a speed above
``state_velocity_factor`` (3) times the velocity limit cannot come from a healthy robot (an encoder or a
packet is wrong): the safety layer flags ``STATE_IMPLAUSIBLE``, latches, and the controller holds until reset.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from pliant.body.flags import SafetyFlag
from pliant.control.controller import Controller
from pliant.control.params import SafetyParams
from pliant.control.safety import SafetyLayer
from pliant.control.state import RobotState
from pliant.dmp.params import DMPParams
from pliant.dmp.virtual import VirtualDMP
from pliant.robot.description import Q_START

DT = 0.001
LIMITS = np.array([320.0, 320, 176, 176, 110, 40, 40])  # [Nm]
Q_HI = np.array([2.97, 2.09, 2.97, 2.09, 2.97, 2.09, 3.05])  # [rad]
DQ_MAX = np.array([1.48, 1.48, 1.75, 1.31, 2.27, 2.36, 2.36])  # [rad/s]
IMPLAUSIBLE = SafetyFlag.STATE_IMPLAUSIBLE | SafetyFlag.FAULT


def _layer(**params: Any) -> SafetyLayer:
    return SafetyLayer(SafetyParams(**params), LIMITS, DT, (-Q_HI, Q_HI), DQ_MAX)


def _state(k: int, q: np.ndarray | None = None, dq: np.ndarray | None = None) -> RobotState:
    return RobotState(k * DT, np.zeros(7) if q is None else q, np.zeros(7) if dq is None else dq)


def _beyond(joint: int, side: int, by: float) -> np.ndarray:
    """A configuration with ``joint`` ``by`` [rad] beyond its upper (side +1) or lower (side -1) limit."""
    q = np.zeros(7)
    q[joint] = side * (Q_HI[joint] + by)
    return q


def _check(layer: SafetyLayer, state: RobotState) -> tuple[bool, int]:
    """(the controller may use the state, the flags of the check)."""
    verdict = layer.check_state(state)
    return verdict.state is not None, int(verdict.flags)


@pytest.mark.parametrize("side", [1, -1], ids=["upper", "lower"])
@pytest.mark.parametrize("joint", range(7))
def test_position_beyond_the_margin_latches_until_reset(joint, side):
    layer = _layer()
    assert _check(layer, _state(1)) == (True, 0)
    assert _check(layer, _state(2, q=_beyond(joint, side, 0.19))) == (True, 0)  # inside the 0.2 rad margin
    usable, flags = _check(layer, _state(3, q=_beyond(joint, side, 0.21)))
    assert not usable and flags & IMPLAUSIBLE == IMPLAUSIBLE and layer.fault
    for k in range(4, 20):  # plausible states afterwards do not clear the latch
        usable, flags = _check(layer, _state(k))
        assert not usable and flags & SafetyFlag.FAULT
    layer.reset()
    assert _check(layer, _state(20)) == (True, 0)


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("joint", range(7))
def test_speed_above_three_times_the_limit_latches(joint, sign):
    layer = _layer()
    dq = np.zeros(7)
    dq[joint] = sign * 2.9 * DQ_MAX[joint]
    assert _check(layer, _state(1, dq=dq)) == (True, 0)
    dq[joint] = sign * 3.1 * DQ_MAX[joint]
    usable, flags = _check(layer, _state(2, dq=dq))
    assert not usable and flags & IMPLAUSIBLE == IMPLAUSIBLE and layer.fault


def test_the_margins_are_the_configured_ones():
    layer = _layer(state_position_margin=0.05, state_velocity_factor=1.5)
    assert _check(layer, _state(1, q=_beyond(3, -1, 0.04))) == (True, 0)
    usable, flags = _check(layer, _state(2, q=_beyond(3, -1, 0.06)))
    assert not usable and flags & IMPLAUSIBLE == IMPLAUSIBLE
    layer = _layer(state_position_margin=0.05, state_velocity_factor=1.5)
    assert _check(layer, _state(1, dq=1.4 * DQ_MAX * np.eye(7)[6])) == (True, 0)
    usable, flags = _check(layer, _state(2, dq=1.6 * DQ_MAX * np.eye(7)[6]))
    assert not usable and flags & IMPLAUSIBLE == IMPLAUSIBLE


def test_controller_holds_on_an_implausible_state(robot, reaching_demo):
    """Through Controller.step: the fault latches, the DMP stops, the torque is the finite gravity hold."""
    ctrl = Controller(robot, VirtualDMP.learn(reaching_demo, DMPParams()), dt=DT)
    ctrl.reset(RobotState(0.0, Q_START.copy(), np.zeros(7)))
    assert not ctrl.step(RobotState(DT, Q_START.copy(), np.zeros(7))).faulted
    x_before = ctrl.dmp.reference.x
    q_bad = Q_START.copy()
    q_bad[3] = robot.position_limits[0][3] - 0.3  # joint 4, 0.3 rad below -120 deg
    out = ctrl.step(RobotState(2 * DT, q_bad, np.zeros(7)))
    assert out.faulted and out.flags & SafetyFlag.STATE_IMPLAUSIBLE
    assert np.all(np.isfinite(out.tau_cmd)) and np.all(np.abs(out.tau_cmd) <= robot.effort_limit)
    for k in range(3, 30):  # good states again: still holding, the reference does not move
        out = ctrl.step(RobotState(k * DT, Q_START.copy(), np.zeros(7)))
        assert out.faulted
    assert ctrl.dmp.reference.x == x_before
