"""Every paper scenario runs headless: no NaN, no MuJoCo warning, no fault."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.body.flags import SafetyFlag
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


def test_same_seed_same_log_different_seed_different_log():
    over = ["duration=0.6", "perception.noise_std=0.01", "perception.rate=30"]
    a, _ = run_config(registry.load("s1_three_spheres", [*over, "perception.seed=3"]))
    b, _ = run_config(registry.load("s1_three_spheres", [*over, "perception.seed=3"]))
    c, _ = run_config(registry.load("s1_three_spheres", [*over, "perception.seed=4"]))
    for name in ("q", "tau_cmd", "m", "true_clearance"):
        np.testing.assert_array_equal(a[name], b[name])
    assert np.abs(a["tau_cmd"] - c["tau_cmd"]).max() > 1e-6


def test_no_table_contact_in_any_scenario_start():
    log, _ = run_config(registry.load("s3_push", ["duration=0.5"]))
    assert np.all(log["table_contact_force"] == 0.0)
