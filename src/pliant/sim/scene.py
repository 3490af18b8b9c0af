"""The MuJoCo scene: the robot compiled from the same URDF as the controller's model, plus the cell.

The builder adds what a URDF cannot say: torque motors with the effort limits as control ranges,
the workbench plane at z = 0, joint damping, friction and rotor armature (the same armature as the
controller's Pinocchio model), the flange site, capsule geoms that draw the capsule cover and make
contact with physical obstacles, an optional unmodelled payload, and obstacle bodies.

Contact filtering: robot geoms have contype 1 / conaffinity 2, the floor (and physical obstacles with
``body_contact="mujoco"``) contype 2 / conaffinity 1, so the robot touches the table but never itself, and
obstacles never touch each other or the floor. A physical obstacle's contact with the robot is, by default,
the tissue contact of :mod:`pliant.sim.tissue` (its geom has no MuJoCo contact). Virtual obstacles (the
paper's perceived spheres) have no contact at all.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from pliant.errors import ConfigError
from pliant.robot.description import RobotDescription
from pliant.sim.plant_options import INTEGRATORS
from pliant.sim.plant_options import PlantOptions as PlantOptions  # its home before plant_options; still imported here

ROBOT_CONTYPE, ROBOT_CONAFFINITY = 1, 2
OBSTACLE_CONTYPE, OBSTACLE_CONAFFINITY = 2, 1
FLANGE_SITE = "flange"
#: The capsule cover (contact geometry of the robot): translucent, in a geom group hidden by default.
CAPSULE_RGBA = (1.0, 0.55, 0.1, 0.35)
#: Geom group of the capsule cover (MuJoCo hides groups 3-5 unless an ``MjvOption`` turns them on).
CAPSULE_GROUP = 3
#: Geom group of the robot's drawn shape (visual only: no contact, no mass).
ROBOT_VISUAL_GROUP = 1
#: Robot colours (RGBA): KUKA orange links, dark grey joint housings, black flange.
ROBOT_RGBA = (1.0, 0.42, 0.0, 1.0)
JOINT_RGBA = (0.22, 0.22, 0.24, 1.0)
FLANGE_RGBA = (0.05, 0.05, 0.05, 1.0)
#: Radius [m] of the drawn link bodies, base link to link 7, of a robot whose description gives none.
LINK_RADII = (0.11, 0.085, 0.085, 0.075, 0.075, 0.065, 0.065, 0.05)


class SceneBuilder:
    """Build an ``MjModel`` of the robot's cell step by step, then :meth:`compile` it.

    Args:
        options: Plant properties.
        robot: The robot: a shipped robot's name, a description YAML or a loaded :class:`RobotDescription`
            (the iiwa14 when ``None``).
        tool_length: Extension of the last capsule beyond the flange [m] (as in ``RobotModel``).
    """

    def __init__(
        self,
        options: PlantOptions | None = None,
        robot: str | Path | RobotDescription | None = None,
        tool_length: float = 0.0,
    ) -> None:
        self.options = options or PlantOptions()
        if isinstance(robot, RobotDescription):
            self.description = robot
        else:
            self.description = RobotDescription.load(robot, tool_length=tool_length)
        spec = mujoco.MjSpec.from_file(str(self.description.urdf_path))
        spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        spec.compiler.fusestatic = False
        spec.compiler.discardvisual = False  # the URDF loader sets it, which drops every contact-free geom
        spec.option.timestep = self.options.timestep
        spec.option.integrator = INTEGRATORS[self.options.integrator]
        spec.visual.quality.shadowsize = 1024
        self.spec = spec
        self._obstacle_names: list[str] = []
        self._add_robot_extras()
        add_robot_visuals(spec, self.description.base_frame, self.description.visual_radii or LINK_RADII)
        if self.options.floor:
            spec.worldbody.add_geom(
                name="workbench",
                type=mujoco.mjtGeom.mjGEOM_PLANE,
                size=[2.0, 2.0, 0.05],
                rgba=[0.82, 0.82, 0.78, 1.0],
                contype=OBSTACLE_CONTYPE,
                conaffinity=OBSTACLE_CONAFFINITY,
            )
        spec.worldbody.add_light(pos=[0.5, -0.5, 2.5], dir=[-0.2, 0.2, -1.0], diffuse=[0.7, 0.7, 0.7])
        add_sky(spec)
        spec.worldbody.add_camera(name="overview", pos=[2.0, -1.6, 1.4], xyaxes=[0.62, 0.78, 0, -0.3, 0.24, 0.92])

    def _add_robot_extras(self) -> None:
        o, d, spec = self.options, self.description, self.spec
        armature = d.armature if o.armature is None else np.full(d.dof, o.armature)
        for name, effort, arm in zip(d.joint_names, d.effort_limit, armature, strict=True):
            joint = spec.joint(name)
            joint.armature = float(arm)
            joint.damping = [o.joint_damping, 0.0, 0.0]
            joint.frictionloss = o.joint_friction
            spec.add_actuator(
                name=f"motor_{name}",
                target=name,
                trntype=mujoco.mjtTrn.mjTRN_JOINT,
                ctrllimited=True,
                ctrlrange=[-effort, effort],
            )
        flange = spec.body(d.flange_frame)
        if flange is None:
            raise ConfigError(f"the flange frame {d.flange_frame!r} is not a body of MuJoCo's model of {d.urdf_path}")
        flange.add_site(name=FLANGE_SITE, size=[0.01, 0, 0], rgba=[0.1, 0.1, 0.9, 1.0])
        for cap in d.capsules:
            body = spec.body(cap.link)
            fromto = np.concatenate([cap.a, cap.b])
            body.add_geom(
                name=f"capsule_{cap.name}",
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=fromto,
                size=[cap.radius, 0, 0],
                rgba=list(CAPSULE_RGBA),
                group=CAPSULE_GROUP,
                contype=ROBOT_CONTYPE,
                conaffinity=ROBOT_CONAFFINITY,
                condim=3,
            )
        if o.payload_mass > 0.0:
            payload = flange.add_body(name="payload", pos=list(o.payload_offset))
            payload.mass = o.payload_mass
            r = 0.04
            payload.inertia = [0.4 * o.payload_mass * r * r] * 3
            payload.add_geom(
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[r, 0, 0],
                rgba=[0.3, 0.3, 0.3, 1.0],
                contype=0,
                conaffinity=0,
                mass=0.0,
            )

    # -- obstacles -----------------------------------------------------------------------------
    def add_virtual_sphere(self, name: str, radius: float, rgba: tuple[float, ...] = (0.2, 0.5, 0.9, 0.5)) -> str:
        """A mocap sphere without contact (a perceived obstacle of the paper's simulations). Returns its body name."""
        body = self._new_mocap(name)
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[_positive(radius, "radius"), 0, 0],
            rgba=list(rgba),
            contype=0,
            conaffinity=0,
        )
        return name

    def add_virtual_capsule(
        self,
        name: str,
        radius: float,
        half_length: float,
        rgba: tuple[float, ...] = (0.2, 0.5, 0.9, 0.5),
        axis: ArrayLike | None = None,
    ) -> str:
        """A mocap capsule centred on its body, without contact. Returns its body name.

        Args:
            name: Body name.
            radius: Radius [m].
            half_length: Half the length of its axis segment [m].
            rgba: Colour.
            axis: Direction of the segment in the body frame (normalised here); None: the body z axis. The geom's
                own z axis is this direction (MuJoCo's ``fromto``), from endpoint A (``-half_length``) to B.
        """
        body = self._new_mocap(name)
        r, h = _positive(radius, "radius"), _positive(half_length, "half_length")
        if axis is None:
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[r, h, 0], rgba=list(rgba), contype=0, conaffinity=0)
            return name
        u = np.asarray(axis, dtype=float)
        norm = float(np.linalg.norm(u)) if u.shape == (3,) else 0.0
        if not (np.isfinite(norm) and norm > 1e-12):
            raise ConfigError(f"axis: expected a non-zero direction (3,), got {axis!r}")
        half = h * u / norm
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=np.concatenate([-half, half]),
            size=[r, 0, 0],
            rgba=list(rgba),
            contype=0,
            conaffinity=0,
        )
        return name

    def add_virtual_box(
        self,
        name: str,
        half_size: ArrayLike,
        rgba: tuple[float, ...] = (0.55, 0.55, 0.6, 0.8),
        quat: ArrayLike | None = None,
    ) -> str:
        """A mocap box centred on its body, without contact (a chassis on a conveyor, a fixture).

        Args:
            name: Body name.
            half_size: Half side lengths [m], shape (3,).
            rgba: Colour.
            quat: Orientation of the box in the body frame, unit quaternion [w, x, y, z]; None: aligned.
        """
        half = np.asarray(half_size, dtype=float)
        if half.shape != (3,) or not np.all(half > 0.0):
            raise ConfigError(f"half_size: expected 3 values > 0 m, got {half_size!r}")
        q = np.array([1.0, 0.0, 0.0, 0.0]) if quat is None else np.asarray(quat, dtype=float)
        if q.shape != (4,) or not abs(float(np.linalg.norm(q)) - 1.0) < 1e-9:
            raise ConfigError(f"quat: expected a unit quaternion [w, x, y, z], got {quat!r}")
        body = self._new_mocap(name)
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half), quat=list(q), rgba=list(rgba), contype=0, conaffinity=0
        )
        return name

    def add_compliant_sphere(
        self,
        name: str,
        radius: float,
        mass: float,
        stiffness: float,
        damping_ratio: float = 0.7,
        rgba: tuple[float, ...] = (0.9, 0.3, 0.3, 0.7),
        *,
        hold_stiffness: float | None = None,
        clamped: bool = False,
    ) -> str:
        """A physical sphere of ``mass`` [kg] hung on a 3-D spring from a mocap anchor (a body region).

        The anchor follows the kinematic motion; the sphere touches the robot, so contact forces are
        measured (the ISO/TS 15066 body model: effective mass and spring constant ``stiffness`` [N/m] of a body
        region). With ``options.body_contact == "tissue"`` the contact itself is the region's spring
        (:mod:`pliant.sim.tissue`) and the sphere has no MuJoCo contact with the robot; with ``"mujoco"`` it
        touches the robot through MuJoCo's soft contact (``options.contact_solref`` / ``contact_solimp``). Gravity
        is compensated on the sphere (the person carries the limb), so a soft hold spring does not sag.

        Args:
            hold_stiffness: Spring [N/m] that holds the sphere at its anchor (how firmly the person holds the
                limb where it is), damped at ``damping_ratio``; None: ``options.body_hold_ratio * stiffness``.
            clamped: The sphere is fixed to its anchor (no springs): a region pinned against a rigid surface
                (Annex A's constrained contact, catalogue #20).

        Returns the name of the physical body (its anchor is ``name + "_anchor"``).
        """
        anchor = self._new_mocap(name + "_anchor")
        body = anchor.add_body(name=name)
        body.mass = _positive(mass, "mass")
        body.gravcomp = 1.0  # the person carries the limb's weight; the hold spring only resists displacement
        body.inertia = [0.4 * mass * radius * radius] * 3
        _positive(stiffness, "stiffness")
        hold = self.options.body_hold_ratio * stiffness if hold_stiffness is None else hold_stiffness
        hold = _positive(hold, "hold_stiffness")
        c = 2.0 * damping_ratio * np.sqrt(hold * mass)
        for axis, vec in zip("xyz", np.eye(3), strict=True):
            if clamped:
                break
            body.add_joint(
                name=f"{name}_slide_{axis}",
                type=mujoco.mjtJoint.mjJNT_SLIDE,
                axis=list(vec),
                stiffness=[hold, 0.0, 0.0],
                damping=[c, 0.0, 0.0],
            )
        tissue = self.options.body_contact == "tissue"
        solver: dict[str, object] = {}
        if self.options.contact_solref is not None:
            solver["solref"] = list(self.options.contact_solref)
        if self.options.contact_solimp is not None:
            solver["solimp"] = list(self.options.contact_solimp)
        if solver:
            solver["priority"] = 1  # these settings, not a mix with the robot geom's
        body.add_geom(
            name=f"{name}_geom",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[_positive(radius, "radius"), 0, 0],
            rgba=list(rgba),
            contype=0 if tissue else OBSTACLE_CONTYPE,
            conaffinity=0 if tissue else OBSTACLE_CONAFFINITY,
            condim=3,
            mass=0.0,
            **solver,
        )
        self._obstacle_names.append(name)
        return name

    def _new_mocap(self, name: str):  # type: ignore[no-untyped-def]
        if name in self._obstacle_names:
            raise ConfigError(f"obstacle name {name!r} is used twice; expected unique names")
        self._obstacle_names.append(name)
        return self.spec.worldbody.add_body(name=name, mocap=True, pos=[0.0, 0.0, -10.0])

    def compile(self) -> mujoco.MjModel:
        """Compile the scene."""
        return self.spec.compile()


