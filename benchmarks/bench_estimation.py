"""Per-tick cost of the obstacle estimator, 20 obstacles, against a bare ``mujoco.mj_step`` of the iiwa cell.

Run: ``.venv/bin/python benchmarks/bench_estimation.py``. Prints median and p99 per call [µs] and the ratio of the
median to the median ``mj_step`` measured in the same run (targets, docs/algorithm.md §9: prediction + inflation
<= 3 µs per tick, ``update`` of a frame with the same tracks <= 10 µs, 20 obstacles).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import mujoco
import numpy as np

from pliant.control.params import SafetyParams
from pliant.control.safety import SafetyLayer
from pliant.estimation import ObstacleEstimator
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.sim.cell import build_cell

N = 20000
DT = 1e-3
LIMITS = np.array([320.0, 320, 176, 176, 110, 40, 40])
WORKBENCH = Obstacles.workbench()


def bench(fn: Callable[[float], object], times: list[float] | None = None, n: int = N) -> tuple[float, float]:
    """(median, p99) [µs] of ``fn(t)`` over ``n`` calls after 500 untimed ones; t from ``times`` (computed before,
    outside the timing) or advancing by DT. Includes the timer's and the call's own cost (the "empty call" row)."""
    ts = times if times is not None else [0.5 + i * DT for i in range(n + 500)]
    for i in range(500):
        fn(ts[i])
    out = np.empty(n)
    clock = time.perf_counter_ns
    for i in range(n):
        t = ts[500 + i]
        t0 = clock()
        fn(t)
        out[i] = clock() - t0
    return float(np.median(out)) / 1e3, float(np.percentile(out, 99)) / 1e3


def bench_mj_step(n: int = N) -> tuple[float, float]:
    """(median, p99) [µs] of one bare ``mujoco.mj_step`` of the iiwa cell the scenarios build (1 ms physics step),
    the robot held at Q_START by its gravity torque and put back there every 500 steps (outside the timing)."""
    plant = build_cell([]).make_plant(DT, Q_START)
    model, data = plant.model, plant.data
    hold = data.qfrc_bias.copy()  # gravity (and zero-velocity Coriolis) at Q_START, after the plant's mj_forward
    step, clock = mujoco.mj_step, time.perf_counter_ns
    out = np.empty(n)
    for i in range(-500, n):
        if i % 500 == 0:
            plant.reset(Q_START)
            data.qfrc_applied[:] = hold
        t0 = clock()
        step(model, data)
        if i >= 0:
            out[i] = clock() - t0
    return float(np.median(out)) / 1e3, float(np.percentile(out, 99)) / 1e3


def _frame(t: float, rng: np.random.Generator) -> Obstacles:
    """12 spheres, 6 capsules (a skeleton's limbs), 2 boxes: 20 obstacles, 26 tracked points, the workbench (the
    scene's own plane arrays, shared by every frame), ids None (the row index) as a simple sensor sends."""
    sc = np.array([[0.5 + 0.01 * k, 0.2 * t, 0.4] for k in range(12)])
    ca = np.array([[0.8, 0.1 * k, 0.3 + 0.2 * t] for k in range(6)])
    w = WORKBENCH
    assert w.plane_influence is not None
    return Obstacles.trusted(
        sc + rng.standard_normal(sc.shape) * 0.005,
        np.full(12, 0.05),
        np.zeros((12, 3)),
        w.plane_points,
        w.plane_normals,
        w.plane_influence,
        ca,
        ca + np.array([0.0, 0.0, 0.3]),
        np.full(6, 0.04),
        t,
        np.array([[0.3, -0.4, 0.1 + 0.05 * t], [0.6, -0.4, 0.1]]),
        np.stack([np.eye(3), np.eye(3)]),
        np.array([[0.1, 0.1, 0.1], [0.2, 0.1, 0.05]]),
    )


def _spheres(t: float, rng: np.random.Generator, ids: np.ndarray) -> Obstacles:
    """20 spheres with ids (the sensor's: the same id array every frame), the workbench."""
    sc = np.column_stack([0.5 + 0.01 * np.arange(20), np.full(20, 0.2 * t), np.full(20, 0.4)])
    w = WORKBENCH
    assert w.plane_influence is not None
    return Obstacles.trusted(
        sc + rng.standard_normal(sc.shape) * 0.005, np.full(20, 0.05), np.zeros((20, 3)), w.plane_points,
        w.plane_normals, w.plane_influence, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), t, sphere_ids=ids,
    )  # fmt: skip


def _updater(est: ObstacleEstimator, frames: list[Obstacles]) -> Callable[[float], None]:
    k = [0]

    def update(_t: float) -> None:
        est.update(frames[k[0]])
        k[0] += 1

    return update


def main() -> None:
    rng = np.random.default_rng(0)
    est = ObstacleEstimator()
    layer = SafetyLayer(SafetyParams(), LIMITS, DT)
    frames = [_frame(k / 30, rng) for k in range(60)]
    for f in frames:
        est.update(f)
    t_last = frames[-1].timestamp
    assert t_last is not None
    rows: list[tuple[str, tuple[float, float]]] = []

    mj = bench_mj_step()
    rows.append(("bare mujoco.mj_step (iiwa cell, 1 ms)", mj))
    # control ticks 0.1-0.13 s after the newest frame (a 100 ms latency, a 30 Hz sensor)
    ticks = [t_last + 0.1 + (i * DT) % 0.03 for i in range(N + 500)]
    rows.append(("empty call (the timer and a call: the floor)", bench(lambda t: None, ticks)))
    rows.append(("predict + inflation, fused (the tick's)", bench(lambda t: layer.predict_estimated(est, t), ticks)))
    filt = layer.filter_estimated
    rows.append(("predict + filter_estimated, two calls", bench(lambda t: filt(est.predict(t), t), ticks)))
    rows.append(("predict alone", bench(est.predict, ticks)))
    n_live = N + 600
    ids = np.arange(20, dtype=np.int64)
    sph = [_spheres(2.0 + j / 30, rng, ids) for j in range(2 * n_live)]
    fast = ObstacleEstimator()
    fast.update(_spheres(1.99, rng, ids))
    rows.append(("update, 20 spheres, same tracks (fast path)", bench(_updater(fast, sph[:n_live]))))
    assert fast.fast_frames == 500 + N, fast.fast_frames  # every timed frame took the fast path
    slow = ObstacleEstimator()
    slow.fast_path = False
    slow.update(_spheres(1.99, rng, ids))
    rows.append(("update, 20 spheres, general path", bench(_updater(slow, sph[n_live:]))))
    mixed = ObstacleEstimator()
    mixed.update(_frame(1.99, rng))
    live = [_frame(2.0 + j / 30, rng) for j in range(n_live)]
    rows.append(("update, 12 spheres + 6 capsules + 2 boxes (fast path)", bench(_updater(mixed, live))))
    print("| call | median µs | p99 µs | median / mj_step |\n|---|---|---|---|")
    for name, (med, p99) in rows:
        print(f"| {name:<55} | {med:8.2f} | {p99:8.2f} | {med / mj[0]:6.3f} |")


if __name__ == "__main__":
    main()
