"""A scenario's task on a real robot through :class:`~pliant.drivers.franka.FrankaDriver` (``pliant drive``).

The scenario gives the controller (its robot, movements, gains, safety and estimator settings) and the obstacles the
controller perceives (its obstacle tracks through its perception model); the robot gives the state. Everything is
timed by the robot clock from the first state of the task (``t = 0``), so obstacles move in step with the robot even
when the loop runs slower than real time. The flange pose and the clearances are computed by pliant's model from
the measured ``q`` (the robot's own ``O_T_EE`` is not used). Order of a run:

1. connect, read the state; build and warm up the controller outside any motion (a first tick may compile);
2. with ``home``, a joint-space minimum-jerk move to the scenario's ``start_q`` under a joint PD (tau = g + PD);
3. the task: one ``read -> Controller.step -> send`` per robot message, for ``duration`` [s] of robot time;
4. the motion ends with ``motion_finished`` (also on Ctrl-C, which ends the run without a traceback).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pliant._types import FloatArray
from pliant.control.state import RobotState
from pliant.drivers.franka import FrankaDriver
from pliant.geometry.distances import capsule_sphere
from pliant.scenarios.build import ScenarioSetup
from pliant.scenarios.world import ScenarioWorld
from pliant.sim.log import RunLog
from pliant.sim.loop import WorldFn, record_tick

#: Joint PD of the homing move [Nm/rad], [Nms/rad] (gravity is the robot's; stiff enough for < 1 mrad at rest).
HOME_KP = np.array([600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0])
HOME_KD = np.array([50.0, 50.0, 50.0, 20.0, 20.0, 20.0, 10.0])
#: Peak joint speed of the homing move [rad/s] (minimum jerk: peak = 1.875 * distance / duration).
HOME_SPEED = 0.4
_NO_PUSH = np.zeros(3)


@dataclass
class DriveResult:
    """What a drive did.

    Attributes:
        log: The run log (the simulator's channels, ``true_clearance`` per capsule, ``success_rate``).
        cycles: Robot states the task read; rate_hz: delivered cycle rate [Hz] (wall clock).
        success_mean, success_min: ``control_command_success_rate`` over the task (after its first 100 cycles, the
            robot's window), mean and minimum [-].
        goal_error: Final flange distance to the last movement's goal [m].
        min_clearance: Smallest true distance of the capsule cover to a perceived sphere [m] (inf without one).
        faults: The driver's latch reasons (empty: none); interrupted: Ctrl-C ended it.
    """

    log: RunLog
    cycles: int = 0
    rate_hz: float = math.nan
    success_mean: float = math.nan
    success_min: float = math.nan
    goal_error: float = math.nan
    min_clearance: float = math.inf
    faults: list[str] = field(default_factory=list)
    interrupted: bool = False

    def summary(self) -> str:
        """The one-line summary ``pliant drive`` prints."""
        state = "interrupted" if self.interrupted else ("FAULT: " + self.faults[0] if self.faults else "ok")
        return (
            f"{self.cycles} cycles at {self.rate_hz:.0f} Hz, success rate {self.success_mean:.3f} "
            f"(min {self.success_min:.2f}), goal error {self.goal_error * 1e3:.1f} mm, "
            f"min clearance {self.min_clearance:.3f} m, {state}"
        )


def home(driver: FrankaDriver, q_goal: FloatArray, settle: float = 0.3) -> None:
    """Move to ``q_goal`` [rad] along a joint minimum-jerk path under a joint PD, then hold it ``settle`` [s].

    Nothing happens within 0.01 rad of it. The motion stays open: the task continues it.
    """
    state = driver.state if driver.state is not None else driver.read()
    if state is None:
        return
    q0 = state.q.copy()
    span = np.asarray(q_goal, dtype=float) - q0
    if float(np.abs(span).max()) < 0.01:  # there already
        return
    duration = max(1.0, 1.875 * float(np.abs(span).max()) / HOME_SPEED)
    driver.start()
    t0 = None
    while not driver.fault:
        s = driver.read()
        if s is None:
            continue
        t0 = s.t if t0 is None else t0
        u = min((s.t - t0) / duration, 1.0)
        qd = q0 + (u**3 * (10.0 - 15.0 * u + 6.0 * u * u)) * span
        driver.send(driver.gravity + HOME_KP * (qd - s.q) - HOME_KD * s.dq)
        if s.t - t0 >= duration + settle:
            break


def drive(
    setup: ScenarioSetup,
    driver: FrankaDriver,
    duration: float | None = None,
    *,
    go_home: bool = True,
    on_start: Callable[[], object] | None = None,
) -> DriveResult:
    """Run ``setup``'s task on the robot behind ``driver`` for ``duration`` [s] of robot time (default: the
    scenario's); ``on_start`` is called when the task's motion begins (after homing). The driver latches
    ``setup.controller.safety`` with its own faults. Never raises on Ctrl-C: the motion ends, the result says so."""
    ctrl, robot = setup.controller, setup.robot
    driver.safety = ctrl.safety
    duration = float(setup.config.duration if duration is None else duration)
    n_ticks = round(duration / ctrl.dt)
    n_caps = len(robot.capsule_radius)
    log = RunLog.allocate(
        n_ticks, {"capsule_min_distance": (n_caps,), "true_clearance": (n_caps,), "success_rate": (), "t_robot": ()}
    )
    log.config = setup.config.model_dump(mode="json")
    result = DriveResult(log)
    state = driver.state if driver.state is not None else driver.connect()
    world = ScenarioWorld(setup, tabulate=False)  # the robot's clock: the truth evaluated at each tick
    truth: _Truth = []
    try:
        _warm_up(setup, state)
        if go_home:
            home(
                driver,
                np.asarray(setup.config.start_q if setup.config.start_q is not None else robot.description.start_q),
            )
        if on_start is not None:
            on_start()
        truth = _task(setup, driver, world, log, n_ticks)
    except KeyboardInterrupt:
        result.interrupted = True
    finally:
        driver.stop()
    _summarise(setup, driver, result, truth)
    return result


def _warm_up(setup: ScenarioSetup, state: RobotState) -> None:
    """A few ticks at the current state outside any motion (numba dispatch, first allocations), then reset; and
    one staged model update (the homing PD's and the driver's ``g(q)``: not the fused tick's kernels)."""
    ctrl, scene = setup.controller, setup.scene
    at_rest = RobotState(0.0, state.q, np.zeros_like(state.dq))
    setup.robot.update(at_rest.q, at_rest.dq)
    ctrl.reset(at_rest)
    for k in range(3):
        ctrl.step(RobotState(k * ctrl.dt, state.q, np.zeros_like(state.dq)), scene.perceived(k * ctrl.dt))
    scene.reset()


#: (tick, true sphere centres (N, 3) [m], radii (N,) [m]) of the ticks that had spheres.
_Truth = list[tuple[int, FloatArray, FloatArray]]


def _task(setup: ScenarioSetup, driver: FrankaDriver, world: WorldFn, log: RunLog, n_ticks: int) -> _Truth:
    """The control loop of the task; returns the true spheres of every tick."""
    ctrl = setup.controller
    truth: _Truth = []
    driver.start()
    first = driver.read()
    if first is None:
        return truth
    t0 = first.t
    state: RobotState | None = first
    ctrl.reset(RobotState(0.0, first.q, first.dq))
    c = log.channels
    for k in range(n_ticks):
        if k > 0:
            state = driver.read()
        if state is None:  # a missed cycle: the safety layer counts it (and latches after max_missed_cycles)
            if driver.fault and driver.control is None:
                break  # the motion is gone: reading on would block in libfranka outside a motion
            out = ctrl.step(None)
            driver.send(out.tau_cmd, out.tau_gravity)
            continue
        shifted = RobotState(state.t - t0, state.q, state.dq, state.tau_ext)
        sample = world(shifted.t)
        out = ctrl.step(shifted, sample.seen)
        driver.send(out.tau_cmd, out.tau_gravity)
        record_tick(log, k, out, shifted, _NO_PUSH)
        c["t_robot"][k] = state.t
        c["success_rate"][k] = driver.franka_state.control_command_success_rate
        if sample.truth is not None and sample.truth.n_spheres:  # for the clearance, computed after the run
            truth.append((k, sample.truth.sphere_centers.copy(), np.array(sample.truth.sphere_radii, dtype=float)))
        if driver.fault and driver.control is None:
            break  # the motion is gone (a reflex, a dead robot): nothing left to command
    return truth


def _summarise(setup: ScenarioSetup, driver: FrankaDriver, result: DriveResult, truth: _Truth) -> None:
    """Clearances from the measured q (pliant's capsule cover vs the true detected spheres) and the numbers."""
    log, robot = result.log.finish(), setup.robot
    clear = log.channels["true_clearance"]
    detected = np.asarray(setup.scene.detected_spheres, dtype=bool)
    for k, centers, radii in truth:
        if k >= log.length or not detected.any():
            continue
        kin = robot.update(log.channels["q"][k], log.channels["dq"][k])
        d = capsule_sphere(kin.capsules.A, kin.capsules.B, kin.capsules.radius, centers[detected], radii[detected])
        clear[k] = d.distance.min(axis=1)
    stats = driver.stats
    result.cycles, result.rate_hz, result.faults = stats.cycles, stats.rate_hz, list(stats.faults)
    rate = log.channels["success_rate"][100:]
    rate = rate[np.isfinite(rate)]
    if rate.size:
        result.success_mean, result.success_min = float(rate.mean()), float(rate.min())
    if np.isfinite(clear).any():
        result.min_clearance = float(np.nanmin(clear))
    p, goal = log.channels["p"], log.channels["goal"]
    ok = np.isfinite(p[:, 0])
    if ok.any():
        last = np.flatnonzero(ok)[-1]
        result.goal_error = float(np.linalg.norm(p[last] - goal[last]))
    log.meta.update(
        cycles=result.cycles,
        rate_hz=result.rate_hz,
        success_mean=result.success_mean,
        success_min=result.success_min,
        goal_error_m=result.goal_error,
        min_clearance_m=result.min_clearance,
        missed=stats.missed,
        rejected=stats.rejected,
        faults=result.faults,
        interrupted=result.interrupted,
        wall_time_s=time.monotonic() - stats.first_wall if math.isfinite(stats.first_wall) else math.nan,
    )
