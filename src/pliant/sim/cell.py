"""The simulated cell of a run: the robot's scene with its obstacle bodies, its ground truth, and the plant.

:func:`build_cell` turns a list of obstacle spheres (virtual: drawn only; physical: a mass on a spring with the
ISO/TS 15066 body model of a region), obstacle capsules and oriented boxes (virtual: drawn only, no contact) and
boxes moved by the world (a chassis) into a compiled MuJoCo scene, the :class:`GroundTruth` that
moves and measures those bodies, and (through :meth:`SimCell.make_plant`) the plant. Layers above ``sim/``
build their simulation through here and never touch MuJoCo themselves.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypeAlias

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from pliant.body.iso15066 import BodyRegion, effective_mass, stiffness
from pliant.errors import ConfigError
from pliant.robot.description import RobotDescription
from pliant.sim.furniture import Furniture, add_furniture
from pliant.sim.ground_truth import GroundTruth, PhysicalBody
from pliant.sim.plant import MuJoCoPlant
from pliant.sim.scene import PlantOptions, SceneBuilder
from pliant.sim.tissue import TissueBody, TissueContact

#: The compiled MuJoCo model, for annotations in layers that do not import MuJoCo.
SimModel: TypeAlias = mujoco.MjModel

#: Colours of obstacle bodies: perceived (blue) and undetected (magenta), RGBA; the robot is orange and grey.
SEEN_RGBA = (0.15, 0.45, 0.95, 0.7)
UNSEEN_RGBA = (0.9, 0.1, 0.75, 0.7)


@dataclass(frozen=True, slots=True)
class SphereBody:
    """One obstacle sphere of the cell.

    Attributes:
        name: Obstacle name ("/" allowed: the MuJoCo body name replaces it by "_").
        radius: Radius [m].
        region: ``None`` for a virtual sphere (mocap, no contact); an ISO/TS 15066 body region for a physical one
            (its effective mass [kg] held at a mocap anchor, touching the robot through the region's stiffness
            [N/m]: :mod:`pliant.sim.tissue`).
        detected: Whether perception sees it (the colour of a virtual sphere only).
        hold_stiffness: A physical sphere's spring to its anchor [N/m] (None: ``PlantOptions.body_hold_ratio`` times
            the region's stiffness).
        clamped: A physical sphere fixed to its anchor (pinned against a rigid surface).
    """

    name: str
    radius: float
    region: BodyRegion | None = None
    detected: bool = True
    hold_stiffness: float | None = None
    clamped: bool = False


@dataclass(frozen=True, slots=True)
class CapsuleBody:
    """One obstacle capsule of the cell (virtual: a mocap body without contact).

    Its mocap body sits at the capsule's mid point; the geom's axis is fixed in the world (obstacle motions
    translate), from endpoint A to endpoint B.

    Attributes:
        name: Obstacle name.
        radius: Radius [m].
        segment: Endpoint B minus endpoint A [m], (3,), non-zero.
        detected: Whether perception sees it (its colour).
    """

    name: str
    radius: float
    segment: tuple[float, float, float]
    detected: bool = True


@dataclass(frozen=True, slots=True)
class BoxBody:
    """One obstacle box of the cell (virtual: a mocap body without contact) at its centre.

    Attributes:
        name: Obstacle name.
        half_extents: Half side lengths along the box axes [m], (3,).
        quat: World-from-box orientation, unit quaternion [w, x, y, z] (fixed: obstacle motions translate).
        detected: Whether perception sees it (its colour).
    """

    name: str
    half_extents: tuple[float, float, float]
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    detected: bool = True


@dataclass(frozen=True)
class SimCell:
    """A compiled cell.

    Attributes:
        model: The MuJoCo model.
        ground_truth: Places and measures the obstacle bodies (sphere, capsule and box rows in the orders given
            to :func:`build_cell`, then the world-moved boxes).
        mocap_names: Per sphere slot, the mocap body that carries it (a capsule's or box's is named as it is).
        physical: The physical bodies.
        joint_names: The robot's joints in chain order.
        tissue: The tissue contact of the physical bodies (``PlantOptions.body_contact == "tissue"``), or None.
    """

    model: SimModel
    ground_truth: GroundTruth
    mocap_names: tuple[str, ...]
    physical: tuple[PhysicalBody, ...]
    joint_names: tuple[str, ...]
    tissue: TissueContact | None = None

    def make_plant(self, control_dt: float, q0: ArrayLike | None = None) -> MuJoCoPlant:
        """A plant stepping this model every ``control_dt`` [s], reset at ``q0`` [rad] when given.

        Raises:
            ConfigError: ``control_dt`` is not an integer multiple of the physics step.
        """
        plant = MuJoCoPlant(self.model, control_dt, self.joint_names)
        if self.tissue is not None:
            self.tissue.reset()
            plant.tissue = self.tissue
        if q0 is not None:
            plant.reset(q0)
        return plant


def build_cell(
    spheres: Sequence[SphereBody],
    options: PlantOptions | None = None,
    boxes: Mapping[str, ArrayLike] | None = None,
    furniture: Furniture | None = None,
    *,
    capsules: Sequence[CapsuleBody] = (),
    solids: Sequence[BoxBody] = (),
    columns: Sequence[tuple[str, int]] | None = None,
    robot: str | Path | RobotDescription | None = None,
) -> SimCell:
    """Compile the cell: the robot on its workbench, one mocap-driven body per obstacle, and the boxes.

    Args:
        spheres: The obstacle spheres, in the slot order of the true obstacles' ``sphere_centers``.
        options: Plant properties (timestep, friction, payload, floor, ...).
        boxes: Name -> half size (3,) [m] of mocap boxes without contact that the world moves (e.g. a chassis;
            no clearance is measured to them).
        furniture: Drawn-only fixtures (belt, boards, shop floor; :mod:`pliant.sim.furniture`).
        capsules: The obstacle capsules, in the row order of the true obstacles' ``capsule_A``.
        solids: The obstacle boxes, in the row order of the true obstacles' ``box_centers``.
        columns: Order of the ground truth's per-obstacle columns, as (shape, row) pairs (see
            :class:`~pliant.sim.ground_truth.GroundTruth`); None: spheres, then capsules, then boxes.
        robot: The robot (a shipped robot's name, a description YAML or a :class:`RobotDescription`; the iiwa14
            when None).

    Raises:
        ConfigError: A radius, size, body parameter or name is invalid.
    """
    builder = SceneBuilder(options, robot)
    mocap: list[str] = []
    pending: list[tuple[int, str, BodyRegion]] = []
    zeta = builder.options.tissue_damping_ratio
    for slot, sphere in enumerate(spheres):
        body = sphere.name.replace("/", "_")
        if sphere.region is not None:
            region = sphere.region
            rgba = SEEN_RGBA if sphere.detected else UNSEEN_RGBA
            builder.add_compliant_sphere(
                body,
                sphere.radius,
                effective_mass(region),
                stiffness(region),
                rgba=rgba,
                hold_stiffness=sphere.hold_stiffness,
                clamped=sphere.clamped,
            )
            mocap.append(body + "_anchor")
            pending.append((slot, body, region))
        else:
            builder.add_virtual_sphere(body, sphere.radius, rgba=SEEN_RGBA if sphere.detected else UNSEEN_RGBA)
            mocap.append(body)
    for cap in capsules:
        seg = np.asarray(cap.segment, dtype=float)
        rgba = SEEN_RGBA if cap.detected else UNSEEN_RGBA
        builder.add_virtual_capsule(cap.name, cap.radius, 0.5 * float(np.linalg.norm(seg)), rgba, axis=seg)
    for box in solids:
        rgba = SEEN_RGBA if box.detected else UNSEEN_RGBA
        builder.add_virtual_box(box.name, np.asarray(box.half_extents, dtype=float), rgba, quat=box.quat)
    box_names = list(boxes or {})
    for name in box_names:
        builder.add_virtual_box(name, np.asarray((boxes or {})[name], dtype=float))
    if furniture is not None:
        add_furniture(builder.spec, furniture)
    model = builder.compile()
    physical = tuple(
        PhysicalBody(slot, body, region, model.body(body).id, model.geom(body + "_geom").id)
        for slot, body, region in pending
    )
    caps = [f"capsule_{c.name}" for c in builder.description.capsules]
    truth = GroundTruth(
        model,
        caps,
        mocap,
        physical,
        box_names,
        builder.description.elbow_link,
        obstacle_capsules=[c.name for c in capsules],
        obstacle_boxes=[b.name for b in solids],
        columns=columns,
    )
    tissue = None
    if physical and builder.options.body_contact == "tissue":
        if builder.options.integrator == "RK4":  # the tissue force goes in between mj_step1 and mj_step2: no RK4
            raise ConfigError(
                "plant.integrator: expected 'implicitfast' or 'Euler' with physical bodies on the tissue contact "
                "(MuJoCo's split step mj_step1/mj_step2 does not run RK4), got 'RK4'; or set plant.body_contact: mujoco"
            )
        bodies = [
            TissueBody(
                pb.body_id,
                pb.geom_id,
                stiffness(pb.region),
                2.0 * zeta * float(np.sqrt(stiffness(pb.region) * effective_mass(pb.region))),
            )
            for pb in physical
        ]
        tissue = TissueContact(model, [model.geom(n).id for n in caps], bodies, builder.options.tissue_friction)
    return SimCell(model, truth, tuple(mocap), physical, builder.description.joint_names, tissue)
