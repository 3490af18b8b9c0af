"""Scenario configuration: YAML files validated by pydantic, with ``a.b=value`` overrides.

A config says everything a run needs: plant, controller, DMP and avoidance parameters, the task (a
sequence of shipped demonstrations with fixed or conveyor-borne goals), the obstacles and their motions,
the human worker, perception faults, pushes, and the thresholds its checks use. Unknown keys are errors.
"""

from __future__ import annotations

import copy
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from pliant.errors import ScenarioError

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=False)


class PlantConfig(_Strict):
    """The simulated plant: physics step, control period, rotor inertia, friction, unmodelled payload."""

    timestep: float = Field(0.001, gt=0, le=0.01, description="physics step [s]")
    control_dt: float = Field(0.001, gt=0, le=0.01, description="control period [s], multiple of timestep")
    armature: float = Field(0.1, ge=0, description="rotor inertia per joint, plant and model [kg m^2]")
    joint_damping: float = Field(0.5, ge=0, description="viscous joint friction [Nms/rad]")
    joint_friction: float = Field(0.0, ge=0, description="Coulomb joint friction [Nm]")
    payload_mass: float = Field(0.0, ge=0, description="unmodelled payload at the flange [kg]")


class MotionConfig(_Strict):
    """An obstacle trajectory. ``type`` picks which fields apply.

    - static: ``position``
    - sinusoid: ``a``, ``b`` (starts at a, reaches b at 1/(2f)), ``frequency`` [Hz], ``phase`` [rad]
    - centered: ``center`` P, ``amplitude`` a, ``direction`` u, ``frequency``: c(t) = P - a u cos(2 pi f t)
    - waypoints: ``times`` [s], ``points`` [m] (min-jerk between, at rest at each)
    - conveyor: ``position`` (start), ``velocity`` [m/s], ``t_start``, ``t_stop`` [s]
    Optional ``park_after`` [s] / ``park_to`` [m] / ``park_duration`` [s]: leave the scene.
    """

    type: Literal["static", "sinusoid", "centered", "waypoints", "conveyor"]
    position: Vec3 | None = None
    a: Vec3 | None = None
    b: Vec3 | None = None
    center: Vec3 | None = None
    direction: Vec3 | None = None
    amplitude: float | None = None
    frequency: float | None = None
    phase: float = 0.0
    times: list[float] | None = None
    points: list[Vec3] | None = None
    velocity: Vec3 | None = None
    t_start: float = 0.0
    t_stop: float = float("inf")
    park_after: float | None = None
    park_to: Vec3 | None = None
    park_duration: float = 0.0

    @model_validator(mode="after")
    def _fields_for_type(self) -> MotionConfig:
        need = {
            "static": ("position",),
            "sinusoid": ("a", "b", "frequency"),
            "centered": ("center", "direction", "amplitude", "frequency"),
            "waypoints": ("times", "points"),
            "conveyor": ("position", "velocity"),
        }[self.type]
        missing = [k for k in need if getattr(self, k) is None]
        if missing:
            raise ValueError(f"motion type {self.type!r} needs {missing}")
        if (self.park_after is None) != (self.park_to is None):
            raise ValueError("park_after and park_to go together")
        return self


class ObstacleConfig(_Strict):
    """A sphere obstacle: perceived or not, virtual (drawn only) or physical (touches the robot)."""

    name: str
    radius: float = Field(gt=0, description="[m]")
    motion: MotionConfig
    detected: bool = True
    physical: bool = False
    region: str | None = Field(None, description="ISO/TS 15066 body region (physical bodies need one)")

    @model_validator(mode="after")
    def _region_for_physical(self) -> ObstacleConfig:
        if self.physical and self.region is None:
            raise ValueError(f"obstacle {self.name!r}: a physical body needs an ISO/TS 15066 region")
        return self


class HumanConfig(_Strict):
    """The human worker (see :class:`pliant.perception.human.HumanWorker`)."""

    start: Vec2
    work_position: Vec2
    reach_target: Vec3
    heading: float | None = None
    arm: Literal["right", "left"] = "right"
    t_enter: float = 0.0
    walk_speed: float = 1.0
    reach_speed: float = 1.5
    reach_pause: float = 0.3
    work_amplitude: float = 0.03
    work_frequency: float = 1.0
    floor: float = Field(0.0, description="height of the floor the worker stands on [m] (bench top is 0)")
    detected: bool = True
    undetected: list[str] = Field(default_factory=list, description="spheres the perception misses")
    physical: list[str] = Field(default_factory=list, description="spheres that are physical spring bodies")


