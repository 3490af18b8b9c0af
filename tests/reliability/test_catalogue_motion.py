"""Catalogue #7 (singular configurations), #11 (joint limits), #21 (push and release), #23 (cycle time and jitter)
in closed loop, docs/safety.md §3; the thresholds are the catalogue's (Measurement.limits). #22 (model mismatch) is
asserted by tests/control/test_model_mismatch.py with the catalogue's values; the report measures it again.

Each test asserts the measurement that ``scripts/reliability_report.py`` writes into RELIABILITY.md.
"""

from __future__ import annotations

import pytest

from pliant.control.params import ControllerParams
from pliant.reliability import motion

pytestmark = pytest.mark.slow


def _assert_held(m) -> None:
    assert m.held, f"catalogue #{m.item} {m.case}: {'; '.join(m.failures())} ({m.summary()})"


@pytest.mark.parametrize("offset", motion.SINGULAR_OFFSETS)
def test_singular_configuration_held_5s_without_oscillation(robot, offset):
    """#7: J2 = J4 = J6 = offset: joint-velocity RMS < 0.01 rad/s, torque peak above 2 Hz < 0.5 Nm, finite, no fault."""
    _assert_held(motion.singular_hold(robot, offset))


def test_dmp_passes_through_the_wrist_singularity(robot):
    """#7: a DMP from J6 = +0.25 to -0.25 rad crosses J6 = 0 (< 0.05 rad) and arrives within 1 cm."""
    _assert_held(motion.singular_pass(robot))


@pytest.mark.parametrize("case", motion.LIMIT_CASES)
def test_joints_stay_2deg_inside_and_below_90_percent_of_the_velocity_limit(robot, case):
    """#11: goal outside the workspace (10 s and 4 s), random goals near the limits: q >= 2° inside (measured
    >= 2.9°), |dq| <= 0.9 x limit (measured 0.76, 0.82, 0.60, 0.81 x with the joint-velocity barrier)."""
    q_goal, duration = motion.limit_case_table(robot)[case]
    _assert_held(motion.joint_limits(robot, case, q_goal, duration))


@pytest.mark.parametrize("case", ["outside, 4 s", "near-limits-1"])
def test_without_the_velocity_barrier_the_joints_pass_90_percent(robot, case):
    """The input check of the test above: with ``velocity_limit_onset=0`` (off) the same reaches exceed 0.9 x the
    velocity limit (measured 1.47 x at J4 and 0.99 x at J1), so the barrier is what holds #11."""
    q_goal, duration = motion.limit_case_table(robot)[case]
    m = motion.joint_limits(robot, case, q_goal, duration, ControllerParams(velocity_limit_onset=0.0))
    assert m.values["max_dq_over_limit"] > 0.9
    assert m.values["nonfinite"] == 0.0


def test_push_displaces_f_over_k_pauses_and_release_is_gentle(robot):
    """#21 (paper Fig. 8): 30 N for 2 s: 0.15 m ± 20 %, tau/tau0 >= 10, overshoot < 2 cm, flange <= 0.5 m/s after."""
    _assert_held(motion.push_release(robot))


def test_cycle_time_jitter_and_missed_cycles_keep_the_path(robot):
    """#23: dt = 1, 5 ms and 1, 3, 5 ms with ±0.5 ms jitter and a lost packet per 100: path within 2 mm of the 3 ms run.

    Fails without the controller's measured DMP step (Controller._dmp_dt): 3.9 mm at 3 ms and 4.7 mm at 5 ms.
    """
    rows = motion.cycle_jitter(robot)
    assert len(rows) == len(motion.CYCLE_CASES)
    for m in rows:
        _assert_held(m)
