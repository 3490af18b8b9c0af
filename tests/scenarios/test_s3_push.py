"""S3 (Figs. 3e, 7, 8): a static obstacle on the path and an undetected hand that pushes the robot."""

from __future__ import annotations

import math

import pytest

from pliant.scenarios import registry

pytestmark = pytest.mark.slow

A_SIG = 100.0  # [1/m], Table I
PUSH_SPEED = 0.15  # the slowest rate at which the hand drives ‖e_p‖ up [m/s] (docs/decisions.md)


@pytest.fixture(scope="module")
def s3():
    return registry.run("s3_push", figures=False)


def test_s3_reference_stops_within_the_eq4_bound_after_the_error_passes_c_sig(s3):
    """eq. (4): tau/tau0 reaches 10 and 100 once ‖e_p‖ is ln 9 / a_sig and ln 99 / a_sig past c_sig."""
    stop = s3.report["stop"]
    assert stop is not None and stop["t_error"] is not None
    assert stop["t_error"] - stop["t_contact"] < 0.5  # the push really builds the error up
    assert stop["delay_10"] <= math.log(9.0) / A_SIG / PUSH_SPEED  # 0.146 s
    assert stop["delay_100"] <= math.log(99.0) / A_SIG / PUSH_SPEED  # 0.306 s


def test_s3_contact_forces_within_iso_limits(s3):
    hand = s3.report["contact"]["hand"]
    assert hand["contact_time_s"] > 1.0  # the hand really pressed on the robot
    assert hand["peak_N"] < 280.0 and hand["transient_limit_N"] == 280.0
    assert hand["steady_N"] < 140.0 and hand["quasi_static_limit_N"] == 140.0


def test_s3_task_resumes_and_reaches_the_goal(s3):
    r = s3.report
    assert r["stop"]["resume_delay"] is not None and r["stop"]["resume_delay"] < 0.5
    assert r["final_goal_error_m"] < 0.01  # max over the last 0.5 s
    assert r["perceived_clearance_m"] >= 0.03  # the static sphere and the workbench
    assert min(r["min_joint_limit_margin_rad"]) >= 0.0
    assert all(r["passed"].values()), r["passed"]


#: MuJoCo solver settings of the body's contact the hand's force must not depend on (issue 13 item 1): solref time
#: constants from 2 dt to 2.5x MuJoCo's default, and a hard and a soft solimp.
SOLVER_RANGE = (
    "plant.contact_solref=[0.002, 1.0]",
    "plant.contact_solref=[0.05, 1.0]",
    "plant.contact_solimp=[0.99, 0.999, 0.0005, 0.5, 2]",
    "plant.contact_solimp=[0.5, 0.9, 0.01, 0.5, 2]",
)


def _hand_peak(*overrides: str) -> float:
    """S3's hand peak [N] over the first push (the run cut at 7.7 s, past the 7.23 s impact)."""
    r = registry.run("s3_push", ["duration=7.7", *overrides], figures=False)
    return float(r.report["contact"]["hand"]["peak_N"])


def test_s3_hand_peak_does_not_depend_on_the_contact_solver():
    """The peak changes by < 10 % over SOLVER_RANGE: the hand's ISO/TS 15066 spring sets it, not MuJoCo's solver
    (with MuJoCo's own contact, body_contact=mujoco, the same range gives 65-136 N)."""
    base = _hand_peak()
    assert 50.0 < base < 280.0  # a real impact, within the hand's transient limit
    for setting in SOLVER_RANGE:
        assert _hand_peak(setting) == pytest.approx(base, rel=0.1), setting
