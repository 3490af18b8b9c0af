"""Catalogue #27: the 2-minute soak (2 min simulated, ~20 s wall) of pliant.reliability.soak; the 1-hour run is
``python scripts/soak.py`` (docs/safety.md §3). Random crossing spheres, 1 s blackouts and 30 N pushes every ~30 s
(denser than the hour's few minutes, so that the short run has each of them several times)."""

from __future__ import annotations

import pytest

from pliant.reliability.soak import measurement, soak

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def report(robot):
    return soak(120.0, seed=27, push_every=40.0, blackout_every=30.0, robot=robot)


def test_two_minute_soak_no_nan_no_warning_no_fault(report, record_property):
    m = measurement(report, "2 min")
    for name, value in m.values.items():
        record_property(name, value)  # success rate, p99.9 step time and RSS growth: reported, not asserted here
    assert report.simulated_s == pytest.approx(120.0)
    assert report.pushes >= 2 and report.blackouts >= 3 and report.episodes == 15
    assert report.nonfinite == 0
    assert not report.warnings, report.warnings
    assert report.faults == 0
    assert report.max_rate_step <= 1.0 + 1e-9
    assert report.quat_drift < 1e-12
    assert report.rss_end_mb > 0.0  # measured (reported by the record above and in RELIABILITY.md)
