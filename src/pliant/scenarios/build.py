"""Build every part of a run from a validated :class:`ScenarioConfig`: robot, DMPs, controller, scene, plant."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

import mujoco
import numpy as np

from pliant._types import FloatArray
from pliant.avoidance.params import AvoidanceParams
from pliant.body.iso15066 import BodyRegion, effective_mass, stiffness
from pliant.control.controller import Controller, MovingGoal
from pliant.control.params import ControllerParams, SafetyParams
from pliant.dmp.demonstration import Demonstration
from pliant.dmp.params import DMPParams
from pliant.dmp.virtual import VirtualDMP
from pliant.errors import ConfigError, PliantError, ScenarioError
from pliant.perception.human import HumanWorker
from pliant.perception.motion import Conveyor, Motion, Sinusoid, Static, Waypoints
from pliant.perception.scene import ObstacleScene, ObstacleTrack
from pliant.perception.sensor import PerceptionModel
from pliant.robot.model import RobotModel
from pliant.scenarios.config import ConveyorConfig, MotionConfig, ScenarioConfig
from pliant.sim.plant import MuJoCoPlant
from pliant.sim.scene import PlantOptions, SceneBuilder

T = TypeVar("T")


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
class PhysicalBody:
    """A sphere that exists in MuJoCo as a mass on a spring (ISO/TS 15066 body model)."""

    slot: int  # truth sphere slot
    name: str  # MuJoCo body name
    region: BodyRegion
    body_id: int = -1
    geom_id: int = -1


@dataclass
class ScenarioSetup:
    """Everything built from one config, ready to run."""

    config: ScenarioConfig
    robot: RobotModel
    demos: list[Demonstration]
    controller: Controller
    scene: ObstacleScene
    model: mujoco.MjModel
    plant: MuJoCoPlant
    mocap_names: list[str]  # per truth sphere slot (virtual body, or the anchor of a physical one)
    physical: list[PhysicalBody] = field(default_factory=list)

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


def _params(cls: type[T], data: dict[str, Any], section: str) -> T:
    """Instantiate a parameter dataclass from a config section; unknown keys name the allowed ones."""
    allowed = {f.name for f in fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ScenarioError(f"{section}.{unknown[0]}: unknown key; expected one of {sorted(allowed)}")
    return cls(**data)


def _build(cfg: ScenarioConfig) -> ScenarioSetup:
    robot = RobotModel(armature=cfg.plant.armature)
    demos = [Demonstration.from_npz(demo_path(m.demo)) for m in cfg.task]
    dmp_params = _params(DMPParams, cfg.dmp, "dmp")
    dmps = [VirtualDMP.learn(d, dmp_params) for d in demos]
    goals: list[object] = []
    for m in cfg.task:
        if m.goal.conveyor_slot is not None:
            if cfg.conveyor is None:
                raise ScenarioError(f"scenario {cfg.name!r}: a conveyor_slot goal needs a 'conveyor' section")
            goals.append(conveyor_goal(cfg.conveyor, m.goal.conveyor_slot))
        else:
            goals.append(None if m.goal.point is None else np.array(m.goal.point))
    avoid = _params(AvoidanceParams, cfg.avoidance, "avoidance") if cfg.avoidance is not None else None
    controller = Controller(
        robot,
        dmps,
        _params(ControllerParams, cfg.controller, "controller"),
        avoidance=avoid,
        safety=_params(SafetyParams, cfg.safety, "safety"),
        dt=cfg.plant.control_dt,
        goals=goals,  # type: ignore[arg-type]
    )
    tracks = [
        ObstacleTrack(
            o.name,
            make_motion(o.motion),
            o.radius,
            detected=o.detected,
            region=BodyRegion.parse(o.region) if o.region is not None else None,
        )
        for o in cfg.obstacles
    ]
    human = None
    if cfg.human is not None:
        h = cfg.human
        human = HumanWorker(
            start=np.array(h.start),
            work_position=np.array(h.work_position),
            reach_target=np.array(h.reach_target),
            heading=h.heading,
            arm=h.arm,
            t_enter=h.t_enter,
            walk_speed=h.walk_speed,
            reach_speed=h.reach_speed,
            reach_pause=h.reach_pause,
            work_amplitude=h.work_amplitude,
            work_frequency=h.work_frequency,
        )
    scene = ObstacleScene(
        tracks,
        human,
        human_detected=cfg.human.detected if cfg.human else True,
        human_undetected=tuple(cfg.human.undetected) if cfg.human else (),
        human_floor=cfg.human.floor if cfg.human else 0.0,
        workbench_height=0.0 if cfg.workbench else None,
        perception=PerceptionModel(
            rate=cfg.perception.rate,
            latency=cfg.perception.latency,
            noise_std=cfg.perception.noise_std,
            dropout=cfg.perception.dropout,
            seed=cfg.perception.seed,
        ),
    )
    physical_names = {o.name for o in cfg.obstacles if o.physical}
    if cfg.human is not None:
        unknown = set(cfg.human.physical) - set(human.names if human else ())
        if unknown:
            raise ScenarioError(f"human.physical: unknown sphere names {sorted(unknown)}")
        physical_names |= {f"human/{n}" for n in cfg.human.physical}
    p = cfg.plant
    options = PlantOptions(
        timestep=p.timestep,
        armature=p.armature,
        joint_damping=p.joint_damping,
        joint_friction=p.joint_friction,
        payload_mass=p.payload_mass,
        floor=cfg.workbench,
    )
    builder = SceneBuilder(options)
    t0 = scene.truth(0.0)
    mocap_names: list[str] = []
    physical: list[PhysicalBody] = []
    for slot, name in enumerate(scene.sphere_names):
        body = name.replace("/", "_")
        radius = float(t0.sphere_radii[slot])
        region = scene.sphere_regions[slot]
        if name in physical_names:
            if region is None:
                raise ScenarioError(f"obstacle {name!r}: a physical body needs an ISO/TS 15066 region")
            builder.add_compliant_sphere(body, radius, effective_mass(region), stiffness(region))
            mocap_names.append(body + "_anchor")
            physical.append(PhysicalBody(slot, body, region))
        else:
            seen = bool(scene.detected_spheres[slot])
            rgba = (0.2, 0.5, 0.9, 0.45) if seen else (0.9, 0.6, 0.2, 0.45)
            builder.add_virtual_sphere(body, radius, rgba=rgba)
            mocap_names.append(body)
    if cfg.conveyor is not None:
        builder.add_virtual_box("chassis", np.array(cfg.conveyor.size) / 2.0)
    model = builder.compile()
    for pb in physical:
        pb.body_id = model.body(pb.name).id
        pb.geom_id = model.geom(pb.name + "_geom").id
    try:
        plant = MuJoCoPlant(model, p.control_dt, robot.description.joint_names)
    except ConfigError as exc:
        raise ScenarioError(f"scenario {cfg.name!r}: plant.{exc}") from exc
    plant.reset(np.array(cfg.start_q))
    return ScenarioSetup(cfg, robot, demos, controller, scene, model, plant, mocap_names, physical)
