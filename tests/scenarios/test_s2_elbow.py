"""S2 (Figs. 3c-d, 6): a sphere passes the elbow; how much of the avoidance happens in the nullspace."""

from __future__ import annotations

import pytest

from pliant.scenarios import registry

pytestmark = pytest.mark.slow

MAX_FLANGE_DEVIATION = 0.03  # "mostly in the nullspace": the flange stays within 3 cm of its free path [m]


@pytest.fixture(scope="module")
def s2_runs():
    default = registry.run("s2_elbow", figures=False)
    printed = registry.run("s2_elbow", ["dmp.k_v=1.0"], figures=False, free=default.free)  # same free run
    return default, printed


def test_s2_elbow_clearance_margin_and_goal(s2_runs):
    for result in s2_runs:
        r = result.report
        assert r["elbow_clearance_m"] >= 0.03 and r["perceived_clearance_m"] >= 0.03
        assert r["final_goal_error_m"] < 0.01  # max over the last 0.5 s
        assert min(r["min_joint_limit_margin_rad"]) >= 0.0
        # the sphere would sit 5 cm inside the forearm without avoidance: the elbow had to move
        assert r["elbow_displacement_max_m"] > 0.2


@pytest.mark.xfail(
    strict=True,
    reason="default k_v = tau0: the flange leaves its obstacle-free path by 0.354 m while the sphere is in range "
    "(elbow 0.397 m); measured with controller.obstacle_split=nullspace_first 0.309 m (the self-motion is used up "
    "at t ~ 12 s), and 0.067 m even with the DMP share forced to 0 (docs/decisions.md, nullspace-first split)",
)
def test_s2_flange_stays_within_its_bound_while_the_elbow_avoids(s2_runs):
    default, _ = s2_runs
    assert default.report["flange_deviation_max_m"] <= MAX_FLANGE_DEVIATION
    assert all(default.report["passed"].values())


def test_s2_printed_scaling_moves_the_elbow_more_than_the_flange(s2_runs):
    """With the printed k_v = 1 the elbow moves >= 3x the flange; with the default k_v = tau0 it does not."""
    default, printed = s2_runs
    assert printed.report["elbow_to_flange_ratio"] >= 3.0
    assert default.report["flange_deviation_max_m"] > printed.report["flange_deviation_max_m"]
