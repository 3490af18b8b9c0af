"""Scenario configuration: YAML files validated by pydantic, with ``a.b=value`` overrides.

A config says everything a run needs: plant, controller, DMP and avoidance parameters, the task (a
sequence of shipped demonstrations with fixed or conveyor-borne goals), the obstacles and their motions,
the human worker, perception faults, pushes, and the thresholds its checks use.

The parameter sections (``plant``, ``controller``, ``dmp``, ``avoidance``, ``safety``, ``perception``,
``human``) are generated from the parameter dataclasses themselves (:mod:`pliant.scenarios.params_section`):
every dataclass field can be set from YAML and by ``--set``, and the dataclass's own validation runs when
the config is loaded. ``checks`` is the scenario's typed :class:`Checks` model. An unknown key anywhere
is an error that lists the allowed keys.
"""

from __future__ import annotations

import copy
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Generic, Literal, TypeVar

import yaml
from pydantic import Field, ValidationError, model_validator

from pliant.avoidance.params import AvoidanceParams
from pliant.control.params import ControllerParams, SafetyParams
from pliant.dmp.params import DMPParams
from pliant.errors import ScenarioError
from pliant.perception.human import HumanWorker
from pliant.perception.sensor import PerceptionModel
from pliant.scenarios.params_section import ParamsSection, StrictSection, params_section
from pliant.sim.scene import PlantOptions

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]

_Strict = StrictSection


# -- parameter sections: the dataclasses' own field lists -------------------------------------------
class _PlantExtra(ParamsSection):
    """Plant fields that are not :class:`~pliant.sim.scene.PlantOptions` (``floor`` is ``workbench``)."""

    EXTRA: ClassVar[tuple[str, ...]] = ("control_dt",)
    control_dt: float = Field(0.001, gt=0, le=0.01, description="control period [s], multiple of timestep")


class _HumanExtra(ParamsSection):
    """Scenario-level fields of the human worker (perception and physics), beside :class:`HumanWorker`'s."""

    EXTRA: ClassVar[tuple[str, ...]] = ("floor", "detected", "undetected", "physical")
    floor: float = Field(0.0, description="height of the floor the worker stands on [m] (bench top is 0)")
    detected: bool = True
    undetected: list[str] = Field(default_factory=list, description="spheres the perception misses")
    physical: list[str] = Field(default_factory=list, description="spheres that are physical spring bodies")


if TYPE_CHECKING:  # generated models: to a type checker, their fields are the dataclasses' (checked at run time)
    from typing import TypeAlias

    PlantConfig: TypeAlias = Any
    ControllerConfig: TypeAlias = Any
    DMPConfig: TypeAlias = Any
    AvoidanceConfig: TypeAlias = Any
    SafetyConfig: TypeAlias = Any
    PerceptionConfig: TypeAlias = Any
    HumanConfig: TypeAlias = Any
else:
    #: The simulated plant: :class:`~pliant.sim.scene.PlantOptions` (``floor`` is ``workbench``) + ``control_dt``.
    PlantConfig = params_section(PlantOptions, exclude=("floor",), base=_PlantExtra)
    ControllerConfig = params_section(ControllerParams)
    DMPConfig = params_section(DMPParams)
    AvoidanceConfig = params_section(AvoidanceParams)
    SafetyConfig = params_section(SafetyParams)
    PerceptionConfig = params_section(PerceptionModel)
    #: The human worker: every :class:`~pliant.perception.human.HumanWorker` field + floor, perception, physics.
    HumanConfig = params_section(HumanWorker, base=_HumanExtra)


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


class VideoConfig(_Strict):
    """Options of ``--video``."""

    camera: str = Field("overview", description="MuJoCo camera name")
    fps: int = Field(30, gt=0, description="frames per second [1/s]")


class Checks(_Strict):
    """Thresholds every scenario's report checks (docs/algorithm.md §8); each scenario extends them.

    Every report also fails when any joint passes its position limit (by more than
    ``min_joint_limit_margin`` below zero) or when a contact force exceeds its ISO/TS 15066 limit.
    """

    min_perceived_clearance: float = Field(
        0.03, ge=0.0, description="true capsule distance to every perceived obstacle, the workbench too [m]"
    )
    goal_tolerance: float = Field(0.01, gt=0.0, description="settled flange distance to the goal [m]")
    settle_window: float = Field(
        0.5, gt=0.0, description="the settled error is the maximum over this last stretch of a movement [s]"
    )
    min_joint_limit_margin: float = Field(
        0.0, description="smallest allowed distance of q to a joint position limit [rad] (0: the limit itself)"
    )


ChecksT = TypeVar("ChecksT", bound=Checks)


class ScenarioConfig(_Strict, Generic[ChecksT]):
    """One simulated experiment; ``checks`` is the scenario's :class:`Checks` model."""

    name: str
    description: str = ""
    duration: float = Field(gt=0, description="simulated time [s]")
    start_q: Annotated[list[float], Field(min_length=7, max_length=7)]
    plant: PlantConfig = Field(default_factory=lambda: PlantConfig())
    controller: ControllerConfig = Field(default_factory=lambda: ControllerConfig())
    dmp: DMPConfig = Field(default_factory=lambda: DMPConfig())
    avoidance: AvoidanceConfig | None = Field(
        default_factory=lambda: AvoidanceConfig(), description="null: avoidance off"
    )
    safety: SafetyConfig = Field(default_factory=lambda: SafetyConfig())
    task: list[MovementConfig] = Field(min_length=1)
    obstacles: list[ObstacleConfig] = Field(default_factory=list)
    human: HumanConfig | None = None
    perception: PerceptionConfig = Field(default_factory=lambda: PerceptionConfig())
    pushes: list[PushConfig] = Field(default_factory=list)
    conveyor: ConveyorConfig | None = None
    workbench: bool = True
    checks: ChecksT
    video: VideoConfig = Field(default_factory=lambda: VideoConfig())

    @model_validator(mode="before")
    @classmethod
    def _default_checks(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("checks") is None:
            data = {**data, "checks": {}}
        return data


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


def checks_model(name: object) -> type[Checks]:
    """The :class:`Checks` model of a registered scenario (the base model for any other name)."""
    from pliant.scenarios import registry

    return registry.checks_model(str(name)) if name in registry.names() else Checks


def validate(data: dict[str, Any], checks: type[Checks] | None = None) -> ScenarioConfig[Any]:
    """Validate a config mapping; errors name every bad key and what was expected.

    Args:
        data: The config mapping (YAML with overrides applied).
        checks: The scenario's :class:`Checks` model; default: the registered scenario's of ``data["name"]``.

    Raises:
        ScenarioError: listing each bad key (``section.key: ...``); unknown keys list the allowed ones.
    """
    model = ScenarioConfig[checks or checks_model(data.get("name"))]  # type: ignore[misc, valid-type]
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        lines = [f"  {_where(err)}: {err['msg']}" for err in exc.errors()]
        name = data.get("name", "?")
        raise ScenarioError(f"invalid config for scenario {name!r}:\n" + "\n".join(lines)) from None


def _where(err: Any) -> str:
    """Dotted location of a validation error, down to the key it names."""
    loc = [str(x) for x in err["loc"]]
    ctx = err.get("ctx") or {}
    if err["type"] in ("unknown_key", "params_error") and "key" in ctx:
        loc.append(str(ctx["key"]))
    return ".".join(loc) or "<config>"
