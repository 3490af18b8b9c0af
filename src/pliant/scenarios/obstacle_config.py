"""The obstacles of a scenario file: their shapes (sphere, capsule, box) and the motions of their centres, validated
by pydantic with the keys each shape and each motion type takes (docs/scenarios.md). :mod:`pliant.scenarios.config`
uses them and exports them too."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator
from pydantic_core import PydanticCustomError

from pliant.body.iso15066 import BodyRegion
from pliant.errors import ConfigError
from pliant.scenarios.params_section import StrictSection

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]

_Strict = StrictSection


#: The keys each motion type takes (besides ``type`` and the parking keys of :data:`PARK_KEYS`).
MOTION_KEYS: dict[str, tuple[str, ...]] = {
    "static": ("position",),
    "sinusoid": ("a", "b", "frequency", "phase"),
    "centered": ("center", "amplitude", "direction", "frequency"),
    "waypoints": ("times", "points"),
    "conveyor": ("position", "velocity", "t_start", "t_stop"),
}
#: Keys every motion type takes: leave the scene after ``park_after``.
PARK_KEYS: tuple[str, ...] = ("park_after", "park_to", "park_duration")
#: The keys of :data:`MOTION_KEYS` a motion type cannot do without.
_MOTION_NEEDS: dict[str, tuple[str, ...]] = {
    "static": ("position",),
    "sinusoid": ("a", "b", "frequency"),
    "centered": ("center", "direction", "amplitude", "frequency"),
    "waypoints": ("times", "points"),
    "conveyor": ("position", "velocity"),
}


class MotionConfig(_Strict):
    """An obstacle trajectory. ``type`` picks which keys apply; any other key is an error.

    - static: ``position``
    - sinusoid: ``a``, ``b`` (starts at a, reaches b at 1/(2f)), ``frequency`` [Hz], ``phase`` [rad]
    - centered: ``center`` P, ``amplitude`` a, ``direction`` u, ``frequency``: c(t) = P - a u cos(2 pi f t)
    - waypoints: ``times`` [s], ``points`` [m] (min-jerk between, at rest at each)
    - conveyor: ``position`` (start), ``velocity`` [m/s], ``t_start``, ``t_stop`` [s]
    Every type: optional ``park_after`` [s] / ``park_to`` [m] / ``park_duration`` [s]: leave the scene.
    """

    type: Literal["static", "sinusoid", "centered", "waypoints", "conveyor"] = Field(
        description="static | sinusoid | centered | waypoints | conveyor"
    )
    position: Vec3 | None = Field(None, description="static: the centre; conveyor: the centre at t_start [m]")
    a: Vec3 | None = Field(None, description="sinusoid: the centre at t = 0 (phase 0) [m]")
    b: Vec3 | None = Field(None, description="sinusoid: the centre half a period later [m]")
    center: Vec3 | None = Field(None, description="centered: the middle P of the oscillation [m]")
    direction: Vec3 | None = Field(None, description="centered: the direction u of the oscillation (normalised) [-]")
    amplitude: float | None = Field(None, description="centered: the amplitude a [m]")
    frequency: float | None = Field(None, description="sinusoid, centered: the frequency f [Hz]")
    phase: float = Field(0.0, description="sinusoid: the phase at t = 0 [rad]")
    times: list[float] | None = Field(None, description="waypoints: increasing times, one per point [s]")
    points: list[Vec3] | None = Field(None, description="waypoints: the centres, at rest at each [m]")
    velocity: Vec3 | None = Field(None, description="conveyor: the constant velocity [m/s]")
    t_start: float = Field(0.0, description="conveyor: start of the motion [s]")
    t_stop: float = Field(float("inf"), description="conveyor: end of the motion (it stays there) [s]")
    park_after: float | None = Field(None, description="leave the scene from this time on [s] (with park_to)")
    park_to: Vec3 | None = Field(None, description="where the obstacle goes when it leaves [m]")
    park_duration: float = Field(0.0, ge=0.0, description="time to move to park_to (0: a jump) [s]")

    @model_validator(mode="before")
    @classmethod
    def _keys_of_type(cls, data: Any) -> Any:
        """Refuse a key the motion type does not use (``phase`` on a ``centered`` motion), listing its keys."""
        if isinstance(data, dict) and data.get("type") in MOTION_KEYS:
            kind = data["type"]
            allowed = ["type", *MOTION_KEYS[kind], *PARK_KEYS]
            unused = sorted(str(k) for k in data if k in cls.model_fields and k not in allowed)
            if unused:
                raise PydanticCustomError(
                    "unknown_key",
                    "motion type {kind} takes no key {quoted}; expected one of {allowed}",
                    {"key": unused[0], "kind": repr(kind), "quoted": repr(unused[0]), "allowed": allowed},
                )
        return data

    @model_validator(mode="after")
    def _fields_for_type(self) -> MotionConfig:
        missing = [k for k in _MOTION_NEEDS[self.type] if getattr(self, k) is None]
        if missing:
            raise ValueError(f"motion type {self.type!r} needs {missing}")
        if (self.park_after is None) != (self.park_to is None):
            raise ValueError("park_after and park_to go together")
        return self


#: The keys each obstacle shape takes (besides the common ``name``, ``shape``, ``motion``, ``detected``,
#: ``physical``, ``region``).
SHAPE_KEYS: dict[str, tuple[str, ...]] = {
    "sphere": ("radius",),
    "capsule": ("radius", "length", "axis", "endpoints"),
    "box": ("size", "rpy", "quat"),
}
_COMMON_OBSTACLE_KEYS = ("name", "shape", "motion", "detected", "physical", "region")


class ObstacleConfig(_Strict):
    """An obstacle: a sphere, a capsule (a bar, a limb) or an oriented box (a fixture), perceived or not.

    The motion moves the shape's centre (a capsule: the mid point of ``length`` + ``axis``, or the point the
    ``endpoints`` offsets are taken from; a box: its centre); motions translate, never rotate, so the axis and the
    orientation are the same in the world and in the moving frame. Each shape takes its own keys only:

    - sphere: ``radius``
    - capsule: ``radius`` and either ``length`` + ``axis`` or ``endpoints``
    - box: ``size`` and optionally ``rpy`` or ``quat``

    Only a sphere can be ``physical`` (a contact body on a spring); capsules and boxes are virtual: drawn in the
    scene and measured by the true clearance, without contact.
    """

    name: str
    shape: Literal["sphere", "capsule", "box"] = Field("sphere", description="sphere | capsule | box")
    radius: float | None = Field(None, gt=0, description="sphere, capsule: the radius [m]")
    length: float | None = Field(None, gt=0, description="capsule: the axis length, centred on the motion [m]")
    axis: Vec3 | None = Field(None, description="capsule: the axis direction (normalised) in the world [-]")
    endpoints: Annotated[list[Vec3], Field(min_length=2, max_length=2)] | None = Field(
        None, description="capsule: the two axis endpoints as offsets from the motion's centre [m]"
    )
    size: Vec3 | None = Field(None, description="box: the full side lengths along its axes [m], each > 0")
    rpy: Vec3 | None = Field(
        None, description="box: roll, pitch, yaw about the world x, y, z axes (R = Rz Ry Rx) [rad]; default 0"
    )
    quat: Annotated[list[float], Field(min_length=4, max_length=4)] | None = Field(
        None, description="box: the world-from-box orientation as a unit quaternion [w, x, y, z] (instead of rpy)"
    )
    motion: MotionConfig = Field(description="the trajectory of the shape's centre")
    detected: bool = Field(True, description="whether perception sees it (False: only the true clearance does)")
    physical: bool = Field(False, description="a contact body on a spring (spheres only; needs a region)")
    region: str | None = Field(None, description="ISO/TS 15066 body region (physical bodies need one)")

    @model_validator(mode="before")
    @classmethod
    def _keys_of_shape(cls, data: Any) -> Any:
        """Refuse a key the shape does not use (a ``size`` on a sphere), listing the shape's keys."""
        if isinstance(data, dict) and data.get("shape", "sphere") in SHAPE_KEYS:
            shape = data.get("shape", "sphere")
            allowed = [*_COMMON_OBSTACLE_KEYS, *SHAPE_KEYS[shape]]
            # a null value is no key (a dumped config re-validates)
            unused = sorted(
                str(k) for k, v in data.items() if k in cls.model_fields and k not in allowed and v is not None
            )
            if unused:
                raise PydanticCustomError(
                    "unknown_key",
                    "obstacle shape {shape} takes no key {quoted}; expected one of {allowed}",
                    {"key": unused[0], "quoted": repr(unused[0]), "shape": repr(shape), "allowed": allowed},
                )
        return data

    @model_validator(mode="after")
    def _shape_complete(self) -> ObstacleConfig:
        who = f"obstacle {self.name!r}"
        if self.shape != "sphere" and self.physical:
            raise ValueError(
                f"{who}: a physical (contact) body must be a sphere; a {self.shape} is virtual only "
                "(drawn and measured, no contact): remove 'physical'"
            )
        if self.physical and self.region is None:
            raise ValueError(f"{who}: a physical body needs an ISO/TS 15066 region")
        if self.region is not None:
            try:
                BodyRegion.parse(self.region)  # the run would reject it: so must validate
            except ConfigError as exc:
                raise ValueError(f"{who}: {exc}") from None
        if self.shape in ("sphere", "capsule") and self.radius is None:
            raise ValueError(f"{who}: a {self.shape} needs 'radius' [m]")
        if self.shape == "capsule":
            by_axis = self.length is not None or self.axis is not None
            if by_axis == (self.endpoints is not None) or (by_axis and (self.length is None or self.axis is None)):
                raise ValueError(f"{who}: a capsule needs either 'length' [m] and 'axis', or 'endpoints' (two offsets)")
            if self.axis is not None and not math.fsum(x * x for x in self.axis) > 1e-24:
                raise ValueError(f"{who}: 'axis' must be a non-zero direction, got {self.axis}")
            if self.endpoints is not None and self.endpoints[0] == self.endpoints[1]:
                raise ValueError(f"{who}: the two 'endpoints' must differ (a capsule of zero length is a sphere)")
        if self.shape == "box":
            if self.size is None or not all(x > 0 for x in self.size):
                raise ValueError(f"{who}: a box needs 'size', three full side lengths > 0 [m], got {self.size}")
            if self.rpy is not None and self.quat is not None:
                raise ValueError(f"{who}: give the orientation as 'rpy' or as 'quat', not both")
            if self.quat is not None and abs(math.sqrt(math.fsum(x * x for x in self.quat)) - 1.0) > 1e-6:
                raise ValueError(f"{who}: 'quat' must be a unit quaternion [w, x, y, z], got {self.quat}")
        return self