class PerceptionConfig(_Strict):
    rate: float = Field(1000.0, gt=0, description="[Hz]")
    latency: float = Field(0.0, ge=0, description="[s]")
    noise_std: float = Field(0.0, ge=0, description="[m]")
    dropout: float = Field(0.0, ge=0, le=1)
    seed: int = 0


class PushConfig(_Strict):
    """An external force at the flange (an unperceived push) over [start, end)."""

    start: float
    end: float
    force: Vec3 = Field(description="[N], world frame")


class ConveyorConfig(_Strict):
    """A chassis on a conveyor: the moving goal of eq. (15)."""

    start: Vec3 = Field(description="chassis reference point at t = 0 [m]")
    velocity: Vec3 = Field(description="[m/s]")
    slots: list[Vec3] = Field(description="goal offsets from the chassis point, one per placing DMP [m]")
    size: Vec3 = Field([0.3, 0.2, 0.05], description="chassis box size (drawn) [m]")


class GoalConfig(_Strict):
    """Goal of one movement: the demonstrated one, a fixed point, or a conveyor slot (moving)."""

    point: Vec3 | None = None
    conveyor_slot: int | None = None


class MovementConfig(_Strict):
    demo: str = Field(description="shipped demonstration file (scenarios/demos/*.npz) or a path")
    goal: GoalConfig = Field(default_factory=lambda: GoalConfig())


class ScenarioConfig(_Strict):
    """One simulated experiment."""

    name: str
    description: str = ""
    duration: float = Field(gt=0, description="simulated time [s]")
    start_q: Annotated[list[float], Field(min_length=7, max_length=7)]
    plant: PlantConfig = Field(default_factory=lambda: PlantConfig())
    controller: dict[str, Any] = Field(default_factory=dict, description="ControllerParams fields")
    dmp: dict[str, Any] = Field(default_factory=dict, description="DMPParams fields")
    avoidance: dict[str, Any] | None = Field(default_factory=dict, description="AvoidanceParams; null: off")
    safety: dict[str, Any] = Field(default_factory=dict, description="SafetyParams fields")
    task: list[MovementConfig] = Field(min_length=1)
    obstacles: list[ObstacleConfig] = Field(default_factory=list)
    human: HumanConfig | None = None
    perception: PerceptionConfig = Field(default_factory=lambda: PerceptionConfig())
    pushes: list[PushConfig] = Field(default_factory=list)
    conveyor: ConveyorConfig | None = None
    workbench: bool = True
    checks: dict[str, Any] = Field(default_factory=dict, description="thresholds used by the scenario's report")
    video: dict[str, Any] = Field(default_factory=dict, description="camera/fps options for --video")


# -- loading and overrides --------------------------------------------------------------------------
def config_path(name: str) -> Path:
    return Path(str(resources.files("pliant.scenarios") / "configs" / f"{name}.yaml"))


def load_yaml(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario config not found: expected a YAML file at {path}")
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: expected a YAML mapping at the top level, got {type(data).__name__}")
    return data


def apply_overrides(data: dict[str, Any], overrides: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """Apply ``key.sub=value`` overrides (value parsed as YAML; list items by index: ``obstacles.0.radius=0.1``)."""
    out = copy.deepcopy(data)
    for item in overrides:
        if "=" not in item:
            raise ScenarioError(f"override {item!r}: expected the form key.sub=value")
        key, raw = item.split("=", 1)
        value = yaml.safe_load(raw)
        parts = key.strip().split(".")
        node: Any = out
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            where = ".".join(parts[: depth + 1])
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise ScenarioError(f"override {key!r}: {where} expected a list index below {len(node)}")
                if last:
                    node[int(part)] = value
                else:
                    node = node[int(part)]
            elif isinstance(node, dict):
                if last:
                    node[part] = value
                else:
                    if node.get(part) is None:
                        node[part] = {}
                    node = node[part]
            else:
                raise ScenarioError(f"override {key!r}: {'.'.join(parts[:depth])} is a value, not a mapping")
    return out


def validate(data: dict[str, Any]) -> ScenarioConfig:
    """Validate a config mapping; errors name every bad key and what was expected."""
    try:
        return ScenarioConfig.model_validate(data)
    except ValidationError as exc:
        lines = []
        for err in exc.errors():
            loc = ".".join(str(x) for x in err["loc"])
            lines.append(f"  {loc}: {err['msg']}")
        name = data.get("name", "?")
        raise ScenarioError(f"invalid config for scenario {name!r}:\n" + "\n".join(lines)) from None
