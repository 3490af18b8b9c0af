"""Timing of the control tick and the closed loop (``pliant bench``; ``benchmarks/bench_controller.py``).

Prints median and p99 in microseconds per call and, in the "x mj_step" columns, each figure divided by the median of
a bare ``mujoco.mj_step`` of the closed loop's own MuJoCo model measured in the same run: a ratio that varies less
between machines and loads than the microseconds do. The closed loops (the reaching task at 1 kHz and at 3 ms, and
the S1 scenario as ``pliant run`` simulates it) are given as real-time factor, microseconds per control tick and that
cost in bare ``mj_step`` medians. Numbers depend on the machine and its load: compare runs made on the same machine
in the same session. ``pliant bench --json PATH`` also writes them as JSON.
"""

from __future__ import annotations

import json
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pliant._types import FloatArray
from pliant.avoidance.params import AvoidanceParams
from pliant.control.controller import Controller
from pliant.control.state import RobotState
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel

if TYPE_CHECKING:
    from pliant.sim.plant import MuJoCoPlant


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


def _setup(
    n_spheres: int, seed: int = 0, spread: bool = False, **controller: Any
) -> tuple[RobotModel, Controller, VirtualDMP, Obstacles]:
    """Robot, controller, DMP and obstacles of the tick benchmarks: ``n_spheres`` spheres 0.3-0.6 m from the flange
    (dense: most capsule pairs inside the influence zone), or with ``spread`` over a 4 m x 4 m x 2 m cell around the
    robot (most outside it: the cheap pass skips them)."""
    robot = RobotModel()
    kin = robot.update(Q_START, np.zeros(7))
    demo = min_jerk_demo(kin.p, kin.p + np.array([-0.17, 0.45, -0.015]), q0=kin.Q, q_goal=kin.Q, duration=10.0)
    dmp = VirtualDMP.learn(demo)
    ctrl = Controller(robot, dmp, avoidance=AvoidanceParams(), **controller)
    rng = np.random.default_rng(seed)
    # spheres 0.3-0.6 m from the flange: several pairs inside the influence zone, none in contact
    direction = rng.normal(size=(n_spheres, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    centers = kin.p + direction * rng.uniform(0.3, 0.6, (n_spheres, 1))
    if spread:
        centers = rng.uniform((-2.0, -2.0, 0.0), (2.0, 2.0, 2.0), (n_spheres, 3))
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
    reused = _setup(spheres, reuse_outputs=True)[1]
    staged = _setup(spheres, fused=False)[1]
    rows = [
        (f"full tick, fused ({spheres} spheres + plane, new frame each tick)", *timeit(_tick_fn(ctrl, obs), ticks)),
        ("  the same, reuse_outputs (no array allocated per tick)", *timeit(_tick_fn(reused, obs), ticks)),
        ("  the same, a new frame every 33rd tick (30 Hz)", *timeit(_tick_fn(reused, obs, 33), ticks)),
        ("  the same, 30 Hz, joint 4 in its soft band (§3.9)", *timeit(_banded_tick(spheres), ticks)),
        ("  its compiled call alone (fused_tick_packed)", *timeit(_kernel_fn(reused, obs), ticks)),
        ("  its Pinocchio pass (M, g)", *timeit(lambda: robot.mass_and_gravity_in_place(q), ticks)),
        ("full tick, staged (each stage its own call, the reference)", *timeit(_tick_fn(staged, obs), ticks)),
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
    from pliant.sim.loop import WorldSample, run_closed_loop

    _, ctrl, _, _ = _setup(0)
    plant = _cell_plant(control_dt)
    ctrl.reset(plant.read())
    sample = WorldSample(seen=Obstacles.workbench())
    log = run_closed_loop(ctrl, plant, duration, world=lambda t: sample)
    rtf = float(log.meta["real_time_factor"])
    return rtf, control_dt / rtf * 1e6


def scenario_rtf(name: str = "s1_three_spheres", duration: float | None = None) -> tuple[float, float, float]:
    """(real-time factor, us per control tick, control period [s]) of a scenario's closed loop.

    The run of ``pliant run NAME`` (perception, moving obstacles, ground truth and contact measurement, logging),
    without its report, figures and files: the real-time factor is the one its ``report.json`` states.
    ``duration``: simulated seconds (default: the scenario's own).
    """
    from pliant.scenarios import registry
    from pliant.scenarios.runner import run_config

    config = registry.load(name, [] if duration is None else [f"duration={duration!r}"])
    log, _ = run_config(config)
    rtf = float(log.meta["real_time_factor"])
    dt = float(config.plant.control_dt)
    return rtf, dt / rtf * 1e6, dt


def _cell_plant(control_dt: float = 0.001) -> MuJoCoPlant:
    """The closed loop's plant: the empty cell (robot, workbench), reset at the start pose."""
    from pliant.sim.cell import build_cell

    return build_cell([]).make_plant(control_dt, Q_START)


def mj_step_time(steps: int = 5000) -> tuple[float, float]:
    """(median, p99) [us] of a bare ``mujoco.mj_step`` of the closed loop's model (one 1 ms physics step)."""
    from pliant.sim.timing import mj_step_times

    samples = mj_step_times(_cell_plant(), steps) * 1e6
    return float(np.median(samples)), float(np.percentile(samples, 99))


@dataclass
class BenchResult:
    """One ``pliant bench`` run: every figure and its ratio to the bare ``mj_step`` median of the same run.

    Attributes:
        mj_step: (median, p99) [us] of one bare ``mujoco.mj_step`` of the closed loop's MuJoCo model.
        ticks: (what, median us, p99 us) of the control tick, its parts and the tick at other obstacle counts.
        loops: (what, real-time factor, us per control tick, control period [s]) of the closed loops.
    """

    mj_step: tuple[float, float]
    ticks: list[tuple[str, float, float]] = field(default_factory=list)
    loops: list[tuple[str, float, float, float]] = field(default_factory=list)

    def ratio(self, us: float) -> float:
        """``us`` in bare ``mj_step`` medians."""
        return us / self.mj_step[0]

    def table(self) -> str:
        """The two tables as text, with the "x mj_step" columns."""
        head = f"{'what':58s} {'median us':>10s} {'p99 us':>10s} {'x mj_step':>10s} {'p99 x mj_step':>14s}"
        lines = [head]
        for name, med, p99 in [(MJ_STEP_ROW, *self.mj_step), *self.ticks]:
            lines.append(f"{name:58s} {med:10.1f} {p99:10.1f} {self.ratio(med):10.1f} {self.ratio(p99):14.1f}")
        lines += ["", f"{'closed loop':58s} {'RTF':>10s} {'us/tick':>10s} {'x mj_step':>10s}"]
        for name, rtf, per_tick, _ in self.loops:
            lines.append(f"{name:58s} {rtf:9.1f}x {per_tick:10.1f} {self.ratio(per_tick):10.1f}")
        return "\n".join(lines)

    def as_dict(self) -> dict[str, Any]:
        """The numbers for ``--json`` (times in us, ``x_mj_step``: the ratio to the bare mj_step median)."""

        def tick(name: str, med: float, p99: float) -> dict[str, Any]:
            return {
                "what": name,
                "median_us": med,
                "p99_us": p99,
                "x_mj_step": self.ratio(med),
                "p99_x_mj_step": self.ratio(p99),
            }

        return {
            "machine": {
                "python": platform.python_version(),
                "processor": platform.processor() or platform.machine(),
                "versions": _versions(),
            },
            "mj_step": tick(MJ_STEP_ROW, *self.mj_step),
            "ticks": [tick(*row) for row in self.ticks],
            "closed_loops": [
                {
                    "what": name,
                    "real_time_factor": rtf,
                    "us_per_tick": per_tick,
                    "control_dt_s": dt,
                    "x_mj_step": self.ratio(per_tick),
                }
                for name, rtf, per_tick, dt in self.loops
            ],
        }


#: The yardstick row.
MJ_STEP_ROW = "bare mj_step (the closed loop's MuJoCo cell, 1 ms step)"


def _versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for package in ("numpy", "numba", "pin", "mujoco"):
        try:
            out[package] = version(package)
        except PackageNotFoundError:
            out[package] = "-"
    return out


def measure(
    ticks: int = 5000,
    spheres: int = 20,
    loop_duration: float | None = None,
    scenario: str | None = "s1_three_spheres",
) -> BenchResult:
    """Everything ``pliant bench`` prints, measured in one run.

    Args:
        ticks: Timed calls per tick row (the other obstacle counts: ``max(ticks // 5, 500)``) and timed bare
            ``mj_step`` calls.
        spheres: Obstacle spheres of the main tick rows.
        loop_duration: Simulated seconds of each closed loop (default: 10 s of reaching; the scenario's own).
        scenario: The scenario whose closed loop is also timed (``None``: none).
    """
    result = BenchResult(mj_step_time(ticks))
    result.ticks = tick_table(ticks, spheres)
    for n, spread, every in ((1, False, 1), (100, False, 1), (1000, False, 1), (1000, False, 33), (1000, True, 1)):
        _, ctrl, _, obs = _setup(n, spread=spread, reuse_outputs=True)
        where = "over the cell" if spread else "near the flange"
        name = f"full tick, reuse_outputs, {n} spheres {where}"
        if every > 1:
            name = "  the same, a new frame every 33rd tick (30 Hz)"
        result.ticks.append((name, *timeit(_tick_fn(ctrl, obs, every), max(ticks // 5, 500))))
    reach = 10.0 if loop_duration is None else loop_duration
    for dt, label in ((0.001, "1 kHz control, 1 kHz physics"), (0.003, "333 Hz control, 1 kHz physics (3 steps/tick)")):
        result.loops.append((f"reaching, {label}", *closed_loop_rtf(reach, dt), dt))
    if scenario is not None:
        rtf, per_tick, dt = scenario_rtf(scenario, loop_duration)
        result.loops.append((f"{scenario} (as pliant run; {1e-3 / dt:g} kHz control)", rtf, per_tick, dt))
    return result


def _banded_tick(spheres: int) -> Callable[[], None]:
    """:func:`_tick_fn` (``reuse_outputs``, 30 Hz) with joint 4 held 0.07 rad inside its 0.15 rad soft band: the soft
    limit's torque acts and the DMP's time scaling takes the own-torque discount (docs/algorithm.md §3.9)."""
    robot, ctrl, _, obs = _setup(spheres, reuse_outputs=True)
    q = Q_START.copy()
    q[3] = robot.position_limits[0][3] + 0.08
    ctrl.reset(RobotState(0.0, q, np.zeros(7)))
    return _tick_fn(ctrl, obs, 33, q)


def _tick_fn(ctrl: Controller, obs: Obstacles, every: int = 1, q: FloatArray | None = None) -> Callable[[], None]:
    """One controller tick per call at ``q`` (default the start pose), with increasing time stamps (the safety layer
    rejects repeats); the observation on every ``every``-th tick (``None``, no new frame, on the others)."""
    q, dq = (Q_START if q is None else q).copy(), np.full(7, 0.05)
    count = [0]

    def tick() -> None:
        count[0] += 1
        ctrl.step(RobotState(count[0] * 1e-3, q, dq), obs if count[0] % every == 0 else None)

    return tick


def _kernel_fn(ctrl: Controller, obs: Obstacles) -> Callable[[], object]:
    """The fused tick's compiled call alone, on the controller's arena after one tick that sees ``obs`` (the DMP not
    stepped)."""
    from pliant.control._fused import fused_tick_packed

    fused = ctrl._fused
    assert fused is not None
    q, dq = Q_START.copy(), np.full(7, 0.05)
    ctrl.step(RobotState(max(ctrl.safety.last_t, 0.0) + 1e-3, q, dq), obs)
    M, g = ctrl.robot.mass_and_gravity_in_place(q)
    dmp, z = ctrl.dmp, np.zeros(3)
    args = (
        q, dq, M, g, fused._arena, fused._table, fused._prev, fused._scratch, fused._rows, dmp._st, dmp._cfg,
        dmp._mw, z, z, fused._tau_cmd_rw, True, False, 1e-3, 0,
    )  # fmt: skip
    return lambda: fused_tick_packed(*args)


def main(
    ticks: int = 5000,
    spheres: int = 20,
    loop_duration: float | None = None,
    scenario: str | None = "s1_three_spheres",
    json_path: str | Path | None = None,
) -> BenchResult:
    """Measure (:func:`measure`), print the tables, and write the numbers to ``json_path`` when given."""
    result = measure(ticks, spheres, loop_duration, scenario)
    print(result.table())
    if json_path is not None:
        Path(json_path).write_text(json.dumps(result.as_dict(), indent=2) + "\n")
    return result


if __name__ == "__main__":
    main()
