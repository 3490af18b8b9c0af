"""Benchmark of the virtual DMP: learning a 10 s / 1 kHz demo and the per-tick step (80 kernels, pos + ori).

Run: ``.venv/bin/python benchmarks/bench_dmp.py``. If dfki-ric's ``movement_primitives`` is installed
(``pip install movement_primitives``; it is not a pliant dependency), the same workload runs through its
``CartesianDMP`` in the same process and the table shows the ratio.
"""

from __future__ import annotations

import time

import numpy as np

from pliant.dmp import DMPParams, VirtualDMP, min_jerk_demo
from pliant.geometry.quaternion import quat_exp, quat_mul

N_STEPS = 20000
DT = 1e-3


def _demo():  # the spec's synthetic demo: min-jerk + bump, 10 s at 1 kHz
    q0 = np.array([0.0, 1.0, 0.0, 0.0])
    qg = quat_mul(quat_exp(np.array([0.25, -0.15, 0.35])), q0)
    return min_jerk_demo([0.619, 0.0, 0.415], [0.449, 0.45, 0.4], q0, qg, 10.0, DT)


def _stats(samples_s: list[float]) -> tuple[float, float]:
    a = np.asarray(samples_s) * 1e6
    return float(np.median(a)), float(np.percentile(a, 99))


def bench_pliant(demo) -> dict[str, tuple[float, float]]:
    VirtualDMP.learn(demo)  # JIT compile / cache load outside the timing
    out = {}
    for label, params in (
        ("learn (10 s demo, 1 kHz)", DMPParams()),
        ("learn, regression='lwr'", DMPParams(regression="lwr")),
    ):
        learn = []
        for _ in range(7):
            t0 = time.perf_counter()
            VirtualDMP.learn(demo, params)
            learn.append(time.perf_counter() - t0)
        out[label] = _stats(learn)
    dmp = VirtualDMP.learn(demo, DMPParams())
    z3, z6 = np.zeros(3), np.zeros(6)
    e_p, de_p, v = np.array([0.01, -0.02, 0.005]), np.array([0.1, 0.0, -0.05]), np.full(6, 0.01)
    for label, args in (("step, zero inputs", (z3, z3, z6)), ("step, e_p and v_obs", (e_p, de_p, v))):
        dmp.reset(demo.position[0], demo.quaternion[0])
        for _ in range(1000):
            dmp.step(DT, *args)
        ts = []
        step = dmp.step
        for _ in range(N_STEPS):
            t0 = time.perf_counter()
            step(DT, *args)
            ts.append(time.perf_counter() - t0)
        out[label] = _stats(ts)
    g = demo.position[-1].copy()
    ts = []
    for k in range(N_STEPS):
        gk = g + 1e-5 * k
        t0 = time.perf_counter()
        dmp.step(DT, z3, z3, z6, goal_p=gk)
        ts.append(time.perf_counter() - t0)
    out["step, moving goal (S per tick)"] = _stats(ts)
    return out


def bench_movement_primitives(demo) -> dict[str, tuple[float, float]] | None:
    try:
        from movement_primitives.dmp import CartesianDMP
    except ImportError:
        print("movement_primitives is not installed: `pip install movement_primitives` to add its rows.")
        return None
    y = np.column_stack((demo.position, demo.quaternion))
    learn = []
    for _ in range(7):
        t0 = time.perf_counter()
        mp = CartesianDMP(execution_time=demo.duration, dt=DT, n_weights_per_dim=80, int_dt=DT)
        mp.imitate(demo.t, y)
        learn.append(time.perf_counter() - t0)
    mp.configure(start_y=y[0], goal_y=y[-1])
    state, vel = y[0].copy(), np.zeros(6)
    for _ in range(1000):
        state, vel = mp.step(state, vel)
    ts = []
    for _ in range(N_STEPS):
        if mp.t >= mp.execution_time_ - 2 * DT:  # keep it in the active phase
            mp.reset()
            mp.configure(start_y=y[0], goal_y=y[-1])
            state, vel = y[0].copy(), np.zeros(6)
        t0 = time.perf_counter()
        state, vel = mp.step(state, vel)
        ts.append(time.perf_counter() - t0)
    return {"learn (10 s demo, 1 kHz)": _stats(learn), "step, zero inputs": _stats(ts)}


def main() -> None:
    demo = _demo()
    ours = bench_pliant(demo)
    theirs = bench_movement_primitives(demo)
    print(f"\nvirtual DMP, 80 kernels, position + orientation, dt = {DT * 1e3:g} ms, {N_STEPS} steps")
    head = f"{'workload':34s} {'pliant median':>14s} {'p99':>10s}"
    if theirs is not None:
        head += f" {'mov.prim. median':>17s} {'p99':>10s} {'ratio (theirs/ours)':>20s}"
    print(head)
    print("-" * len(head))
    for name, (med, p99) in ours.items():
        line = f"{name:34s} {med:12.2f}µs {p99:8.2f}µs"
        if theirs is not None and name in theirs:
            tm, tp = theirs[name]
            line += f" {tm:15.2f}µs {tp:8.2f}µs {tm / med:19.1f}×"
        print(line)


if __name__ == "__main__":
    main()
