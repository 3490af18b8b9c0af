"""Build every part of a run from a validated :class:`ScenarioConfig`: robot, DMPs, controller, scene, plant."""

from __future__ import annotations

from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

import numpy as np

from pliant._types import FloatArray
from pliant.body.iso15066 import BodyRegion
from pliant.control.controller import Controller, MovingGoal
from pliant.dmp.demonstration import Demonstration
from pliant.dmp.virtual import VirtualDMP
from pliant.errors import ConfigError, PliantError, ScenarioError
from pliant.estimation.params import EstimatorParams
from pliant.geometry.quaternion import quat_normalize, quat_to_rotmat, rotmat_to_quat, rpy_rotation
from pliant.perception.human import HumanWorker
from pliant.perception.motion import Conveyor, Motion, Sinusoid, Static, Waypoints
from pliant.perception.scene import ObstacleScene, ObstacleTrack
from pliant.robot.model import RobotModel
from pliant.scenarios.config import ConveyorConfig, MotionConfig, ObstacleConfig, ScenarioConfig
from pliant.scenarios.furniture import scenario_furniture
from pliant.sim.cell import BoxBody, CapsuleBody, SimCell, SimModel, SphereBody, build_cell
from pliant.sim.ground_truth import GroundTruth, PhysicalBody
from pliant.sim.plant import MuJoCoPlant
from pliant.sim.scene import PlantOptions


def demo_path(name: str) -> Path:
    """A shipped demonstration (``scenarios/demos/<name>``) or a path on disk."""
    shipped = Path(str(resources.files("pliant.scenarios") / "demos" / name))
    if shipped.is_file():
        return shipped
    path = Path(name)
    if path.is_file():
        return path
    raise ScenarioError(f"demonstration {name!r}: expected a shipped file in scenarios/demos or a path")


def make_motion(cfg: MotionConfig) -> Motion:
    """The :mod:`pliant.perception.motion` object a motion config describes."""
    motion: Motion
    if cfg.type == "static":
        motion = Static(np.array(cfg.position))
    elif cfg.type == "sinusoid":
        motion = Sinusoid(np.array(cfg.a), np.array(cfg.b), cfg.frequency, cfg.phase)  # type: ignore[arg-type]
    elif cfg.type == "centered":
        motion = Sinusoid.centered(np.array(cfg.center), cfg.amplitude, np.array(cfg.direction), cfg.frequency)  # type: ignore[arg-type]
    elif cfg.type == "waypoints":
        motion = Waypoints(np.array(cfg.times), np.array(cfg.points))
    else:
        motion = Conveyor(np.array(cfg.position), np.array(cfg.velocity), cfg.t_start, cfg.t_stop)
    if cfg.park_after is not None:
        motion = motion.parked(cfg.park_after, np.array(cfg.park_to), cfg.park_duration)
    return motion


def make_track(cfg: ObstacleConfig) -> ObstacleTrack:
    """The :class:`ObstacleTrack` an obstacle config describes (sphere, capsule or box around its motion)."""
    region = BodyRegion.parse(cfg.region) if cfg.region is not None else None
    motion = make_motion(cfg.motion)
    if cfg.shape == "capsule":
        assert cfg.radius is not None
        if cfg.endpoints is not None:
            a, b = (np.array(e, dtype=float) for e in cfg.endpoints)
            segment, offset = b - a, 0.5 * (a + b)
        else:
            assert cfg.axis is not None and cfg.length is not None
            u = np.array(cfg.axis, dtype=float)
            segment, offset = cfg.length * u / np.linalg.norm(u), np.zeros(3)
        return ObstacleTrack(cfg.name, motion, cfg.radius, cfg.detected, region, segment=segment, offset=offset)
    if cfg.shape == "box":
        assert cfg.size is not None
        if cfg.quat is not None:
            rot = quat_to_rotmat(quat_normalize(np.array(cfg.quat, dtype=float)))
        else:
            rot = rpy_rotation(np.array(cfg.rpy if cfg.rpy is not None else [0.0, 0.0, 0.0], dtype=float))
        return ObstacleTrack(
            cfg.name, motion, 0.0, cfg.detected, region, half_extents=np.array(cfg.size) / 2.0, rotation=rot
        )
    assert cfg.radius is not None
    return ObstacleTrack(cfg.name, motion, cfg.radius, cfg.detected, region)


def conveyor_goal(conv: ConveyorConfig, slot: int) -> MovingGoal:
    """The moving goal of a conveyor slot: chassis point + slot offset, constant belt velocity."""
    if not 0 <= slot < len(conv.slots):
        raise ScenarioError(f"conveyor_slot {slot}: expected an index below {len(conv.slots)}")
    start = np.array(conv.start) + np.array(conv.slots[slot])
    vel = np.array(conv.velocity)

    def goal(t: float) -> tuple[FloatArray, FloatArray]:
        return start + vel * t, vel

    return goal


@dataclass
class ScenarioSetup:
    """Everything built from one config, ready to run."""

    config: ScenarioConfig
    robot: RobotModel
    demos: list[Demonstration]
    controller: Controller
    scene: ObstacleScene
    cell: SimCell
    plant: MuJoCoPlant

    @property
    def model(self) -> SimModel:
        """The compiled MuJoCo scene (for videos)."""
        return self.cell.model

    @property
    def ground_truth(self) -> GroundTruth:
        """Places the true obstacles in the plant and measures clearances and contacts."""
        return self.cell.ground_truth

    @property
    def physical(self) -> tuple[PhysicalBody, ...]:
        """The spheres that are physical bodies on springs (ISO/TS 15066 body model)."""
        return self.cell.physical

    @property
    def nominal_duration(self) -> float:
        """Sum of the demonstrations' durations [s]."""
        return float(sum(d.duration for d in self.demos))


