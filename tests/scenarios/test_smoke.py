"""Every paper scenario runs headless: no NaN, no MuJoCo warning, no fault."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.control.safety import SafetyFlag
from pliant.scenarios import registry
from pliant.scenarios.runner import run_config

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("name", registry.names())
def test_every_scenario_runs_two_seconds_clean(name):
    log, _ = run_config(registry.load(name, ["duration=2.0"]))
    assert log.length == 2000
    assert not log.meta["warnings"], log.meta["warnings"]
    for channel in ("tau_cmd", "q", "p", "y", "e_p", "true_clearance"):
        assert np.all(np.isfinite(log[channel])), channel
    assert not np.any(log["flags"].astype(int) & SafetyFlag.FAULT)
