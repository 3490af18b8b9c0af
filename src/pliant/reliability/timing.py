"""Catalogue #24 (the missed-cycle latch at its default count) and #25 (many obstacles: tick budget, scaling, no
allocation growth), docs/safety.md §3.

#25 times ``Controller.step`` in the way a loop calls it: every tick a new state (time advances, the arm moves a
little) and a new observation (spheres 0.3-0.6 m from the flange, moving), so the estimator, the avoidance and the
safety checks all run; the workbench plane is always there. The budget is held on the step's CPU time (the wall
time on a shared machine includes other processes' time slices; it is reported beside it). The test asserts the
catalogue's budget (median and p99 < 1 ms for N <= 50) and a loose linear scaling; the report records the numbers
(and BENCHMARKS.md the benchmark's).
"""

from __future__ import annotations

import gc
import time
import tracemalloc

import numpy as np

from pliant.avoidance.params import AvoidanceParams
from pliant.body.flags import SafetyFlag
from pliant.control.controller import Controller
from pliant.control.params import SafetyParams
from pliant.control.state import RobotState
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.geometry.obstacles import Obstacles
from pliant.reliability.measurement import Measurement
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel

DT = 0.001
#: The catalogue's obstacle counts (17: the human skeleton's spheres) and its budget for N <= 50 [µs].
COUNTS = (0, 1, 17, 20, 100, 1000)
BUDGET_US = 1000.0
BUDGET_MAX_N = 50
#: Loose linearity: the per-obstacle cost at N = 1000 is at most this many times the one at N = 100.
SLOPE_RATIO_MAX = 3.0
#: Allocation growth allowed over the traced ticks [bytes] (a leak of one small array per tick is ~100 kB).
ALLOC_GROWTH_MAX = 16 * 1024


class _Feed:
    """States and observations for consecutive ticks (deterministic)."""

    def __init__(self, robot: RobotModel, n: int, seed: int = 25) -> None:
        rng = np.random.default_rng(seed)
        kin = robot.update(Q_START, np.zeros(robot.dof))
        d = rng.normal(size=(n, 3))
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
        self.centers = kin.p + d * rng.uniform(0.3, 0.6, (n, 1))
        self.radii = np.full(n, 0.05)
        self.velocity = rng.normal(0.0, 0.2, (n, 3))
        self.k = 0

    def next(self) -> tuple[RobotState, Obstacles]:
        self.k += 1
        t = self.k * DT
        q = Q_START + 0.05 * np.sin(0.5 * t + np.arange(7.0))
        dq = 0.025 * np.cos(0.5 * t + np.arange(7.0))
        obs = Obstacles.workbench().with_spheres(self.centers + self.velocity * t, self.radii, self.velocity)
        return RobotState(t, q, dq), obs


def _controller(robot: RobotModel) -> Controller:
    kin = robot.update(Q_START, np.zeros(robot.dof))
    demo = min_jerk_demo(kin.p, kin.p + np.array([-0.17, 0.45, -0.015]), q0=kin.Q, q_goal=kin.Q, duration=10.0)
    ctrl = Controller(robot, VirtualDMP.learn(demo), avoidance=AvoidanceParams(), dt=DT)
    ctrl.reset(RobotState(0.0, Q_START.copy(), np.zeros(robot.dof)))
    return ctrl


