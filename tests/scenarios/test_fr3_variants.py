"""The paper's four scenarios on the Franka FR3 (``configs/<scenario>_fr3.yaml``): the iiwa14's checks and thresholds.

One run per scenario (module-scoped), judged by its report like the iiwa14 versions (test_s1_three_spheres.py etc.).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pliant.scenarios import registry

pytestmark = pytest.mark.slow

A_SIG = 100.0  # [1/m], Table I
PUSH_SPEED = 0.15  # the slowest rate at which the hand drives ‖e_p‖ up [m/s] (docs/decisions.md)
MAX_FLANGE_DEVIATION = 0.03  # S2 "mostly in the nullspace" [m]


def _run(name: str) -> registry.ScenarioResult:
    result = registry.run(name, figures=False)
    assert result.log.meta["robot"] == "fr3"
    return result


@pytest.fixture(scope="module")
def s1():
    return _run("s1_three_spheres_fr3")


@pytest.fixture(scope="module")
def s2():
    return _run("s2_elbow_fr3")


@pytest.fixture(scope="module")
def s3():
    return _run("s3_push_fr3")


@pytest.fixture(scope="module")
def s4():
    return _run("s4_assembly_fr3")


def _common(r: dict) -> None:
    assert min(r["min_joint_limit_margin_rad"]) >= 0.0
    assert not r["mujoco_warnings"] and not r["nan_in_torque"]


def test_fr3_variants_are_registered_with_the_paper_reports():
    for base in ("s1_three_spheres", "s2_elbow", "s3_push", "s4_assembly"):
        assert registry.module(f"{base}_fr3") is registry.module(base)
        assert registry.load(f"{base}_fr3").robot == "fr3"


def test_s1_fr3_clearance_margin_and_goal_held(s1):
    r = s1.report
    assert r["perceived_clearance_m"] >= 0.05  # S1's stated margin at sphere speeds <= 0.5 m/s
    assert r["goal_error_after_deadline_m"] < 0.01  # from 1.5 T to the end of the run
    # the spheres really crossed the reach: each comes within 0.2 m of the arm's capsules
    assert np.nanmin(s1.log["obstacle_clearance"], axis=0).max() < 0.2
    _common(r)
    assert all(r["passed"].values()), r["passed"]


def test_s2_fr3_elbow_clearance_margin_and_goal(s2):
    r = s2.report
    assert r["elbow_clearance_m"] >= 0.03 and r["perceived_clearance_m"] >= 0.03
    assert r["final_goal_error_m"] < 0.01  # max over the last 0.5 s
    # the sphere would sit 5 cm inside the elbow housing without avoidance: the elbow had to move
    assert r["elbow_displacement_max_m"] > 0.2
    _common(r)
    passed = {k: v for k, v in r["passed"].items() if k != "flange_mostly_still"}
    assert all(passed.values()), passed


@pytest.mark.xfail(
    strict=True,
    reason="default k_v = tau0, as on the iiwa14 (test_s2_elbow.py): the FR3's flange leaves its obstacle-free path "
    "by 0.28 m while the sphere is in range (elbow 0.30 m); with the printed k_v = 1, 0.044 m (elbow 0.33 m)",
)
def test_s2_fr3_flange_stays_within_its_bound_while_the_elbow_avoids(s2):
    assert s2.report["flange_deviation_max_m"] <= MAX_FLANGE_DEVIATION
    assert all(s2.report["passed"].values())


def test_s3_fr3_reference_stops_and_resumes(s3):
    """eq. (4): tau/tau0 reaches 10 and 100 once ‖e_p‖ is ln 9 / a_sig and ln 99 / a_sig past c_sig."""
    r = s3.report
    stop = r["stop"]
    assert stop is not None and stop["t_error"] is not None
    assert stop["t_error"] - stop["t_contact"] < 0.5  # the push really builds the error up
    assert stop["delay_10"] <= math.log(9.0) / A_SIG / PUSH_SPEED  # 0.146 s
    assert stop["delay_100"] <= math.log(99.0) / A_SIG / PUSH_SPEED  # 0.306 s
    assert stop["resume_delay"] is not None and stop["resume_delay"] < 0.5
    hand = r["contact"]["hand"]
    assert hand["contact_time_s"] > 1.0  # the hand really pressed on the robot
    assert hand["peak_N"] < 280.0 and hand["steady_N"] < 140.0  # ISO/TS 15066 hand
    assert r["final_goal_error_m"] < 0.01  # max over the last 0.5 s
    assert r["perceived_clearance_m"] >= 0.03  # the static sphere and the workbench
    _common(r)
    assert all(r["passed"].values()), r["passed"]


def test_s4_fr3_boards_placed_beside_the_worker(s4):
    r = s4.report
    errors = r["placement_errors_m"]  # max over the last 0.5 s of each place movement
    assert len(errors) == 2 and all(e is not None and e < 0.01 for e in errors)
    assert np.ptp(s4.log["goal"][np.isfinite(s4.log["goal"][:, 1]), 1]) > 0.1  # the goal really moved
    assert r["perceived_clearance_m"] >= 0.03  # the worker's perceived spheres and the workbench
    hand = r["contact"]["human_hand_r"]
    assert hand["contact_time_s"] > 0.1  # the deactivated wrist was touched
    assert hand["peak_N"] < hand["transient_limit_N"] and hand["steady_N"] < hand["quasi_static_limit_N"]
    _common(r)
    assert all(r["passed"].values()), r["passed"]
