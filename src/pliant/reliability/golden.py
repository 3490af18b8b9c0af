"""Catalogue #26, golden logs: fixed-seed runs of paper scenarios compared numerically with stored fingerprints.

A fingerprint is a few channels of a scenario's log sampled every ``EVERY`` ticks over its first ``DURATION``
seconds: joint positions, commanded torques, flange position and the true clearance. The stored ones live in
``tests/reliability/data/golden_<scenario>.json`` with the commit that wrote them; a run matches when every number
is within ``TOLERANCE`` (the catalogue's cross-platform 1e-6; the same platform gives 0, which
tests/scenarios/test_smoke.py asserts). A change of behaviour that is meant rewrites them:

    python scripts/reliability_report.py --update-golden

S1 and S2 have no physical contact, so their logs do not depend on the contact model.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Any

import numpy as np

from pliant.reliability.measurement import Measurement
from pliant.scenarios.config import apply_overrides, config_path, load_yaml, validate
from pliant.scenarios.runner import run_config

SCENARIOS = ("s1_three_spheres", "s2_elbow")
DURATION = 3.0  # [s]
EVERY = 100  # ticks between samples
CHANNELS = ("q", "tau_cmd", "p", "true_clearance")
TOLERANCE = 1e-6
#: Where the stored fingerprints are, relative to the repository root (the package may be installed elsewhere).
DATA_DIR = Path("tests") / "reliability" / "data"


def fingerprint(scenario: str) -> dict[str, list[Any]]:
    """The sampled channels of ``scenario``'s run over its first ``DURATION`` seconds (the config's own seed)."""
    data = apply_overrides(load_yaml(config_path(scenario)), [f"duration={DURATION}"])
    log, _ = run_config(validate(data))
    out: dict[str, list[Any]] = {}
    for name in CHANNELS:
        arr = np.asarray(log[name], dtype=float)[::EVERY]
        out[name] = np.where(np.isfinite(arr), arr, 1e300).tolist()  # JSON has no NaN: a far sentinel
    return out


def path(scenario: str, root: Path | None = None) -> Path:
    """The stored fingerprint of ``scenario`` under the repository ``root`` (default: the working directory)."""
    return (Path.cwd() if root is None else Path(root)) / DATA_DIR / f"golden_{scenario}.json"


def _commit(root: Path) -> str:
    try:
        return subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True,
            cwd=root,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def write(scenario: str, root: Path | None = None) -> Path:
    """Run ``scenario`` and store its fingerprint (the golden log) with the commit it ran on."""
    target = path(scenario, root)
    target.parent.mkdir(parents=True, exist_ok=True)
    commit = _commit(target.parent)
    body = {"scenario": scenario, "duration_s": DURATION, "every": EVERY, "commit": commit, **fingerprint(scenario)}
    target.write_text(json.dumps(body, indent=None, separators=(",", ":")) + "\n")
    return target


def compare(scenario: str, root: Path | None = None) -> Measurement:
    """Run ``scenario`` again and compare with its stored fingerprint: the largest absolute difference per channel."""
    where = path(scenario, root)
    if not where.exists():
        return Measurement(26, scenario, "fixed-seed run vs its golden log", {"missing_golden": 1.0},
                           {"missing_golden": 0.0}, notes=f"no {where}")  # fmt: skip
    stored = json.loads(where.read_text())
    now = fingerprint(scenario)
    values = {}
    for name in CHANNELS:
        a, b = np.asarray(now[name]), np.asarray(stored[name])
        values[f"max_diff_{name}"] = float(np.abs(a - b).max()) if a.shape == b.shape else float("inf")
    return Measurement(
        26, scenario, f"fixed-seed {DURATION:g} s run vs the golden log of commit {stored.get('commit', '?')}",
        values, dict.fromkeys(values, TOLERANCE),
    )  # fmt: skip


__all__ = ["SCENARIOS", "compare", "fingerprint", "write"]
