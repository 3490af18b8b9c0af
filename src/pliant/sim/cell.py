"""The simulated cell of a run: the iiwa14 scene with its obstacle bodies, its ground truth, and the plant.

:func:`build_cell` turns a list of obstacle spheres (virtual: drawn only; physical: a mass on a spring with the
ISO/TS 15066 body model of a region) and boxes into a compiled MuJoCo scene, the :class:`GroundTruth` that
moves and measures those bodies, and (through :meth:`SimCell.make_plant`) the plant. Layers above ``sim/``
build their simulation through here and never touch MuJoCo themselves.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TypeAlias

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from pliant.body.iso15066 import BodyRegion, effective_mass, stiffness
from pliant.sim.ground_truth import GroundTruth, PhysicalBody
from pliant.sim.plant import MuJoCoPlant
from pliant.sim.scene import PlantOptions, SceneBuilder

#: The compiled MuJoCo model, for annotations in layers that do not import MuJoCo.
SimModel: TypeAlias = mujoco.MjModel

#: Colours of virtual spheres: perceived (blue) and undetected (orange), RGBA.
SEEN_RGBA = (0.2, 0.5, 0.9, 0.45)
UNSEEN_RGBA = (0.9, 0.6, 0.2, 0.45)


@dataclass(frozen=True, slots=True)
class SphereBody:
    """One obstacle sphere of the cell.

    Attributes:
        name: Obstacle name ("/" allowed: the MuJoCo body name replaces it by "_").
        radius: Radius [m].
        region: ``None`` for a virtual sphere (mocap, no contact); an ISO/TS 15066 body region for a physical one
            (its effective mass [kg] on a 3-D spring of its stiffness [N/m], hung from a mocap anchor).
        detected: Whether perception sees it (the colour of a virtual sphere only).
    """

    name: str
    radius: float
    region: BodyRegion | None = None
    detected: bool = True


@dataclass(frozen=True)
class SimCell:
    """A compiled cell.

    Attributes:
        model: The MuJoCo model.
        ground_truth: Places and measures the obstacle bodies (sphere slots in the order given to
            :func:`build_cell`, then the boxes).
        mocap_names: Per sphere slot, the mocap body that carries it.
        physical: The physical bodies.
        joint_names: The robot's joints in chain order.
    """

    model: SimModel
    ground_truth: GroundTruth
    mocap_names: tuple[str, ...]
    physical: tuple[PhysicalBody, ...]
    joint_names: tuple[str, ...]

    def make_plant(self, control_dt: float, q0: ArrayLike | None = None) -> MuJoCoPlant:
        """A plant stepping this model every ``control_dt`` [s], reset at ``q0`` [rad] when given.

        Raises:
            ConfigError: ``control_dt`` is not an integer multiple of the physics step.
        """
        plant = MuJoCoPlant(self.model, control_dt, self.joint_names)
        if q0 is not None:
            plant.reset(q0)
        return plant


def build_cell(
    spheres: Sequence[SphereBody],
    options: PlantOptions | None = None,
    boxes: Mapping[str, ArrayLike] | None = None,
) -> SimCell:
    """Compile the cell: the robot on its workbench, one mocap-driven body per sphere, and the boxes.

    Args:
        spheres: The obstacle spheres, in the slot order of the true obstacles' ``sphere_centers``.
        options: Plant properties (timestep, friction, payload, floor, ...).
        boxes: Name -> half size (3,) [m] of mocap boxes without contact (e.g. a chassis).

    Raises:
        ConfigError: A radius, size, body parameter or name is invalid.
    """
    builder = SceneBuilder(options)
    mocap: list[str] = []
    pending: list[tuple[int, str, BodyRegion]] = []
    for slot, sphere in enumerate(spheres):
        body = sphere.name.replace("/", "_")
        if sphere.region is not None:
            region = sphere.region
            builder.add_compliant_sphere(body, sphere.radius, effective_mass(region), stiffness(region))
            mocap.append(body + "_anchor")
            pending.append((slot, body, region))
        else:
            builder.add_virtual_sphere(body, sphere.radius, rgba=SEEN_RGBA if sphere.detected else UNSEEN_RGBA)
            mocap.append(body)
    box_names = list(boxes or {})
    for name in box_names:
        builder.add_virtual_box(name, np.asarray((boxes or {})[name], dtype=float))
    model = builder.compile()
    physical = tuple(
        PhysicalBody(slot, body, region, model.body(body).id, model.geom(body + "_geom").id)
        for slot, body, region in pending
    )
    caps = [f"capsule_{c.name}" for c in builder.description.capsules]
    truth = GroundTruth(model, caps, mocap, physical, box_names)
    return SimCell(model, truth, tuple(mocap), physical, builder.description.joint_names)
