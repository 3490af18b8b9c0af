"""Catalogue #24 (the missed-cycle latch at its default count) and #25 (many obstacles: tick budget, linear scaling,
no allocation growth), docs/safety.md §3. Speed is measured in benchmarks (BENCHMARKS.md); this test holds only the
catalogue's generous budget (median and p99 < 1 ms for N <= 50, a third of the paper's 3 ms cycle) on the step's CPU
time, each the best of three runs, so that a CI process preempted by its neighbours does not fail it (the wall-time
p99 is reported beside it).
"""

from __future__ import annotations

import pytest

from pliant.control.params import SafetyParams
from pliant.reliability import timing


def _assert_held(m) -> None:
    assert m.held, f"catalogue #{m.item} {m.case}: {'; '.join(m.failures())} ({m.summary()})"


def test_missed_cycle_latch_at_the_default_count(robot):
    """20 lost packets in a row (libfranka's threshold): 19 repeat the last command, the 20th latches, a good packet
    does not resume, reset() does."""
    assert SafetyParams().max_missed_cycles == 20
    _assert_held(timing.missed_cycle_latch(robot))


@pytest.fixture(scope="module")
def budget_rows(robot):
    return timing.tick_budget(robot, ticks=1000)  # 1000 timed ticks per run: p99 is the 10th largest


def test_tick_budget_for_up_to_50_obstacles_and_linear_scaling(budget_rows):
    """N = 0, 1, 17, 20: CPU-time median and p99 < 1 ms (measured 87-92 / 227-240 µs at a load of 6 on 2 cores);
    N = 100, 1000 measured (105 / 311 µs median); the per-obstacle cost at 1000 within 3x the one at 100 (1.1-1.3x)."""
    cases = {m.case for m in budget_rows}
    assert cases == {f"N = {n}" for n in timing.COUNTS} | {"scaling"}
    for m in budget_rows:
        _assert_held(m)
    assert sum(bool(m.limits) for m in budget_rows) == 5  # four budgets and the scaling


def test_no_allocation_growth_over_3000_ticks(robot):
    """tracemalloc: 7 kB held after 3000 ticks (the same after 1500 and 6000: caches, not growth); < 16 kB."""
    _assert_held(timing.allocation_growth(robot))
