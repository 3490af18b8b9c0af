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
