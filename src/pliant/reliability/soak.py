"""Catalogue #27, the soak: hours of simulated closed loop with random obstacles, perception blackouts and pushes.

The arm reaches back and forth between the feasibility study's start and goal (two DMPs of ``REACH_S`` each, one
episode per movement, every episode ``EPISODE_S`` long: a reset of the controller at the measured state, as an
operator's next command). Each episode brings two spheres (r 5-10 cm) on straight lines at 0.2-0.5 m/s past the
middle of the path, 0.15-0.35 m from it, in the episode's first half; the sensor sees them at 30 Hz, 50 ms late,
with 1 cm noise, and goes blind for 1 s once every ``blackout_every`` seconds; a 30 N push of 1 s at the flange
comes once every ``push_every`` seconds. The plant runs without a reset the whole time (MuJoCo's time, the
sensor's and the estimator's run on).

Measured: non-finite torques or states, MuJoCo warnings, latched faults, torque-rate steps, the control step's
p99.9 CPU time (held to 3 ms; the wall time, which includes other processes' time slices, is reported), episode
success (flange within 1 cm of the goal at the episode's end, counted over episodes without a push or a
blackout), the reference quaternion's norm drift, and the process's resident memory (RSS) growth. Thresholds:
catalogue #27 (docs/safety.md §3).
"""

from __future__ import annotations

import gc
import resource
import time
from dataclasses import dataclass, field

import numpy as np

from pliant.avoidance.params import AvoidanceParams
from pliant.control.controller import Controller
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.geometry.obstacles import Obstacles
from pliant.perception.sensor import Perception, PerceptionModel
from pliant.reliability.measurement import Measurement
from pliant.reliability.reach import GOAL_OFFSET, pose
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel
from pliant.sim.plant import MuJoCoPlant
from pliant.sim.scene import PlantOptions, SceneBuilder

DT = 0.001
REACH_S = 4.0  # duration of each movement's demonstration [s]
EPISODE_S = 8.0  # 2 x REACH_S, the goal deadline of catalogue #22 [s]
SPAN = 0.4  # a sphere is in the scene within this distance of its closest point to the path [m]
SPHERES = 2
PUSH_N, PUSH_S = 30.0, 1.0  # [N], [s]
BLACKOUT_S = 1.0  # [s]
PARK = np.array([2.0, -2.0, 1.0])  # where an inactive sphere waits [m]
GOAL_TOL = 0.01  # [m]
#: Catalogue #27 thresholds.
STEP_P999_MAX_US = 3000.0
SUCCESS_MIN = 0.995
RSS_GROWTH_MAX_MB_PER_H = 1.0
QUAT_DRIFT_MAX = 1e-12


@dataclass
class SoakReport:
    """What a soak saw (see the module docstring)."""

    simulated_s: float = 0.0
    ticks: int = 0
    episodes: int = 0
    undisturbed: int = 0
    successes: int = 0
    nonfinite: int = 0
    faults: int = 0
    warnings: dict[str, int] = field(default_factory=dict)
    max_rate_step: float = 0.0
    step_p999_us: float = 0.0  # CPU time of the step (thread time) [µs]
    wall_p999_us: float = 0.0  # wall time of the step, with whatever else the machine ran [µs]
    quat_drift: float = 0.0
    pushes: int = 0
    blackouts: int = 0
    rss_start_mb: float = 0.0
    rss_end_mb: float = 0.0
    wall_s: float = 0.0
    failures: list[str] = field(default_factory=list)

    @property
    def rss_growth_mb_per_h(self) -> float:
        return (self.rss_end_mb - self.rss_start_mb) / max(self.simulated_s / 3600.0, 1e-9)


