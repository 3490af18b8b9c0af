"""The robot description: the URDF read by Pinocchio, plus its description YAML (frames, capsule cover, armature).

One URDF is the single source of truth for kinematics, inertias and limits: Pinocchio reads it for the controller's
model (and for the limits here: there is no second URDF parser) and MuJoCo compiles it for the plant. What a URDF
cannot say (the flange, the capsule cover, the elbow of the reports, the armature) is in a small YAML beside it
(:mod:`pliant.robot.spec`). Every name in the YAML is checked against the URDF; a mistake is a :class:`ModelError`
that lists what exists.

Internally each capsule endpoint and the flange are expressed in the frame of the joint that moves them (link ``i``
frame = joint ``i`` frame, the convention of :func:`pliant.robot._kernels.chain_kinematics`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from pliant._types import FloatArray
from pliant.errors import ModelError
from pliant.robot.spec import RobotSpec, load_robot_spec, shipped_robot_path

#: The iiwa14's rotor inertia [kg m^2] (its YAML's ``armature``; docs/algorithm.md §2.3).
DEFAULT_ARMATURE = 0.1

#: Viscous joint damping of the plant [Nms/rad] (Drake's iiwa URDF value).
DEFAULT_JOINT_DAMPING = 0.5

#: The iiwa14's start configuration (its YAML's ``start_q``, docs/algorithm.md §2.5) [rad].
Q_START = np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
Q_START.setflags(write=False)  # a shared module constant: copy it to modify

#: The iiwa14's flange frame.
FLANGE_FRAME = "iiwa_link_ee"

#: Joints a description must have: the nullspace of eqs. (7)-(10) is one-dimensional for a 7-joint arm.
DOF = 7


def default_urdf_path() -> Path:
    """Path of the iiwa14 URDF shipped with pliant."""
    return shipped_robot_path("iiwa14").with_suffix(".urdf")


@dataclass(frozen=True, slots=True)
class CapsuleSpec:
    """One capsule of the cover, fixed in one link.

    Attributes:
        name: Capsule name (C1..C6 for the iiwa14).
        link: Name of the carrying link.
        link_index: 1-based index of the joint that moves the link.
        a: First endpoint in that joint's frame [m], shape (3,).
        b: Second endpoint in that joint's frame [m], shape (3,).
        radius: Radius [m].
        weight: Weight w_i of the harmonic mean, paper eq. (12).
    """

    name: str
    link: str
    link_index: int
    a: FloatArray
    b: FloatArray
    radius: float
    weight: float


@dataclass(frozen=True, slots=True)
class RobotDescription:
    """A 7-joint serial arm: limits, names and capsule cover, checked against its URDF.

    Attributes:
        name: The robot's name.
        urdf_path: The URDF file.
        joint_names: Actuated joints in chain order.
        link_names: The base link, then the link each joint moves, in chain order (n+1 names).
        position_lower: Lower position limits [rad], shape (n,).
        position_upper: Upper position limits [rad], shape (n,).
        velocity_limit: Velocity limits [rad/s], shape (n,).
        effort_limit: Torque limits [Nm], shape (n,).
        damping: Joint damping from the URDF [Nms/rad], shape (n,).
        friction: Joint Coulomb friction from the URDF [Nm], shape (n,).
        flange_frame: The controlled frame.
        flange_offset: Flange origin in the last joint's frame [m], shape (3,).
        flange_rotation: Flange orientation in the last joint's frame, shape (3, 3).
        base_frame: The frame at the robot's base.
        elbow_link: The link reported as the elbow.
        elbow_index: 1-based index of the joint that moves the elbow link.
        capsules: The capsule cover.
        armature: Rotor inertia per joint [kg m^2], shape (n,).
        start_q: The start configuration [rad], shape (n,).
        self_pairs: 1-based capsule index pairs of the self-collision avoidance.
        gains: The nominal impedance ``{"stiffness": [6], "damping": [6]}`` where it differs from the defaults.
        visual_radii: Radii of the drawn link bodies from the base link on [m].
        source: The description YAML.
    """

    name: str
    urdf_path: Path
    joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    position_lower: FloatArray
    position_upper: FloatArray
    velocity_limit: FloatArray
    effort_limit: FloatArray
    damping: FloatArray
    friction: FloatArray
    flange_frame: str
    flange_offset: FloatArray
    flange_rotation: FloatArray
    base_frame: str
    elbow_link: str
    elbow_index: int
    capsules: tuple[CapsuleSpec, ...]
    armature: FloatArray
    start_q: FloatArray
    self_pairs: tuple[tuple[int, int], ...]
    gains: dict[str, list[float]] | None
    visual_radii: tuple[float, ...]
    source: Path

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @classmethod
    def load(cls, robot: str | Path | None = None, tool_length: float = 0.0) -> RobotDescription:
        """Load a robot: a shipped robot's name (``"iiwa14"``, ``"fr3"``), a description YAML, or a URDF with its
        YAML beside it; ``None`` is the iiwa14.

        Args:
            robot: Which robot (see :func:`pliant.robot.spec.resolve_robot`).
            tool_length: Extra length of the last capsule beyond its endpoint ``b`` along its axis [m].

        Raises:
            ModelError: a file is missing or malformed, or a name in the YAML is not in the URDF.
        """
        return cls.from_spec(load_robot_spec(robot), tool_length=tool_length)

    @classmethod
    def from_spec(cls, spec: RobotSpec, tool_length: float = 0.0) -> RobotDescription:
        """Check a validated :class:`RobotSpec` against its URDF (through Pinocchio) and build the description."""
        where = spec.source
        model = _pinocchio_model(spec.urdf)
        if model.nv != DOF or model.nq != DOF:
            joints = [model.names[i] for i in range(1, model.njoints)]
            raise ModelError(f"{spec.urdf}: expected {DOF} revolute joints, found {model.nv} {joints}")
        for i in range(1, model.njoints):
            if model.parents[i] != i - 1:
                raise ModelError(f"{spec.urdf}: expected a serial chain, joint {model.names[i]} branches off")
            if not model.joints[i].shortname().endswith("RZ"):
                raise ModelError(
                    f"{spec.urdf}: joint {model.names[i]}: expected a revolute joint about its frame's z axis "
                    f"(axis 0 0 1), got {model.joints[i].shortname()}; rotate the joint frame in the URDF"
                )
        frames = {f.name: f for f in model.frames}
        links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]

        def frame(name: str, what: str, moving: bool | None = None) -> pin.Frame:
            if name not in frames:
                raise ModelError(f"{where}: {what} {name!r} is not a frame of {spec.urdf.name}; the links are {links}")
            f = frames[name]
            if moving is not None and (f.parentJoint > 0) != moving:
                state = "a moving link" if moving else "fixed to the base"
                raise ModelError(f"{where}: {what} {name!r}: expected {state}")
            return f

        frame(spec.base_frame, "base_frame", moving=False)
        flange = frame(spec.flange_frame, "flange_frame", moving=True)
        if flange.parentJoint != DOF:
            raise ModelError(f"{where}: flange_frame {spec.flange_frame!r}: expected a frame on the last link")
        elbow = frame(spec.elbow_link, "elbow_link", moving=True)
        capsules = tuple(_capsule(spec, model, frame, c) for c in spec.capsules)
        if tool_length > 0.0:
            last = capsules[-1]
            axis = last.b - last.a
            b = last.b + tool_length * axis / max(float(np.linalg.norm(axis)), 1e-12)
            capsules = (
                *capsules[:-1],
                CapsuleSpec(last.name, last.link, last.link_index, last.a, b, last.radius, last.weight),
            )
        index = {c.name: i + 1 for i, c in enumerate(capsules)}
        n = DOF
        joint_frames = [model.getFrameId(model.names[i], pin.FrameType.JOINT) for i in range(1, n + 1)]
        link_names = [model.frames[model.frames[joint_frames[0]].parentFrame].name]
        for i in range(1, n + 1):
            child = [f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == i]
            link_names.append(child[0] if child else model.names[i])
        start_q = _per_joint(spec.start_q, "start_q", where, broadcast=False)
        lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
        outside = [model.names[i + 1] for i in range(n) if not lower[i] <= start_q[i] <= upper[i]]
        if outside:
            raise ModelError(f"{where}: start_q: expected a configuration inside the URDF limits, {outside} outside")
        armature = _per_joint(spec.armature, "armature", where)
        if np.any(armature < 0.0):
            raise ModelError(f"{where}: armature: expected values >= 0 kg m^2, got {armature}")
        gains = None
        if spec.gains is not None:
            gains = {k: list(v) for k, v in spec.gains.model_dump().items() if v is not None}
        return cls(
            name=spec.name,
            urdf_path=spec.urdf,
            joint_names=tuple(model.names[i] for i in range(1, n + 1)),
            link_names=tuple(link_names),
            position_lower=_frozen(lower),
            position_upper=_frozen(upper),
            velocity_limit=_frozen(model.velocityLimit.copy()),
            effort_limit=_frozen(model.effortLimit.copy()),
            damping=_frozen(model.damping.copy()),
            friction=_frozen(model.friction.copy()),
            flange_frame=spec.flange_frame,
            flange_offset=_frozen(flange.placement.translation.copy()),
            flange_rotation=_frozen(flange.placement.rotation.copy()),
            base_frame=spec.base_frame,
            elbow_link=spec.elbow_link,
            elbow_index=int(elbow.parentJoint),
            capsules=capsules,
            armature=_frozen(armature),
            start_q=_frozen(start_q),
            self_pairs=tuple((index[a], index[b]) for a, b in spec.self_collision_pairs),
            gains=gains,
            visual_radii=tuple(spec.visual_radii or ()),
            source=spec.source,
        )


def _pinocchio_model(urdf: Path) -> pin.Model:
    try:
        return pin.buildModelFromUrdf(str(urdf))
    except Exception as exc:  # Pinocchio raises plain RuntimeError/ValueError
        raise ModelError(f"Pinocchio could not load {urdf}: {exc}") from exc


def _capsule(spec: RobotSpec, model: pin.Model, frame, entry) -> CapsuleSpec:  # type: ignore[no-untyped-def]
    """Endpoints in the frame of the joint that moves ``entry.link`` (a link attached by fixed joints included)."""
    link = frame(entry.link, f"capsule {entry.name}: link", moving=True)
    joint = int(link.parentJoint)
    if entry.frames is not None:
        ends = []
        for name in entry.frames:
            f = frame(name, f"capsule {entry.name}: frame")
            # A frame moved by the next joint still has its origin fixed in this link when it sits on that joint's
            # axis at the joint's origin (the usual A = this joint, B = next joint).
            if f.parentJoint == joint:
                ends.append(f.placement.translation.copy())
            elif f.parentJoint == joint + 1 and np.allclose(f.placement.translation, 0.0, atol=1e-12):
                ends.append(model.jointPlacements[joint + 1].translation.copy())
            else:
                raise ModelError(
                    f"{spec.source}: capsule {entry.name}: frame {name!r} is not on link {entry.link!r} "
                    "or at the next joint"
                )
        a, b = ends
    else:
        a = link.placement.act(np.asarray(entry.a, dtype=float))
        b = link.placement.act(np.asarray(entry.b, dtype=float))
    return CapsuleSpec(entry.name, entry.link, joint, _frozen(a), _frozen(b), float(entry.radius), float(entry.weight))


def _per_joint(value: float | list[float], name: str, where: Path, broadcast: bool = True) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0 and broadcast:
        arr = np.full(DOF, float(arr))
    if arr.shape != (DOF,) or not np.all(np.isfinite(arr)):
        raise ModelError(f"{where}: {name}: expected {DOF} finite values (one per joint), got {value}")
    return arr


def _frozen(arr: FloatArray) -> FloatArray:
    out = np.array(arr, dtype=float)
    out.setflags(write=False)
    return out
