"""docs/examples/capsule_crossing.yaml: a forearm-like bar comes across the upper arm at 0.3 m/s; the velocity-aware
barrier (docs/algorithm.md §6.9) keeps 3 cm of true clearance where B' alone gets much closer."""

from __future__ import annotations

from pathlib import Path

import pytest

from pliant.scenarios import registry

pytestmark = pytest.mark.slow

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "capsule_crossing.yaml"
MIN_CLEARANCE = 0.03  # required true clearance to the bar [m]
MIN_GAIN = 0.015  # what the option buys over B' alone on this scene [m] (measured 2.3 cm: 6.0 vs 3.7 cm)


@pytest.fixture(scope="module")
def runs():
    """(velocity-aware as shipped, B' alone) on the same scene."""
    aware = registry.run(EXAMPLE, figures=False)
    alone = registry.run(EXAMPLE, ["avoidance.velocity_aware=false"], figures=False)
    return aware, alone


def test_the_example_turns_the_option_on_and_moves_the_bar_at_0_3_m_s():
    cfg = registry.load(EXAMPLE)
    assert cfg.avoidance.velocity_aware
    assert cfg.perception.velocities  # the sensor hands the controller the bar's velocity
    bar = cfg.obstacles[0]
    assert bar.shape == "capsule" and bar.radius == pytest.approx(0.04) and bar.length == pytest.approx(0.35)
    speed = sum(v * v for v in bar.motion.velocity or ()) ** 0.5
    assert speed == pytest.approx(0.3, abs=1e-3)


def test_velocity_aware_barrier_keeps_3_cm_where_b_prime_alone_gets_close(runs):
    aware, alone = runs
    on = aware.report["obstacle_clearance_m"]["bar"]
    off = alone.report["obstacle_clearance_m"]["bar"]
    print(f"capsule_crossing: true clearance to the bar {on:.4f} m velocity-aware, {off:.4f} m B' alone")
    assert on >= MIN_CLEARANCE
    assert aware.report["min_true_clearance_m"] >= MIN_CLEARANCE
    assert on >= off + MIN_GAIN  # the same scene without the option: B' alone gets closer
    assert aware.report["final_goal_error_m"] < 0.01
    assert all(aware.report["passed"].values())
