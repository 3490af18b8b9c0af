"""The robot description file: a small YAML beside the URDF that says what a URDF cannot.

A URDF gives the kinematics, inertias and limits; pliant also needs to know which frame is the base and which the
flange, the capsule cover of the links (paper Sec. III-C), which link is the "elbow" of the reports, the rotor
armature, the pairs used by the optional self-collision avoidance, and a start configuration. This module reads and
validates that file (its *form*); :class:`pliant.robot.description.RobotDescription` checks it against the URDF
(its *content*: frame and link names, the joint count) through Pinocchio.

Example (``src/pliant/robot/assets/iiwa14.yaml``)::

    name: iiwa14
    urdf: iiwa14.urdf               # relative to this file
    base_frame: iiwa_link_0
    flange_frame: iiwa_link_ee
    elbow_link: iiwa_link_4
    armature: 0.1                   # [kg m^2], one value or one per joint
    start_q: [0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]
    capsules:
      - {name: C1, link: iiwa_link_2, a: [0, 0, 0], b: [0, 0.2045, 0], radius: 0.135, weight: 1}
      - {name: C2, link: iiwa_link_3, frames: [iiwa_link_3, iiwa_link_4], radius: 0.12, weight: 1}
    self_collision_pairs: [[C1, C5], [C1, C6]]
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Annotated, Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from pliant.errors import ModelError

#: The robots shipped with pliant (``src/pliant/robot/assets/<name>.yaml``).
SHIPPED_ROBOTS = ("iiwa14", "fr3")

#: The robot of a scenario or model that names none.
DEFAULT_ROBOT = "iiwa14"

_Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class CapsuleEntry(_Strict):
    """One capsule of the cover: fixed in ``link``, given by link-local endpoints ``a``, ``b`` or by two frames."""

    name: str = Field(min_length=1, description="the capsule's name (unique)")
    link: str = Field(min_length=1, description="the URDF link that carries it")
    a: _Vec3 | None = Field(None, description="first endpoint in the link frame [m]")
    b: _Vec3 | None = Field(None, description="second endpoint in the link frame [m]")
    frames: Annotated[list[str], Field(min_length=2, max_length=2)] | None = Field(
        None, description="instead of a, b: two URDF frames whose origins (fixed in the link) are the endpoints"
    )
    radius: float = Field(gt=0.0, le=1.0, allow_inf_nan=False, description="radius [m]")
    weight: float = Field(1.0, gt=0.0, allow_inf_nan=False, description="weight w_i of the harmonic mean, eq. (12)")

    @model_validator(mode="after")
    def _one_form(self) -> CapsuleEntry:
        points = self.a is not None and self.b is not None
        if points == (self.frames is not None) or (self.a is None) != (self.b is None):
            raise ValueError(f"capsule {self.name}: expected either both endpoints a, b or two frames, not both")
        return self


class GainsEntry(_Strict):
    """The robot's nominal Cartesian impedance, where it differs from pliant's defaults (docs/algorithm.md §4)."""

    stiffness: Annotated[list[float], Field(min_length=6, max_length=6)] | None = Field(
        None, description="K: 3 translational [N/m], 3 rotational [Nm/rad]"
    )
    damping: Annotated[list[float], Field(min_length=6, max_length=6)] | None = Field(
        None, description="D: 3 translational [Ns/m], 3 rotational [Nms/rad]"
    )


class RobotSpec(_Strict):
    """The validated content of a robot description YAML (paths resolved against the file's folder)."""

    name: str = Field(min_length=1, description="the robot's name")
    urdf: Path = Field(description="the URDF, relative to the YAML file")
    base_frame: str = Field(min_length=1, description="the URDF frame fixed to the world at the robot's base")
    flange_frame: str = Field(min_length=1, description="the controlled frame (the flange) on the last link")
    elbow_link: str = Field(min_length=1, description="the link logged and plotted as the elbow")
    armature: float | Annotated[list[float], Field(min_length=1)] = Field(
        0.1, description="rotor inertia added to every joint in model and plant [kg m^2] (one value or per joint)"
    )
    start_q: list[float] = Field(description="a start configuration [rad], one value per joint")
    capsules: list[CapsuleEntry] = Field(min_length=1, description="the capsule cover of the links")
    self_collision_pairs: list[Annotated[list[str], Field(min_length=2, max_length=2)]] = Field(
        default_factory=list, description="capsule-name pairs of the optional self-collision avoidance (§6.7)"
    )
    gains: GainsEntry | None = Field(None, description="the nominal impedance, where it differs from the defaults")
    visual_radii: list[float] | None = Field(
        None, description="radius [m] of the drawn link bodies from the base link on (drawn only)"
    )
    source: Path = Field(Path(), description="the YAML file this came from (set by the loader)")

    @model_validator(mode="after")
    def _unique_capsules(self) -> RobotSpec:
        names = [c.name for c in self.capsules]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"capsule names must be unique, repeated: {dup}")
        unknown = sorted({n for pair in self.self_collision_pairs for n in pair} - set(names))
        if unknown:
            raise ValueError(f"self_collision_pairs name unknown capsules {unknown}; the capsules are {names}")
        return self


def shipped_robot_path(name: str) -> Path:
    """The description YAML of a shipped robot (``pliant/robot/assets/<name>.yaml``)."""
    return Path(str(resources.files("pliant.robot") / "assets" / f"{name}.yaml"))


def resolve_robot(robot: str | Path | None) -> Path:
    """The description YAML a robot reference names: a shipped robot's name, a ``.yaml`` path, or a ``.urdf`` path
    with its ``.yaml`` beside it (same stem); ``None`` is :data:`DEFAULT_ROBOT`.

    Raises:
        ModelError: no such robot or file.
    """
    if robot is None:
        robot = DEFAULT_ROBOT
    text = str(robot)
    if text in SHIPPED_ROBOTS:
        return shipped_robot_path(text)
    path = Path(text).expanduser()
    if path.suffix.lower() == ".urdf":
        if not path.is_file():
            raise ModelError(f"URDF not found: expected a file at {path}")
        beside = path.with_suffix(".yaml")
        if not beside.is_file():
            raise ModelError(
                f"{path}: expected a robot description YAML beside the URDF at {beside} "
                "(base and flange frames, capsule cover: docs/robots.md)"
            )
        return beside
    if path.suffix.lower() in (".yaml", ".yml") or path.is_file():
        if not path.is_file():
            raise ModelError(f"robot description not found: expected a YAML file at {path}")
        return path
    raise ModelError(f"unknown robot {text!r}: expected one of {list(SHIPPED_ROBOTS)} or a path to a robot YAML")


def load_robot_spec(robot: str | Path | None = None) -> RobotSpec:
    """Read and validate a robot description YAML (see :func:`resolve_robot` for what ``robot`` may be).

    Raises:
        ModelError: the file is missing, not YAML, or does not match the schema (the message names the field).
    """
    path = resolve_robot(robot)
    try:
        data: Any = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ModelError(f"{path}: cannot read the robot description ({exc})") from None
    if not isinstance(data, dict):
        raise ModelError(f"{path}: expected a YAML mapping, got {type(data).__name__}")
    try:
        spec = RobotSpec.model_validate({**data, "source": path})
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "(top level)"
        raise ModelError(f"{path}: {where}: {first['msg']}") from None
    urdf = spec.urdf if spec.urdf.is_absolute() else (path.parent / spec.urdf)
    if not urdf.is_file():
        raise ModelError(f"{path}: URDF not found: expected a file at {urdf}")
    return spec.model_copy(update={"urdf": urdf.resolve()})
