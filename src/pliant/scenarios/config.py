"""Scenario configuration: YAML files validated by pydantic, with ``a.b=value`` overrides.

A config says everything a run needs: plant, controller, DMP and avoidance parameters, the task (a
sequence of shipped demonstrations with fixed or conveyor-borne goals), the obstacles and their motions,
the human worker, perception faults, pushes, and the thresholds its checks use.

The parameter sections (``plant``, ``controller``, ``dmp``, ``avoidance``, ``safety``, ``perception``,
``estimation``, ``human``) are generated from the parameter dataclasses themselves
(:mod:`pliant.scenarios.params_section`): every dataclass field can be set from YAML and by ``--set``, and the
dataclass's own validation runs when the config is loaded. ``checks`` is the scenario's typed :class:`Checks`
model. An unknown key anywhere is an error that lists the allowed keys.
"""

from __future__ import annotations

import copy
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Generic, TypeVar

import yaml
from pydantic import Field, ValidationError, model_validator

from pliant.avoidance.params import AvoidanceParams
from pliant.control.params import ControllerParams, SafetyParams
from pliant.dmp.params import DMPParams
from pliant.errors import ScenarioError
from pliant.estimation.params import EstimatorParams
from pliant.perception.human import HumanWorker
from pliant.perception.sensor import PerceptionModel
from pliant.scenarios.obstacle_config import (
    MOTION_KEYS,
    PARK_KEYS,
    SHAPE_KEYS,
    MotionConfig,
    ObstacleConfig,
    Vec3,
)
from pliant.scenarios.params_section import ParamsSection, StrictSection, params_section
from pliant.sim.scene import PlantOptions

# the obstacle models live in obstacle_config.py; they are part of this module's API too
__all__ = [
    "MOTION_KEYS", "PARK_KEYS", "SHAPE_KEYS", "Checks", "ConveyorConfig", "GoalConfig", "MotionConfig",
    "MovementConfig", "ObstacleConfig", "PushConfig", "ScenarioConfig", "Vec2", "Vec3", "VideoConfig",
    "apply_overrides", "checks_model", "config_path", "load_yaml", "validate",
]  # fmt: skip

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
    detected: bool = Field(True, description="the perception sees the worker (false: every sphere is missed)")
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
    EstimationConfig: TypeAlias = Any
    HumanConfig: TypeAlias = Any
else:
    #: The simulated plant: :class:`~pliant.sim.scene.PlantOptions` (``floor`` is ``workbench``) + ``control_dt``.
    PlantConfig = params_section(PlantOptions, exclude=("floor",), base=_PlantExtra)
    ControllerConfig = params_section(ControllerParams)
    DMPConfig = params_section(DMPParams)
    AvoidanceConfig = params_section(AvoidanceParams)
    SafetyConfig = params_section(SafetyParams)
    PerceptionConfig = params_section(PerceptionModel)
    EstimationConfig = params_section(EstimatorParams)
    #: The human worker: every :class:`~pliant.perception.human.HumanWorker` field + floor, perception, physics.
    HumanConfig = params_section(HumanWorker, base=_HumanExtra)


class PushConfig(_Strict):
    """An external force at the flange (an unperceived push) over [start, end)."""

    start: float = Field(description="the push begins [s]")
    end: float = Field(description="the push ends (exclusive) [s]")
    force: Vec3 = Field(description="the force on the flange, world frame [N]")


class ConveyorConfig(_Strict):
    """A chassis on a conveyor: the moving goal of eq. (15)."""

    start: Vec3 = Field(description="chassis reference point at t = 0 [m]")
    velocity: Vec3 = Field(description="[m/s]")
    slots: list[Vec3] = Field(description="goal offsets from the chassis point, one per placing DMP [m]")
    size: Vec3 = Field([0.3, 0.2, 0.05], description="chassis box size (drawn) [m]")


class GoalConfig(_Strict):
    """Goal of one movement: the demonstrated one, a fixed point, or a conveyor slot (moving)."""

    point: Vec3 | None = Field(None, description="a fixed goal position of the flange [m] (null: the demonstrated one)")
    conveyor_slot: int | None = Field(None, description="index into conveyor.slots: a goal that rides the belt")


