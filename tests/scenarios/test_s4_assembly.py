"""S4 (Fig. 9): boards on a moving chassis beside a human worker with a deactivated wrist sphere."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.scenarios import registry

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def s4():
    return registry.run("s4_assembly", figures=False)


def test_s4_boards_placed_on_the_moving_chassis(s4):
    errors = s4.report["placement_errors_m"]  # max over the last 0.5 s of each place movement
    assert len(errors) == 2 and all(e is not None and e < 0.01 for e in errors)
    assert np.ptp(s4.log["goal"][np.isfinite(s4.log["goal"][:, 1]), 1]) > 0.1  # the goal really moved


def test_s4_clearance_margin_to_perceived_spheres_and_gentle_wrist_contact(s4):
    r = s4.report
    assert r["perceived_clearance_m"] >= 0.03  # the worker's perceived spheres and the workbench
    hand = r["contact"]["human_hand_r"]
    assert hand["contact_time_s"] > 0.1  # the deactivated wrist was touched
    assert hand["peak_N"] < hand["transient_limit_N"]
    assert hand["steady_N"] < hand["quasi_static_limit_N"]
    assert min(r["min_joint_limit_margin_rad"]) >= 0.0
    assert all(r["passed"].values()), r["passed"]
