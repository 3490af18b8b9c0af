"""Catalogue #26, golden logs: S1 and S2 (3 s, the configs' seeds) match their stored fingerprints to 1e-6
(tests/reliability/data/golden_*.json; regenerate with ``python scripts/reliability_report.py --update-golden``
when a change of behaviour is meant, and say so in the changelog). Same seed, same log, and different seed,
different noise, are asserted by tests/scenarios/test_smoke.py and tests/perception/test_sensor.py."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pliant.reliability import golden

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[2]  # the repository (the package may be installed elsewhere)


@pytest.mark.parametrize("scenario", golden.SCENARIOS)
def test_run_matches_its_golden_log(scenario):
    m = golden.compare(scenario, ROOT)
    assert m.held, f"#26 {scenario}: {m.failures()} ({m.summary()}); {m.notes}"


def test_a_drift_past_the_tolerance_is_caught(monkeypatch):
    """The comparison can fail: the stored fingerprint with one torque sample moved by 1e-5 Nm."""
    stored = json.loads(golden.path("s1_three_spheres", ROOT).read_text())
    moved = {k: stored[k] for k in golden.CHANNELS}
    tau = np.array(moved["tau_cmd"])
    tau[5, 3] += 1e-5
    moved["tau_cmd"] = tau.tolist()
    monkeypatch.setattr(golden, "fingerprint", lambda scenario: moved)
    m = golden.compare("s1_three_spheres", ROOT)
    assert not m.held and m.failures() == [f"max_diff_tau_cmd = {m.values['max_diff_tau_cmd']:.4g} > 1e-06"]