def _rss_mb() -> float:
    """Resident memory of this process [MB] (current, from /proc; the peak from getrusage where /proc is missing)."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * resource.getpagesize() / 1e6
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3


def _windows(rng: np.random.Generator, total: float, every: float, length: float) -> list[tuple[float, float]]:
    """One window of ``length`` [s] at a random time in each period ``every`` [s] (none if every <= 0)."""
    if every <= 0:
        return []
    starts = [k * every + rng.uniform(0.2, max(every - length - 0.2, 0.3)) for k in range(int(total // every))]
    return [(s, s + length) for s in starts if s + length < total]


def soak(
    duration: float = 3600.0,
    seed: int = 27,
    *,
    push_every: float = 180.0,
    blackout_every: float = 150.0,
    robot: RobotModel | None = None,
    progress: bool = False,
) -> SoakReport:
    """Run the soak for ``duration`` simulated seconds; see the module docstring."""
    robot = robot or RobotModel()
    rng = np.random.default_rng(seed)
    p0, Q0 = pose(robot, Q_START)
    goals = (p0 + GOAL_OFFSET, p0)
    dmps = [
        VirtualDMP.learn(min_jerk_demo(a, b, q0=Q0, q_goal=Q0, duration=REACH_S))
        for a, b in ((goals[1], goals[0]), (goals[0], goals[1]))
    ]
    ctrls = [Controller(robot, d, avoidance=AvoidanceParams(), dt=DT) for d in dmps]
    plant = MuJoCoPlant(SceneBuilder(PlantOptions()).compile(), DT, robot.description.joint_names)
    plant.reset(Q_START)
    blackouts = _windows(rng, duration, blackout_every, BLACKOUT_S)
    pushes = _windows(rng, duration, push_every, PUSH_S)
    sensor = Perception(PerceptionModel(rate=30.0, latency=0.05, noise_std=0.01, blackouts=tuple(blackouts), seed=seed))
    workbench = Obstacles.workbench()
    rep = SoakReport(pushes=len(pushes), blackouts=len(blackouts))
    n_ep = round(duration / EPISODE_S)
    ticks_ep = round(EPISODE_S / DT)
    times = np.empty(ticks_ep)  # one episode's step CPU times [s], reused: the soak itself must not grow
    walls = np.empty(ticks_ep)  # and wall times [s]
    counts = np.zeros(len(_EDGES) - 1, dtype=np.int64)  # histograms of every step's CPU and wall time
    wall_counts = np.zeros(len(_EDGES) - 1, dtype=np.int64)
    mid = 0.5 * (goals[0] + goals[1])
    prev_tau = None
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_ep, unit="episode", mininterval=1.0)
    gc_was = gc.isenabled()
    gc.disable()  # as the driver does during a motion; collected between episodes
    start = time.perf_counter()
    try:
        for ep in range(n_ep):
            ctrl = ctrls[ep % 2]
            state = plant.read()
            ctrl.reset(state)
            t_ep = state.t
            # spheres crossing near the middle of the path in the first half of the episode: in the scene 0.4 m
            # either side of their closest point, which is 0.15-0.35 m from the middle of the path
            d = rng.normal(size=(SPHERES, 3))
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            side = rng.normal(size=(SPHERES, 3))
            side -= np.sum(side * d, axis=1, keepdims=True) * d
            side /= np.linalg.norm(side, axis=1, keepdims=True)
            closest = mid + side * rng.uniform(0.15, 0.35, (SPHERES, 1))
            closest[:, 2] = np.maximum(closest[:, 2], 0.15)  # above the workbench
            speed = rng.uniform(0.2, 0.5, (SPHERES, 1))
            t_pass = rng.uniform(0.5, 0.5 * REACH_S + 0.5, (SPHERES, 1))
            radii = rng.uniform(0.05, 0.10, SPHERES)
            disturbed = False
            for k in range(ticks_ep):
                state = plant.read()
                t = state.t
                tau_rel = t - t_ep
                centers = closest + d * speed * (tau_rel - t_pass)
                far = np.abs(tau_rel - t_pass[:, 0]) * speed[:, 0] > SPAN
                centers[far] = PARK
                vel = np.where(far[:, None], 0.0, d * speed)
                truth = workbench.with_spheres(centers, radii, vel)
                seen = sensor.step(t, truth)
                pushing = any(a <= t < b for a, b in pushes)
                blind = any(a <= t < b + 0.6 for a, b in blackouts)  # + the estimator's catch-up
                disturbed |= pushing or blind
                plant.push_flange(_push(t, pushes))
                c0, w0 = time.thread_time(), time.perf_counter()
                out = ctrl.step(state, seen)
                times[k], walls[k] = time.thread_time() - c0, time.perf_counter() - w0
                tau = out.tau_cmd
                if not (np.all(np.isfinite(tau)) and np.all(np.isfinite(state.q))):
                    rep.nonfinite += 1
                    tau = np.zeros(robot.dof)
                if out.faulted:
                    rep.faults += 1
                if prev_tau is not None and k > 0:
                    rep.max_rate_step = max(rep.max_rate_step, float(np.abs(tau - prev_tau).max()))
                prev_tau = np.array(tau)
                plant.send(tau)
                rep.ticks += 1
                if k % 100 == 0:
                    rep.quat_drift = max(rep.quat_drift, abs(float(np.linalg.norm(out.reference.Q_d)) - 1.0))
            rep.episodes += 1
            counts += np.histogram(times, _EDGES)[0]
            wall_counts += np.histogram(walls, _EDGES)[0]
            if not disturbed:
                rep.undisturbed += 1
                err = float(np.linalg.norm(plant.flange_position() - goals[ep % 2]))
                if err <= GOAL_TOL:
                    rep.successes += 1
                elif len(rep.failures) < 10:
                    rep.failures.append(f"episode {ep} (t = {t_ep:.1f} s): goal error {1e3 * err:.1f} mm")
            gc.collect()
            if ep == max(n_ep // 10, 1) - 1:
                rep.rss_start_mb = _rss_mb()  # after the warm-up (numba caches, first allocations)
            if bar is not None:
                bar.update(1)
    finally:
        if gc_was:
            gc.enable()
        if bar is not None:
            bar.close()
    rep.wall_s = time.perf_counter() - start
    rep.rss_end_mb = _rss_mb()
    rep.simulated_s = rep.ticks * DT
    rep.warnings = plant.warnings()
    rep.step_p999_us = _quantile(counts, 0.999) * 1e6
    rep.wall_p999_us = _quantile(wall_counts, 0.999) * 1e6
    return rep


#: Bins of the step-time histogram [s]: 1 µs to 1 s, 2.3 % wide.
_EDGES = np.geomspace(1e-6, 1.0, 601)


def _quantile(counts: np.ndarray, q: float) -> float:
    """The upper edge of the histogram bin holding quantile ``q`` [s] (0 for an empty histogram)."""
    total = int(counts.sum())
    if total == 0:
        return 0.0
    return float(_EDGES[1:][np.searchsorted(np.cumsum(counts), q * total)])


def _push(t: float, pushes: list[tuple[float, float]]) -> np.ndarray:
    """The push force at ``t`` [N]: 30 N along a horizontal direction that turns with the push's index."""
    for i, (a, b) in enumerate(pushes):
        if a <= t < b:
            ang = 2.399963 * i  # the golden angle: directions spread around the circle
            return PUSH_N * np.array([np.cos(ang), np.sin(ang), 0.0])
    return np.zeros(3)


