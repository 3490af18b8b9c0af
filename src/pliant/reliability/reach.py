"""The feasibility study's reaching task as a closed loop the catalogue measurements share (docs/algorithm.md §8.1).

The controller is the project default (estimator on, the iiwa14's own self-collision pairs); the plant is MuJoCo
with the workbench. A tick records the few channels the measurements read, so a run costs little beyond the loop.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant.avoidance.params import AvoidanceParams
from pliant.control.controller import Controller, ControlOutput
from pliant.control.params import ControllerParams, SafetyParams
from pliant.control.state import RobotState
from pliant.dmp.demonstration import Demonstration
from pliant.dmp.params import DMPParams
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel
from pliant.sim.plant import MuJoCoPlant
from pliant.sim.scene import PlantOptions, SceneBuilder

#: Reaching task of the feasibility study: goal = flange at Q_START + this offset [m].
GOAL_OFFSET = np.array([-0.17, 0.45, -0.015])
#: Duration of the reaching demonstration [s].
REACH_DURATION = 10.0


def pose(robot: RobotModel, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """(flange position [m], flange quaternion wxyz) at configuration ``q`` [rad]."""
    kin = robot.update(np.asarray(q, dtype=float), np.zeros(robot.dof))
    return kin.p.copy(), kin.Q.copy()


def reach_demo(robot: RobotModel, duration: float = REACH_DURATION) -> Demonstration:
    """The reaching demonstration from the flange at Q_START to ``+ GOAL_OFFSET``, constant orientation."""
    p0, q0 = pose(robot, Q_START)
    return min_jerk_demo(p0, p0 + GOAL_OFFSET, q0=q0, q_goal=q0, duration=duration)


def pose_demo(
    robot: RobotModel, q_from: ArrayLike, q_to: ArrayLike, duration: float, bump: bool = False
) -> Demonstration:
    """A minimum-jerk demonstration between the flange poses at two configurations (position and orientation)."""
    p0, Q0 = pose(robot, q_from)
    p1, Q1 = pose(robot, q_to)
    return min_jerk_demo(p0, p1, q0=Q0, q_goal=Q1, duration=duration, bump_offset=(0, 0, 0.05) if bump else (0, 0, 0))


@dataclass
class Loop:
    """A controller and its plant, reset at the same state."""

    ctrl: Controller
    plant: MuJoCoPlant

    @property
    def robot(self) -> RobotModel:
        return self.ctrl.robot


def build(
    robot: RobotModel,
    demo: Demonstration,
    *,
    q0: ArrayLike = Q_START,
    control_dt: float = 0.001,
    params: ControllerParams | None = None,
    safety: SafetyParams | None = None,
    plant: PlantOptions | None = None,
    dmp: DMPParams | None = None,
) -> Loop:
    """(controller, plant) for ``demo`` started at ``q0`` [rad], both reset there."""
    ctrl = Controller(
        robot, VirtualDMP.learn(demo, dmp or DMPParams()), params, avoidance=AvoidanceParams(), safety=safety,
        dt=control_dt,
    )  # fmt: skip
    mj = MuJoCoPlant(SceneBuilder(plant or PlantOptions()).compile(), control_dt, robot.description.joint_names)
    mj.reset(np.asarray(q0, dtype=float))
    ctrl.reset(mj.read())
    return Loop(ctrl, mj)


@dataclass
class Trace:
    """Per-tick channels of a run (n ticks): the state before the tick and what the controller commanded."""

    t: FloatArray
    q: FloatArray
    dq: FloatArray
    tau: FloatArray
    p: FloatArray
    e_p: FloatArray
    slow: FloatArray  # tau / tau0 of the DMP's time scaling [-]
    flags: np.ndarray
    warnings: dict[str, int]

    def flange_speed(self) -> FloatArray:
        """|dp/dt| between consecutive ticks [m/s], shape (n - 1,)."""
        return np.asarray(np.linalg.norm(np.diff(self.p, axis=0), axis=1) / np.diff(self.t), dtype=np.float64)


#: ``hook(t, plant) -> obstacles`` (what perception delivers this tick, ``None``: nothing new).
Hook = Callable[[float, MuJoCoPlant], "Obstacles | None"]
#: ``read(plant) -> state`` for a driver in between (``None``: a lost packet).
Reader = Callable[[MuJoCoPlant], "RobotState | None"]


def run(loop: Loop, duration: float, hook: Hook | None = None, read: Reader | None = None) -> Trace:
    """Run ``duration`` [s] of closed loop at the plant's control period and keep the trace."""
    ctrl, plant = loop.ctrl, loop.plant
    n = round(duration / plant.control_dt)
    dof = ctrl.robot.dof
    t, q, dq, tau = np.empty(n), np.empty((n, dof)), np.empty((n, dof)), np.empty((n, dof))
    p, e_p, slow, flags = np.empty((n, 3)), np.empty((n, 3)), np.empty(n), np.zeros(n, dtype=np.int64)
    tau0 = ctrl.dmp.tau0
    for k in range(n):
        truth = plant.read()
        state = truth if read is None else read(plant)
        out: ControlOutput = ctrl.step(state, None if hook is None else hook(truth.t, plant))
        plant.send(out.tau_cmd)
        t[k], q[k], dq[k], tau[k] = truth.t, truth.q, truth.dq, out.tau_cmd
        p[k] = plant.flange_position() if np.isnan(out.p[0]) else out.p
        e_p[k], slow[k], flags[k] = out.e_p, out.reference.time_scale / tau0, out.flags
    return Trace(t, q, dq, tau, p, e_p, slow, flags, plant.warnings())


def workbench_hook(obstacles: Obstacles | None = None) -> Hook:
    """A hook that delivers the same observation (the workbench by default) every tick."""
    seen = obstacles if obstacles is not None else Obstacles.workbench()
    return lambda t, plant: seen


def amplitude_spectrum_peak(x: FloatArray, dt: float, f_min: float) -> float:
    """Largest single-sided amplitude [units of x] of the mean-free ``x`` (n, k) at frequencies > ``f_min`` [Hz]."""
    x = x - x.mean(axis=0)
    spec = 2.0 * np.abs(np.fft.rfft(x, axis=0)) / len(x)
    f = np.fft.rfftfreq(len(x), dt)
    return float(spec[f > f_min].max()) if np.any(f > f_min) else 0.0


def high_pass_rms(x: FloatArray, dt: float, f_cut: float) -> FloatArray:
    """RMS per column of the part of ``x`` (n, k) above ``f_cut`` [Hz] (an FFT brick-wall high-pass)."""
    spec = np.fft.rfft(x - x.mean(axis=0), axis=0)
    spec[np.fft.rfftfreq(len(x), dt) <= f_cut] = 0.0
    hp = np.fft.irfft(spec, n=len(x), axis=0)
    return np.asarray(np.sqrt(np.mean(hp**2, axis=0)), dtype=np.float64)
