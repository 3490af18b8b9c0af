"""S3 (Figs. 3e, 7, 8): a static obstacle on the path and an undetected hand that pushes the robot."""

from __future__ import annotations

import pytest

from pliant.scenarios import registry

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def s3():
    return registry.run("s3_push", figures=False)


def test_s3_contact_stops_the_dmp(s3):
    assert s3.report["time_scale_ratio_min_while_pressed"] > 10.0


def test_s3_contact_forces_within_iso_limits(s3):
    hand = s3.report["contact"]["hand"]
    assert hand["contact_time_s"] > 1.0  # the hand really pressed on the robot
    assert hand["peak_N"] < 280.0 and hand["transient_limit_N"] == 280.0
    assert hand["steady_N"] < 140.0 and hand["quasi_static_limit_N"] == 140.0


def test_s3_task_resumes_and_reaches_the_goal(s3):
    assert s3.report["resume_delay_s"] is not None and s3.report["resume_delay_s"] < 0.5
    assert s3.report["final_goal_error_m"] < 0.01
    assert s3.report["big_sphere_clearance_m"] > 0.0
