"""Helpers shared by the reliability tests (docs/safety.md §3): loop building, limits, independent geometry."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from pliant.avoidance.params import AvoidanceParams
from pliant.control.controller import Controller, ControlOutput
from pliant.control.params import ControllerParams, SafetyParams
from pliant.dmp.demonstration import Demonstration
from pliant.dmp.params import DMPParams
from pliant.dmp.virtual import VirtualDMP
from pliant.estimation.params import EstimatorParams
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel
from pliant.sim.plant import MuJoCoPlant
from pliant.sim.scene import PlantOptions, SceneBuilder

FloatArray = NDArray[np.float64]

#: Reaching task of the feasibility study (tests/control/conftest.py): goal = start + this offset [m].
GOAL_OFFSET = np.array([-0.17, 0.45, -0.015])
#: libfranka's torque-rate limit, the SafetyParams default [Nm/s].
RATE_LIMIT = 1000.0
#: Round-off allowed on the rate limit [Nm] (shape_torque clips exactly; the log stores the same floats).
RATE_EPS = 1e-9

Hook = Callable[[float, MuJoCoPlant], "Obstacles | None"]


def build_loop(
    robot: RobotModel,
    demo: Demonstration,
    *,
    control_dt: float = 0.001,
    avoidance: AvoidanceParams | None = None,
    params: ControllerParams | None = None,
    safety: SafetyParams | None = None,
    plant: PlantOptions | None = None,
    estimator: EstimatorParams | None = EstimatorParams(),  # noqa: B008 (frozen)
) -> tuple[Controller, MuJoCoPlant]:
    """(controller, plant) for the reaching task, reset at Q_START (copy of tests/control ``make_loop``).

    ``estimator=None`` pins the path without the obstacle estimator (observations used as received, aged by the
    ``"age"`` rule, docs/algorithm.md §7.3); the default is the controller's (the estimator with uncertainty
    inflation, §9).
    """
    dmp = VirtualDMP.learn(demo, DMPParams())
    ctrl = Controller(
        robot, dmp, params, avoidance=avoidance or AvoidanceParams(), safety=safety, dt=control_dt, estimator=estimator
    )
    mj = MuJoCoPlant(SceneBuilder(plant or PlantOptions()).compile(), control_dt, robot.description.joint_names)
    mj.reset(Q_START)
    ctrl.reset(mj.read())
    return ctrl, mj


def run(ctrl: Controller, plant: MuJoCoPlant, duration: float, hook: Hook) -> list[ControlOutput]:
    """Closed loop keeping every ControlOutput (the RunLog drops the avoidance signal's saturation flag)."""
    outs = []
    for _ in range(round(duration / plant.control_dt)):
        state = plant.read()
        out = ctrl.step(state, hook(state.t, plant))
        plant.send(out.tau_cmd)
        outs.append(out)
    return outs


def torque_series(outs: list[ControlOutput]) -> FloatArray:
    return np.array([o.tau_cmd for o in outs])


def max_rate_step(taus: FloatArray) -> float:
    """Largest per-joint change of the command between consecutive ticks [Nm]."""
    return float(np.abs(np.diff(taus, axis=0)).max()) if len(taus) > 1 else 0.0


def point_segment_distance(p: FloatArray, A: FloatArray, B: FloatArray) -> FloatArray:
    """|p - closest point of segment AB| for every segment (C,) [m]: an independent numpy reference."""
    ab = B - A
    t = np.clip(np.einsum("ij,ij->i", p - A, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0)
    return np.linalg.norm(A + t[:, None] * ab - p, axis=1)


def sphere_clearance(robot: RobotModel, q: FloatArray, center: FloatArray, radius: float) -> FloatArray:
    """Signed capsule-sphere distance per capsule [m] at configuration ``q`` (independent of the kernel)."""
    caps = robot.update(q, np.zeros(robot.dof)).capsules
    return point_segment_distance(center, caps.A, caps.B) - caps.radius - radius


def capsule_frame(robot: RobotModel, q: FloatArray, index: int) -> tuple[FloatArray, FloatArray, float]:
    """(midpoint [m], a unit normal to the axis, radius [m]) of capsule ``index`` (0-based) at ``q``."""
    caps = robot.update(q, np.zeros(robot.dof)).capsules
    a, b = caps.A[index], caps.B[index]
    axis = (b - a) / np.linalg.norm(b - a)
    normal = np.cross(axis, [0.0, 1.0, 0.0])
    if np.linalg.norm(normal) < 0.1:
        normal = np.cross(axis, [1.0, 0.0, 0.0])
    return 0.5 * (a + b), normal / np.linalg.norm(normal), float(caps.radius[index])


def sphere(center: FloatArray, radius: float, timestamp: float | None = None) -> Obstacles:
    return Obstacles(sphere_centers=np.reshape(center, (1, 3)), sphere_radii=[radius], timestamp=timestamp)


__all__ = [
    "GOAL_OFFSET",
    "Q_START",
    "RATE_EPS",
    "RATE_LIMIT",
    "build_loop",
    "capsule_frame",
    "max_rate_step",
    "point_segment_distance",
    "run",
    "sphere",
    "sphere_clearance",
    "torque_series",
]