def measurement(rep: SoakReport, case: str) -> Measurement:
    """The report row of a soak (catalogue #27)."""
    success = rep.successes / rep.undisturbed if rep.undisturbed else float("nan")  # nothing to judge
    values = {
        "simulated_s": rep.simulated_s,
        "episodes": float(rep.episodes),
        "nonfinite": float(rep.nonfinite),
        "mujoco_warnings": float(sum(rep.warnings.values())),
        "faults": float(rep.faults),
        "max_rate_step_Nm": rep.max_rate_step,
        "success_rate": success,
        "step_p99.9_us": rep.step_p999_us,
        "wall_p99.9_us": rep.wall_p999_us,
        "quat_drift": rep.quat_drift,
        "rss_growth_MB": rep.rss_end_mb - rep.rss_start_mb,
        "rss_growth_MB_per_h": rep.rss_growth_mb_per_h,
        "wall_s": rep.wall_s,
    }
    limits = {
        "nonfinite": 0.0, "mujoco_warnings": 0.0, "faults": 0.0, "max_rate_step_Nm": 1.0 + 1e-9,
        "success_rate": SUCCESS_MIN, "step_p99.9_us": STEP_P999_MAX_US, "quat_drift": QUAT_DRIFT_MAX,
    }  # fmt: skip
    note = f"{rep.pushes} pushes, {rep.blackouts} blackouts, {rep.undisturbed} undisturbed episodes"
    if not rep.undisturbed:  # every episode was pushed or blacked out: the success rate is not measured
        del limits["success_rate"]
        note += " (success not measured)"
    if rep.simulated_s >= 3000.0:
        limits["rss_growth_MB_per_h"] = RSS_GROWTH_MAX_MB_PER_H
    else:
        note += "; RSS growth reported, held to 1 MB/h only over an hour"
    if rep.failures:
        note += "; " + "; ".join(rep.failures[:3])
    return Measurement(
        27, case, "random crossing spheres (30 Hz, 50 ms, 1 cm noise), 1 s blackouts and 30 N pushes", values,
        limits, lower_bounds=frozenset({"success_rate"}), notes=note,
    )  # fmt: skip


__all__ = ["SoakReport", "measurement", "soak"]
