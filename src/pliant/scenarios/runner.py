"""Run a scenario: its world as a function of time (true and perceived obstacles, conveyor, pushes), the closed
loop with the cell's ground truth, and the facts a report needs stored in the log."""

from __future__ import annotations

import numpy as np

from pliant._types import FloatArray
from pliant.scenarios.build import ScenarioSetup, build
from pliant.scenarios.config import ScenarioConfig
from pliant.scenarios.world import ScenarioWorld
from pliant.sim.log import RunLog
from pliant.sim.loop import WorldFn, run_closed_loop


def scenario_world(setup: ScenarioSetup) -> WorldFn:
    """The scenario's world, ``t -> WorldSample``: true obstacles, what perception delivers, chassis, push.

    The perception model keeps state (its sample clock, latency queue and random stream): call the returned
    function once per control tick, in time order, after ``setup.scene.reset()``. The scripted truth of the
    plant's tick times is tabulated ahead (:class:`~pliant.scenarios.world.ScenarioWorld`).
    """
    return ScenarioWorld(setup)


def run_config(
    config: ScenarioConfig, *, progress: bool = False, deadline: float | None = None
) -> tuple[RunLog, ScenarioSetup]:
    """Build and run a validated scenario config; return the log and the setup (for videos and checks).

    Besides the config, the log's ``meta`` holds what the reports read (never defaults): ``robot_limits``
    (``q_lower``, ``q_upper`` [rad], ``dq_max`` [rad/s], ``tau_max`` [Nm], per joint, of the controller's
    robot), ``dmp_timing`` (``tau0``: nominal duration τ0 per movement [s]; ``c_sig`` [m], eq. 4;
    ``control_dt`` [s]), and the obstacles' names, detection and contact regions. ``deadline``: a
    ``time.perf_counter()`` value past which the run stops with :class:`~pliant.errors.RunTimeout`.
    """
    setup = build(config)
    cfg, scene, ctrl = setup.config, setup.scene, setup.controller
    scene.reset()
    ctrl.reset(setup.plant.read())
    log = run_closed_loop(
        ctrl,
        setup.plant,
        cfg.duration,
        world=scenario_world(setup),
        ground_truth=setup.ground_truth,
        progress=progress,
        desc=cfg.name,
        deadline=deadline,
    )
    log.config = cfg.model_dump(mode="json")
    robot = ctrl.robot
    q_lower, q_upper = robot.position_limits
    log.meta.update(
        scenario=cfg.name,
        robot=robot.description.name,
        joint_names=list(robot.description.joint_names),
        capsule_links=[c.link_index for c in robot.description.capsules],  # carrying joint of each capsule column
        elbow_link_index=robot.description.elbow_index,
        tau0=[float(dmp.tau0) for dmp in ctrl.dmps],
        nominal_duration=setup.nominal_duration,
        robot_limits={
            "q_lower": _floats(q_lower),
            "q_upper": _floats(q_upper),
            "dq_max": _floats(robot.velocity_limit),
            "tau_max": _floats(robot.effort_limit),
        },
        dmp_timing={
            "tau0": [float(dmp.tau0) for dmp in ctrl.dmps],
            "c_sig": float(ctrl.dmps[0].params.c_sig),
            "control_dt": float(ctrl.dt),
        },
        obstacle_names=list(scene.obstacle_names),  # the columns of obstacle_clearance / _centers / _radii
        obstacle_detected=list(scene.obstacle_detected),
        obstacle_shapes=[shape for shape, _ in scene.columns],
        mocap_bodies=list(setup.ground_truth.mocap_body_names),  # rows of the mocap_pos / mocap_quat channels
        contact_bodies=[pb.name for pb in setup.physical],
        contact_regions=[pb.region.value for pb in setup.physical],
        final_goal=_final_goal(setup, log),
    )
    log.static["demo_p"] = np.concatenate([d.position for d in setup.demos])
    return log, setup


def _floats(a: FloatArray) -> list[float]:
    return [float(x) for x in a]


def _final_goal(setup: ScenarioSetup, log: RunLog) -> list[float]:
    """The last movement's goal at the end of the run [m] (the moving goal's value then)."""
    ctrl = setup.controller
    g, _ = ctrl.movement_goal(len(ctrl.dmps) - 1, float(log["t"][-1]) if log.length else 0.0)
    if g is None:
        g = ctrl.dmps[-1].goal_p
    return [float(x) for x in g]