class MovementConfig(_Strict):
    """One movement of the task: a demonstration learned as a DMP, and its goal."""

    demo: str = Field(
        description="a .npz demonstration: next to the scenario file, else a shipped one (scenarios/demos), else a path"
    )
    goal: GoalConfig = Field(default_factory=lambda: GoalConfig(), description="the goal of this movement")


class VideoConfig(_Strict):
    """Options of ``--video``."""

    camera: str = Field("auto", description="MuJoCo camera name, or auto (fitted to the robot and obstacles)")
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

    name: str = Field(description="the scenario's name; a shipped scenario's name selects its checks and report")
    description: str = Field("", description="one line on what happens")
    duration: float = Field(gt=0, le=86400.0, allow_inf_nan=False, description="simulated time, at most a day [s]")
    robot: str = Field(
        "iiwa14",
        min_length=1,
        description="the robot: a shipped one (iiwa14, fr3) or a robot description YAML (docs/robots.md), "
        "relative to the scenario file",
    )
    start_q: Annotated[list[float], Field(min_length=7, max_length=7)] | None = Field(
        None, description="the robot's joint angles at t = 0 [rad] (null: the robot description's start_q)"
    )
    plant: PlantConfig = Field(default_factory=lambda: PlantConfig(), description="the simulated plant")
    controller: ControllerConfig = Field(
        default_factory=lambda: ControllerConfig(), description="the impedance controller's gains"
    )
    dmp: DMPConfig = Field(default_factory=lambda: DMPConfig(), description="the virtual DMP of every movement")
    avoidance: AvoidanceConfig | None = Field(
        default_factory=lambda: AvoidanceConfig(), description="the full-body avoidance; null: avoidance off"
    )
    safety: SafetyConfig = Field(default_factory=lambda: SafetyConfig(), description="the safety layer's limits")
    task: list[MovementConfig] = Field(min_length=1, description="the movements, run in order (at least one)")
    obstacles: list[ObstacleConfig] = Field(default_factory=list, description="the obstacles and their motions")
    human: HumanConfig | None = Field(None, description="a human worker covered by spheres (null: none)")
    perception: PerceptionConfig = Field(
        default_factory=lambda: PerceptionConfig(), description="the obstacle sensor: rate, latency, noise, faults"
    )
    estimation: EstimationConfig | None = Field(
        default_factory=lambda: EstimationConfig(),
        description="the controller's obstacle state estimator (null: obstacles are used as sensed and aged)",
    )
    pushes: list[PushConfig] = Field(default_factory=list, description="unperceived forces on the flange")
    conveyor: ConveyorConfig | None = Field(None, description="a chassis on a belt: moving goals (null: none)")
    workbench: bool = Field(True, description="the workbench plane z = 0: a contact surface and an obstacle")
    checks: ChecksT = Field(description="the thresholds of the report's checks (see `checks` below)")
    video: VideoConfig = Field(default_factory=lambda: VideoConfig(), description="options of `pliant run --video`")

    @model_validator(mode="before")
    @classmethod
    def _default_checks(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("checks") is None:
            data = {**data, "checks": {}}
        return data


# -- loading and overrides --------------------------------------------------------------------------
def config_path(name: str) -> Path:
    """The shipped YAML file of a registered scenario (``scenarios/configs/<name>.yaml``)."""
    return Path(str(resources.files("pliant.scenarios") / "configs" / f"{name}.yaml"))


def load_yaml(path: str | Path) -> dict[str, Any]:
    """The mapping of a scenario YAML file (not yet validated: see :func:`validate`).

    Raises:
        ScenarioError: the file is missing, unreadable, not UTF-8 text, not YAML, or not a mapping.
    """
    path = Path(path)
    if not path.is_file():
        what = "a folder" if path.is_dir() else "nothing"
        raise ScenarioError(f"scenario file not found: expected a YAML file at {path}, found {what}")
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read the scenario file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise ScenarioError(f"{path}: expected a UTF-8 YAML text file, got binary data") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(f"{path}: invalid YAML{where}: {problem}") from None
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
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError as exc:
            problem = getattr(exc, "problem", None) or "not a YAML value"
            raise ScenarioError(f"override {item!r}: the value {raw!r} is not valid YAML ({problem})") from None
        parts = key.strip().split(".")
        if not all(p.strip() for p in parts):
            raise ScenarioError(f"override {item!r}: expected the form key.sub=value with non-empty keys")
        parts = [p.strip() for p in parts]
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
