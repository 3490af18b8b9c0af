"""Timing of the control tick and the closed loop (``pliant bench``; ``benchmarks/bench_controller.py``).

Prints median and p99 in microseconds per call. Numbers depend on the machine and its load: compare runs
made on the same machine in the same session.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from pliant.avoidance.params import AvoidanceParams
from pliant.control.controller import Controller
from pliant.control.state import RobotState
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel


def timeit(fn: Callable[[], object], n: int, warmup: int = 200) -> tuple[float, float]:
    """(median, p99) wall time of ``fn`` in microseconds over ``n`` calls."""
    for _ in range(warmup):
        fn()
    samples = np.empty(n)
    clock = time.perf_counter
    for i in range(n):
        t0 = clock()
        fn()
        samples[i] = clock() - t0
    samples *= 1e6
    return float(np.median(samples)), float(np.percentile(samples, 99))


def _setup(n_spheres: int, seed: int = 0) -> tuple[RobotModel, Controller, VirtualDMP, Obstacles]:
    robot = RobotModel()
    kin = robot.update(Q_START, np.zeros(7))
    demo = min_jerk_demo(kin.p, kin.p + np.array([-0.17, 0.45, -0.015]), q0=kin.Q, q_goal=kin.Q, duration=10.0)
    dmp = VirtualDMP.learn(demo)
    ctrl = Controller(robot, dmp, avoidance=AvoidanceParams())
    rng = np.random.default_rng(seed)
    # spheres 0.3-0.6 m from the flange: several pairs inside the influence zone, none in contact
    direction = rng.normal(size=(n_spheres, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    centers = kin.p + direction * rng.uniform(0.3, 0.6, (n_spheres, 1))
    obstacles = Obstacles.workbench().with_spheres(centers, np.full(n_spheres, 0.05))
    ctrl.reset(RobotState(0.0, Q_START.copy(), np.zeros(7)))
    return robot, ctrl, dmp, obstacles


def tick_table(ticks: int = 5000, spheres: int = 20) -> list[tuple[str, float, float]]:
    """The full tick and its parts: (name, median us, p99 us)."""
    robot, ctrl, dmp, obs = _setup(spheres)
    q, dq = Q_START.copy(), np.full(7, 0.05)
    kin = robot.update(q, dq)
    ref = dmp.reference
    z3, z6, z7 = np.zeros(3), np.zeros(6), np.zeros(7)
    assert ctrl.avoidance is not None
    avoid = ctrl.avoidance
    rows = [
        (f"full tick ({spheres} spheres + plane)", *timeit(_tick_fn(ctrl, obs), ticks)),
        ("  model update (Pinocchio M, g + numba kinematics)", *timeit(lambda: robot.update(q, dq), ticks)),
        (
            f"  avoidance ({6 * spheres} capsule-sphere + 6 plane pairs)",
            *timeit(lambda: avoid.evaluate(kin, obs), ticks),
        ),
        ("  DMP step (position + orientation, 80 kernels)", *timeit(lambda: dmp.step(1e-3, z3, z3, z6), ticks)),
        (
            "  impedance (eq. 5)",
            *timeit(lambda: ctrl.impedance.torque(kin, ref.y, ref.dy, ref.ddy, ref.Q_d, ref.w_d, ref.dw_d), ticks),
        ),
        ("  nullspace (eqs. 7-10)", *timeit(lambda: ctrl.nullspace.torque(kin, z7), ticks)),
        ("  safety (clip + rate limit)", *timeit(lambda: ctrl.safety.limit(kin.g), ticks)),
    ]
    return rows


def closed_loop_rtf(duration: float = 10.0, control_dt: float = 0.001) -> tuple[float, float]:
    """(real-time factor, us per tick) of the reaching task in MuJoCo: controller + physics + logging."""
    from pliant.sim.cell import build_cell
    from pliant.sim.loop import WorldSample, run_closed_loop

    _, ctrl, _, _ = _setup(0)
    plant = build_cell([]).make_plant(control_dt, Q_START)
    ctrl.reset(plant.read())
    sample = WorldSample(seen=Obstacles.workbench())
    log = run_closed_loop(ctrl, plant, duration, world=lambda t: sample)
    rtf = float(log.meta["real_time_factor"])
    return rtf, control_dt / rtf * 1e6


def _tick_fn(ctrl: Controller, obs: Obstacles) -> Callable[[], None]:
    """One controller tick per call, with increasing time stamps (the safety layer rejects repeats)."""
    q, dq = Q_START.copy(), np.full(7, 0.05)
    count = [0]

    def tick() -> None:
        count[0] += 1
        ctrl.step(RobotState(count[0] * 1e-3, q, dq), obs)

    return tick


def main(ticks: int = 5000, spheres: int = 20) -> None:
    print(f"{'what':58s} {'median us':>10s} {'p99 us':>10s}")
    for name, med, p99 in tick_table(ticks, spheres):
        print(f"{name:58s} {med:10.1f} {p99:10.1f}")
    for n in (1, 100, 1000):
        _, ctrl, _, obs = _setup(n)
        med, p99 = timeit(_tick_fn(ctrl, obs), max(ticks // 5, 500))
        print(f"{f'full tick ({n} spheres + plane)':58s} {med:10.1f} {p99:10.1f}")
    rtf, per_tick = closed_loop_rtf()
    print(f"\nclosed loop, 1 kHz control + 1 kHz physics: real-time factor {rtf:.1f}x ({per_tick:.0f} us/tick)")
    rtf3, per_tick3 = closed_loop_rtf(control_dt=0.003)
    print(f"closed loop, 333 Hz control + 1 kHz physics: RTF {rtf3:.1f}x ({per_tick3:.0f} us/control tick)")


if __name__ == "__main__":
    main()
