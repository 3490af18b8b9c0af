"""Catalogue #15 (latency up to 300 ms, obstacle speeds up to 1.6 m/s) and #16 (closed-loop noise: torque jitter,
DMP toggles, clearance) on the paper's scenario 1, docs/safety.md §3. The CI runs a corner subset of #15's grid
(0.5 and 1.6 m/s at 0, 100, 300 ms) and σ = 1 and 5 cm; ``scripts/reliability_report.py`` runs the full grid.
The 0-100 ms latencies at s1's own speed are asserted by test_perception_faults.py.
"""

from __future__ import annotations

import pytest

from pliant.reliability import perception

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def delay_rows(robot):
    return perception.delay_campaign(robot, (0.0, 0.1, 0.3), (0.5, 1.6))


def test_delay_and_speed_grid_is_stable_and_loses_at_most_v_times_latency(delay_rows):
    """Every (v, L): finite, rate limited, unfaulted, no MuJoCo warning, loss <= v L + 5 mm; contact-free at
    0.5 m/s with <= 100 ms (measured 110 / 105 mm); at 1.6 m/s contact is allowed and only reported."""
    assert len(delay_rows) == 6
    for m in delay_rows:
        assert m.held, f"#15 {m.case}: {m.failures()} ({m.summary()})"
    free = [m for m in delay_rows if "min_clearance_mm" in m.limits]
    assert {m.case for m in free} == {"v = 0.5 m/s, L = 0 ms", "v = 0.5 m/s, L = 100 ms"}


@pytest.mark.parametrize("sigma", [0.01, 0.05])
def test_noise_jitter_toggles_and_clearance(robot, sigma):
    """σ = 1 cm: high-pass (> 5 Hz) torque RMS < 2 Nm on A1-A4 (measured 1.0) and < 0.5 Nm on A5-A7 (0.37); at both
    levels < 5 halt/resume toggles per 10 s and true clearance > 0 with the default inflation."""
    m = perception.noise_run(robot, sigma)
    assert m.held, f"#16 {m.case}: {m.failures()} ({m.summary()})"
    if sigma == 0.01:
        assert {"jitter_A1_A4_Nm", "jitter_A5_A7_Nm"} <= set(m.limits)
