"""Shared fixtures (one robot model per session: building it costs ~50 ms) and the two property-test passes.

Every hypothesis test runs twice in one pytest session:

- ``[derandomized]``: the "ci" profile, examples derived from the test itself, the same on every run;
- ``[fresh-seed]``: a seed drawn once per session (or read from ``PLIANT_HYPOTHESIS_SEED``), so each CI run
  explores new examples. The seed is printed in the session header and in the report of a failing test (next
  to hypothesis' ``@reproduce_failure`` blob, which replays the failing example exactly). A seed overrides
  ``derandomize`` also where a test sets its own settings.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Generator, Iterator
from typing import Any

import numpy as np
import pytest
from hypothesis import is_hypothesis_test, seed, settings

settings.register_profile("ci", derandomize=True, deadline=None, max_examples=100, print_blob=True, database=None)
settings.load_profile("ci")

SEED_ENV = "PLIANT_HYPOTHESIS_SEED"
DERANDOMIZED, FRESH_SEED = "derandomized", "fresh-seed"
_seed_key = pytest.StashKey[int]()


def pytest_configure(config: pytest.Config) -> None:
    worker_input = getattr(config, "workerinput", None)  # an xdist worker: the controller's seed
    if worker_input is not None and SEED_ENV in worker_input:
        value = int(worker_input[SEED_ENV])
    else:
        value = int(os.environ[SEED_ENV]) if os.environ.get(SEED_ENV) else secrets.randbits(32)
    config.stash[_seed_key] = value


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node: Any) -> None:
    """pytest-xdist: every worker gets the controller's seed."""
    node.workerinput[SEED_ENV] = node.config.stash[_seed_key]


def pytest_report_header(config: pytest.Config) -> str:
    return f"hypothesis: [{DERANDOMIZED}] and [{FRESH_SEED}] passes, {SEED_ENV}={config.stash[_seed_key]}"


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if is_hypothesis_test(metafunc.function):
        metafunc.parametrize("_hypothesis_pass", [DERANDOMIZED, FRESH_SEED], indirect=True)


@pytest.fixture(autouse=True)
def _hypothesis_pass(request: pytest.FixtureRequest) -> Iterator[None]:
    """In the fresh-seed pass, seed the hypothesis test with the session's seed for this one call."""
    if getattr(request, "param", DERANDOMIZED) != FRESH_SEED:
        yield
        return
    test = getattr(request.function, "__func__", request.function)
    before = dict(vars(test))
    seed(request.config.stash[_seed_key])(test)  # hypothesis.seed sets attributes on the test in place
    try:
        yield
    finally:
        vars(test).clear()
        vars(test).update(before)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(
    item: pytest.Item, call: pytest.CallInfo[None]
) -> Generator[None, pytest.TestReport, pytest.TestReport]:
    report = yield
    callspec = getattr(item, "callspec", None)
    if report.failed and callspec is not None and callspec.params.get("_hypothesis_pass") == FRESH_SEED:
        value = item.config.stash[_seed_key]
        report.sections.append(
            (
                "hypothesis fresh seed",
                f"seed {value}: rerun the same pytest command with {SEED_ENV}={value} (the examples also depend on "
                "the modules collected), or add the @reproduce_failure line above to the test",
            )
        )
    return report


@pytest.fixture(scope="session")
def robot():
    from pliant.robot.model import RobotModel

    return RobotModel()


@pytest.fixture(scope="session")
def random_configs(robot):
    """200 random configurations strictly inside the joint limits (fixed seed)."""
    lo, hi = robot.position_limits
    rng = np.random.default_rng(7)
    return rng.uniform(0.95 * lo, 0.95 * hi, size=(200, robot.dof))