def step_times(robot: RobotModel, n: int, ticks: int = 2000, warmup: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """(CPU time, wall time) of each of ``ticks`` control steps with ``n`` spheres [µs] (after ``warmup`` steps).

    The CPU time is the thread's own (``time.thread_time``): what the step costs, without the milliseconds a shared
    machine spends on other processes meanwhile, which the wall time includes. The garbage collector is off while
    timing, as in a motion of the Franka driver (docs/driver.md).
    """
    ctrl, feed = _controller(robot), _Feed(robot, n)
    clock, cpu = time.perf_counter, time.thread_time
    out, wall = np.empty(ticks), np.empty(ticks)
    enabled = gc.isenabled()
    gc.disable()
    try:
        for i in range(warmup + ticks):
            state, obs = feed.next()
            t0, c0 = clock(), cpu()
            res = ctrl.step(state, obs)
            if i >= warmup:
                out[i - warmup], wall[i - warmup] = cpu() - c0, clock() - t0
            if res.faulted:
                raise RuntimeError(f"the timing feed faulted at tick {i}: {ctrl.safety.fault_reason}")
    finally:
        if enabled:
            gc.enable()
    return 1e6 * out, 1e6 * wall


def _quantiles(robot: RobotModel, n: int, ticks: int, repeats: int) -> dict[str, float]:
    """CPU-time median, p99, p99.9 and the wall-time p99 [µs], each the smallest over ``repeats`` runs."""
    runs = [step_times(robot, n, ticks) for _ in range(repeats)]
    return {
        "median_us": min(float(np.median(c)) for c, _ in runs),
        "p99_us": min(float(np.percentile(c, 99)) for c, _ in runs),
        "p99.9_us": min(float(np.percentile(c, 99.9)) for c, _ in runs),
        "wall_p99_us": min(float(np.percentile(w, 99)) for _, w in runs),
    }


def tick_budget(
    robot: RobotModel, counts: tuple[int, ...] = COUNTS, ticks: int = 2000, repeats: int = 3
) -> list[Measurement]:
    """#25: median and p99 per N (budget for N <= 50), and the scaling row (per-obstacle cost at 1000 vs 100)."""
    med: dict[int, float] = {}
    rows = []
    for n in counts:
        values = _quantiles(robot, n, ticks if n <= 100 else max(ticks // 4, 200), repeats)
        med[n] = values["median_us"]
        limits = {"median_us": BUDGET_US, "p99_us": BUDGET_US} if n <= BUDGET_MAX_N else {}
        note = "" if limits else "no budget stated above N = 50: measured"
        what = f"{n} moving spheres + the workbench, a new frame every tick; CPU time, best of {repeats} runs"
        rows.append(Measurement(25, f"N = {n}", what,
                                values, limits, notes=note))  # fmt: skip
    if {0, 100, 1000} <= set(med):
        # floor against the medians' run-to-run noise: ~15 µs between N = 0 and N = 20 (non-monotonic) since the tick
        # is fused, as large as the whole N = 100 increment
        slope100 = max((med[100] - med[0]) / 100.0, 0.15)
        slope1000 = (med[1000] - med[0]) / 1000.0
        rows.append(
            Measurement(
                25,
                "scaling",
                "median(N) - median(0) per obstacle at N = 100 and N = 1000",
                {
                    "us_per_obstacle_N100": slope100,
                    "us_per_obstacle_N1000": slope1000,
                    "slope_ratio": slope1000 / slope100,
                },
                {"slope_ratio": SLOPE_RATIO_MAX},
                notes="roughly linear: the ratio stays near 1",
            )
        )
    return rows


def allocation_growth(robot: RobotModel, n: int = 17, warmup: int = 500, ticks: int = 3000) -> Measurement:
    """#25: bytes still allocated after ``ticks`` steps that were not before them (tracemalloc), with ``n`` spheres."""
    ctrl, feed = _controller(robot), _Feed(robot, n)
    for _ in range(warmup):
        ctrl.step(*feed.next())
    tracemalloc.start()
    try:
        before = tracemalloc.take_snapshot()
        for _ in range(ticks):
            ctrl.step(*feed.next())
        after = tracemalloc.take_snapshot()
    finally:
        tracemalloc.stop()
    growth = sum(s.size_diff for s in after.compare_to(before, "filename"))
    return Measurement(
        25, f"allocations, N = {n}", f"{ticks} traced ticks after {warmup} warm-up ticks",
        {"growth_bytes": float(growth), "growth_bytes_per_tick": growth / ticks}, {"growth_bytes": ALLOC_GROWTH_MAX},
    )  # fmt: skip


def missed_cycle_latch(robot: RobotModel) -> Measurement:
    """#24: at the default ``max_missed_cycles`` (20, libfranka's threshold) 19 lost packets in a row repeat the last
    command and do not latch, the 20th latches; a good packet afterwards does not resume; ``reset`` does."""
    count = SafetyParams().max_missed_cycles
    ctrl, feed = _controller(robot), _Feed(robot, 1)
    for _ in range(50):
        last = ctrl.step(*feed.next())
    outs = [ctrl.step(None, None) for _ in range(count)]
    first_latch = next((i + 1 for i, o in enumerate(outs) if o.faulted), 0)
    repeats = sum(bool(np.array_equal(o.tau_cmd, last.tau_cmd)) for o in outs[: count - 1])
    after = ctrl.step(*feed.next())
    state, _ = feed.next()
    ctrl.reset(state)
    resumed = ctrl.step(*feed.next())
    values = {
        "default_count": float(count),
        "lost_packets_to_latch": float(first_latch),
        "commands_repeated_before": float(repeats),
        "faulted_after_good_packet": float(after.faulted and bool(after.flags & SafetyFlag.FAULT)),
        "faulted_after_reset": float(resumed.faulted),
    }
    limits = {"lost_packets_to_latch": float(count), "faulted_after_reset": 0.0}
    lower = {"lost_packets_to_latch", "faulted_after_good_packet", "commands_repeated_before"}
    limits |= {"faulted_after_good_packet": 1.0, "commands_repeated_before": float(count - 1)}
    return Measurement(24, "missed cycles at the default count", f"{count} lost packets in a row, then a good one",
                       values, limits, lower_bounds=frozenset(lower))  # fmt: skip


__all__ = ["COUNTS", "allocation_growth", "missed_cycle_latch", "step_times", "tick_budget"]