def add_robot_visuals(
    spec: mujoco.MjSpec, base: str = "iiwa_link_0", radii: tuple[float, ...] | list[float] = LINK_RADII
) -> None:
    """Draw the serial chain from ``base`` with link-shaped primitives (no meshes are shipped).

    Per link frame: an orange capsule from the frame origin to the next joint's origin (radius ``radii``, by
    default :data:`LINK_RADII`) and a dark grey housing cylinder along the frame's z axis, which is the link's own
    joint axis; the base is a grey pedestal and the last link carries a black flange. The geoms are visual
    only (``contype = conaffinity = 0``, zero mass, group :data:`ROBOT_VISUAL_GROUP`): contacts and the true
    clearance use the capsule cover alone.
    """
    body = spec.body(base)
    index = 0
    while body is not None:
        children = list(body.bodies)
        radius = radii[min(index, len(radii) - 1)]
        if index == 0:
            tip = np.asarray(children[0].pos, dtype=float) if children else np.array([0.0, 0.0, 0.1])
            _visual(body, "cylinder", JOINT_RGBA, size=[radius, tip[2] / 2.0, 0], pos=[0.0, 0.0, tip[2] / 2.0])
        elif children:
            tip = np.asarray(children[0].pos, dtype=float)
            if np.linalg.norm(tip) > 1e-6:
                _visual(body, "capsule", ROBOT_RGBA, size=[radius, 0, 0], fromto=[0.0, 0.0, 0.0, *tip])
            _visual(body, "cylinder", JOINT_RGBA, size=[radius + 0.004, radius + 0.008, 0])
        if index > 0 and not list(children[0].bodies if children else []):  # the last moving link: the flange
            z = float(np.asarray(children[0].pos)[2]) if children else 0.0
            _visual(body, "cylinder", FLANGE_RGBA, size=[0.045, 0.012, 0], pos=[0.0, 0.0, z])
        body = children[0] if children and list(children[0].bodies) else None
        index += 1


def add_sky(spec: mujoco.MjSpec) -> None:
    """A grey-blue gradient sky behind the cell (drawn only), so no part of a video is black void."""
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.75, 0.8, 0.86],
        rgb2=[0.35, 0.38, 0.42],
        width=64,
        height=64,
    )


def _visual(body, kind: str, rgba: tuple[float, ...], **geom: object) -> None:  # type: ignore[no-untyped-def]
    types = {"capsule": mujoco.mjtGeom.mjGEOM_CAPSULE, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER}
    body.add_geom(
        type=types[kind], rgba=list(rgba), group=ROBOT_VISUAL_GROUP, contype=0, conaffinity=0, mass=0.0, **geom
    )


def build_robot_model(
    options: PlantOptions | None = None, robot: str | Path | RobotDescription | None = None
) -> mujoco.MjModel:
    """The robot (the iiwa14 when ``None``) on its workbench with no obstacles."""
    return SceneBuilder(options, robot).compile()


def _positive(value: float, name: str) -> float:
    if not np.isfinite(value) or value <= 0.0:
        raise ConfigError(f"{name}: expected a finite value > 0, got {value}")
    return float(value)
