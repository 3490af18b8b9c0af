"""FrankaDriver's command path without a simulator: what ``send`` hands to libfranka's ``writeOnce``.

The driver's last line of defence (a non-finite or over-limit command never reaches the robot; every command is
rate limited) is held here on any host, with pylibfranka's own ``Torques`` and a recording stand-in for the active
motion. test_franka.py checks the same against franka-sim where the simulator keeps real time.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("pylibfranka", reason='the driver tests need pylibfranka (pip install "pliant[franka]")')

from pliant.control.params import SafetyParams
from pliant.control.safety import SafetyLayer
from pliant.control.state import RobotState
from pliant.drivers.franka import FrankaDriver
from pliant.robot.model import RobotModel

Q = np.array([0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.785])  # franka-sim's start pose [rad]
DQ = np.array([0.02, -0.04, 0.0, 0.01, 0.0, 0.0, 0.06])  # [rad/s]: a hold -d dq within one rate-limit step


class _Motion:
    """The active torque motion: records what ``writeOnce`` received, and the robot then reports applying it
    (``tau_J_d``, which the driver's rate limit also reads)."""

    def __init__(self, state: SimpleNamespace) -> None:
        self.sent: list[np.ndarray] = []
        self.state = state

    def writeOnce(self, torques) -> None:  # libfranka's name
        self.sent.append(np.array(torques.tau_J, dtype=float))
        self.state.tau_J_d = list(torques.tau_J)


@pytest.fixture(scope="module")
def fr3() -> RobotModel:
    return RobotModel("fr3")


def _driver(fr3: RobotModel) -> tuple[FrankaDriver, SafetyLayer, _Motion]:
    safety = SafetyLayer(SafetyParams(), fr3.effort_limit, 0.001, fr3.position_limits, fr3.velocity_limit)
    driver = FrankaDriver("127.0.0.1", fr3, safety=safety)
    driver.franka_state = SimpleNamespace(tau_J_d=[0.0] * 7)
    motion = _Motion(driver.franka_state)
    driver.control = motion  # in a motion, at a state the robot reported
    driver.state = RobotState(0.0, Q.copy(), DQ.copy())
    return driver, safety, motion


@pytest.mark.parametrize(
    ("bad", "why"),
    [(np.full(7, np.nan), "non-finite"), (np.array([0.0, 200.0, 0, 0, 0, 0, 0]), "beyond the joint limits")],
)
def test_a_bad_command_never_reaches_libfranka_and_latches(fr3, bad, why):
    """A NaN or a 200 Nm request (joint 2's limit: 87 Nm) latches both the driver and the safety layer and is
    replaced by the hold ``-d dq``; the PD command that follows is replaced too, until the explicit reset."""
    driver, safety, motion = _driver(fr3)
    driver.send(driver.gravity + bad)
    hold = -driver.hold_damping * DQ
    assert driver.fault and safety.fault and why in driver.fault_reason
    np.testing.assert_allclose(motion.sent[-1], hold, atol=1e-12)
    driver.send(driver.gravity + np.full(7, 2.0))  # a sound command while latched: still the hold
    np.testing.assert_allclose(motion.sent[-1], hold, atol=1e-12)
    assert driver.stats.rejected == 2
    assert all(np.all(np.isfinite(c)) and np.abs(c).max() <= 1.0 for c in motion.sent)


def test_a_sound_command_is_sent_without_gravity_and_a_step_is_rate_limited(fr3):
    """``tau - g(q)`` goes out; a 5 Nm step arrives in steps of at most ``rate_band`` (0.9 Nm) per command, and whole
    within 40 commands."""
    driver, _, motion = _driver(fr3)
    g = driver.gravity
    step = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(40):
        driver.send(g + step, gravity=g)
    sent = np.array(motion.sent)
    assert not driver.fault
    assert np.abs(np.diff(sent, axis=0, prepend=0.0)).max() <= driver.rate_band + 1e-12
    np.testing.assert_allclose(sent[-1], step, atol=1e-12)  # the whole step, after enough commands
    assert driver.stats.rate_limited > 0