def build(config: ScenarioConfig) -> ScenarioSetup:
    """Instantiate a scenario. Raises :class:`ScenarioError` naming the part that is wrong."""
    try:
        return _build(config)
    except ScenarioError:
        raise
    except PliantError as exc:
        raise ScenarioError(f"scenario {config.name!r}: {exc}") from exc


def _build(cfg: ScenarioConfig) -> ScenarioSetup:
    robot = RobotModel(cfg.robot, armature=cfg.plant.armature)
    desc = robot.description
    start_q = np.array(cfg.start_q) if cfg.start_q is not None else desc.start_q.copy()
    demos = [Demonstration.from_npz(demo_path(m.demo)) for m in cfg.task]
    dmp_params = cfg.dmp.to_params()
    dmps = [VirtualDMP.learn(d, dmp_params) for d in demos]
    goals: list[object] = []
    for m in cfg.task:
        if m.goal.conveyor_slot is not None:
            if cfg.conveyor is None:
                raise ScenarioError(f"scenario {cfg.name!r}: a conveyor_slot goal needs a 'conveyor' section")
            goals.append(conveyor_goal(cfg.conveyor, m.goal.conveyor_slot))
        else:
            goals.append(None if m.goal.point is None else np.array(m.goal.point))
    avoid = cfg.avoidance.to_params() if cfg.avoidance is not None else None
    ctrl_params = cfg.controller.to_params()
    if desc.gains:  # the robot's nominal impedance unless the scenario sets it
        gains = {k: np.array(v) for k, v in desc.gains.items() if k not in cfg.controller.model_fields_set}
        ctrl_params = replace(ctrl_params, **gains)
    controller = Controller(
        robot,
        dmps,
        ctrl_params,
        avoidance=avoid,
        safety=cfg.safety.to_params(),
        dt=cfg.plant.control_dt,
        goals=goals,  # type: ignore[arg-type]
        estimator=_estimator_params(cfg),
    )
    tracks = [make_track(o) for o in cfg.obstacles]
    human: HumanWorker | None = cfg.human.to_params() if cfg.human is not None else None
    scene = ObstacleScene(
        tracks,
        human,
        human_detected=cfg.human.detected if cfg.human else True,
        human_undetected=tuple(cfg.human.undetected) if cfg.human else (),
        human_floor=cfg.human.floor if cfg.human else 0.0,
        workbench_height=0.0 if cfg.workbench else None,
        perception=cfg.perception.to_params(),
    )
    physical_names = {o.name for o in cfg.obstacles if o.physical}
    if cfg.human is not None:
        unknown = set(cfg.human.physical) - set(human.names if human else ())
        if unknown:
            raise ScenarioError(f"human.physical: unknown sphere names {sorted(unknown)}")
        physical_names |= {f"human/{n}" for n in cfg.human.physical}
    p = cfg.plant
    options: PlantOptions = p.to_params(floor=cfg.workbench)
    t0 = scene.truth(0.0)
    spheres = [
        SphereBody(
            name,
            float(t0.sphere_radii[slot]),
            _physical_region(name, scene.sphere_regions[slot]) if name in physical_names else None,
            bool(scene.detected_spheres[slot]),
        )
        for slot, name in enumerate(scene.sphere_names)
    ]
    boxes = {"chassis": np.array(cfg.conveyor.size) / 2.0} if cfg.conveyor is not None else None
    capsules = [CapsuleBody(tr.name, tr.radius, _vec3(tr.segment), tr.detected) for tr in scene.tracks if tr.is_capsule]
    solids = [
        BoxBody(tr.name, _vec3(tr.half_extents), _quat(tr.rotation), tr.detected) for tr in scene.tracks if tr.is_box
    ]
    cell = build_cell(
        spheres,
        options,
        boxes,
        furniture=scenario_furniture(cfg),
        capsules=capsules,
        solids=solids,
        columns=scene.columns,
        robot=desc,
    )
    try:
        plant = cell.make_plant(p.control_dt, start_q)
    except ConfigError as exc:
        raise ScenarioError(f"scenario {cfg.name!r}: plant.{exc}") from exc
    return ScenarioSetup(cfg, robot, demos, controller, scene, cell, plant)


def _estimator_params(cfg: ScenarioConfig) -> EstimatorParams | None:
    """The controller's estimator: the ``estimation`` section, whose measurement noise defaults to the simulated
    sensor's ``perception.noise_std`` when the config does not set it (and the sensor is noisy)."""
    if cfg.estimation is None:
        return None
    noise = float(cfg.perception.noise_std)
    if "measurement_std" not in cfg.estimation.model_fields_set and noise > 0.0:
        return EstimatorParams(**{**cfg.estimation.params_kwargs(), "measurement_std": noise})
    params: EstimatorParams = cfg.estimation.to_params()
    return params


def _vec3(v: FloatArray | None) -> tuple[float, float, float]:
    assert v is not None
    return float(v[0]), float(v[1]), float(v[2])


def _quat(rot: FloatArray | None) -> tuple[float, float, float, float]:
    q = rotmat_to_quat(np.eye(3) if rot is None else rot)
    return float(q[0]), float(q[1]), float(q[2]), float(q[3])


def _physical_region(name: str, region: BodyRegion | None) -> BodyRegion:
    if region is None:
        raise ScenarioError(f"obstacle {name!r}: a physical body needs an ISO/TS 15066 region")
    return region
