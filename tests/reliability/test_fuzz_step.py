"""Fuzz test of ``Controller.step`` (issue 9 must-show, issue 13 item 5): randomized adversarial ticks over every
public input (state, obstacles, goals, DMP weights, configs), 0 exceptions, 0 non-finite torques, 0 effort or
rate-limit violations; bad set-up input is refused with a ``PliantError``.

The engine is ``scripts/fuzz_step.py`` (its docstring lists the inputs). The rate checked is the one the safety
layer enforces: ``|tau_k - tau_prev,k| <= SafetyParams.torque_rate_limit * dt`` per joint (1000 Nm/s, 1 Nm per
1 ms tick) between consecutive commands of an episode, on every path including the hold; the first command after
``reset`` is exempt, as in the layer (docs/algorithm.md §7.2).

CI runs 10^4 ticks with a fresh seed (set ``PLIANT_FUZZ_SEED`` to replay one; the seed is in every failure
message) and 2000 ticks with a fixed seed. The long run is a documented command:

    python scripts/fuzz_step.py --ticks 1000000 [--seed N]
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from pliant.body.flags import SafetyFlag

_SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "fuzz_step.py"


def _engine():
    spec = importlib.util.spec_from_file_location("fuzz_step", _SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["fuzz_step"] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def engine():
    return _engine()


def _fresh_seed() -> int:
    env = os.environ.get("PLIANT_FUZZ_SEED")
    return int(env) if env else int(np.random.SeedSequence().generate_state(1)[0])


@pytest.mark.parametrize(("ticks", "seed"), [(10_000, None), (2_000, 20261216)], ids=["fresh-seed", "fixed-seed"])
def test_no_exception_no_nonfinite_torque_no_limit_violation(engine, robot, ticks, seed):
    seed = _fresh_seed() if seed is None else seed
    report = engine.fuzz(ticks, seed, robot=robot)
    assert report.violation == "", f"fuzz seed {seed} (replay: PLIANT_FUZZ_SEED={seed}): {report.violation}"
    assert report.ticks == ticks, f"fuzz seed {seed}: stopped after {report.ticks} ticks"
    assert report.max_rate_step <= 1.0 + 1e-9, f"fuzz seed {seed}"
    assert report.max_rate_ratio <= 1.0 + 1e-9, f"fuzz seed {seed}"
    # The run exercised the paths it claims to (else it could pass by never reaching them).
    if ticks >= 10_000:
        for flag in (SafetyFlag.FAULT, SafetyFlag.OBSTACLES_DROPPED, SafetyFlag.RATE_LIMITED, SafetyFlag.DMP_PAUSED):
            assert report.flags_seen & flag, f"fuzz seed {seed}: never saw {flag!r}"
        assert report.rejected > 0 and report.resets > 5 and 0 < report.holds < ticks // 2, f"fuzz seed {seed}"
        # fuzzed set-ups (params, DMP weights, goals, dt): some refused with a PliantError, some run
        assert 0 < report.rejected_setups < report.setups, f"fuzz seed {seed}: {report.setups} set-ups"
