"""Ground truth of a simulated run: the obstacle bodies placed where the world is, and what really happened.

The controller sees what perception delivers; a run is judged by what MuJoCo simulated. :class:`GroundTruth`
writes the true obstacle positions into the scene's mocap bodies (:meth:`GroundTruth.place`) and, after each
physics step, measures from MuJoCo's own state (:meth:`GroundTruth.measure`):

- the true signed clearance of every robot capsule to every sphere, from the capsule geoms as MuJoCo placed
  them (independent of the controller's Pinocchio model); a physical body is taken where its springs carried
  it, not where its anchor is;
- the clearance of the capsules to the workbench plane z = 0;
- the normal contact force on each physical body and on the workbench, summed over MuJoCo's contacts.

It returns these as values; the closed loop (:func:`pliant.sim.loop.run_closed_loop`) stores them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from pliant._types import FloatArray
from pliant.body.iso15066 import BodyRegion
from pliant.errors import ConfigError
from pliant.geometry.distances import capsule_sphere_distance_unchecked
from pliant.geometry.obstacles import Obstacles
from pliant.sim._kernels import geom_capsule_endpoints
from pliant.sim.plant import MuJoCoPlant

#: The body whose world position is logged as the ``elbow`` channel (the iiwa14's link 4).
ELBOW_BODY = "iiwa_link_4"
#: The workbench plane geom of :class:`~pliant.sim.scene.SceneBuilder`.
FLOOR_GEOM = "workbench"


@dataclass(frozen=True, slots=True)
class PhysicalBody:
    """A sphere that exists in MuJoCo as a mass on a spring (ISO/TS 15066 body model).

    Attributes:
        slot: Row of the sphere in the true obstacles' ``sphere_centers``.
        name: MuJoCo body name (its mocap anchor is ``name + "_anchor"``).
        region: The ISO/TS 15066 body region whose mass, spring and force limits it has.
        body_id: MuJoCo body id.
        geom_id: MuJoCo id of its sphere geom.
    """

    slot: int
    name: str
    region: BodyRegion
    body_id: int
    geom_id: int


class GroundTruth:
    """Places the true obstacles in the scene and measures true clearances and contact forces.

    Args:
        model: The compiled scene (:class:`~pliant.sim.scene.SceneBuilder`).
        capsule_geoms: Names of the robot's capsule geoms, in capsule order (C).
        sphere_mocap: Per true sphere slot (N), the mocap body that carries it (the sphere itself, or the anchor
            of a physical body).
        physical: The physical bodies among the spheres (P).
        box_mocap: Mocap bodies of boxes (e.g. a chassis on a conveyor), in the row order of ``place``'s boxes.
        elbow_body: Body logged as ``elbow``.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        capsule_geoms: Sequence[str],
        sphere_mocap: Sequence[str],
        physical: Sequence[PhysicalBody] = (),
        box_mocap: Sequence[str] = (),
        elbow_body: str = ELBOW_BODY,
    ) -> None:
        self.model = model
        self.physical = tuple(physical)
        self._cap = np.array([model.geom(n).id for n in capsule_geoms], dtype=np.int64)
        self._half = model.geom_size[self._cap, 1].copy()
        self._radius = model.geom_size[self._cap, 0].copy()
        self._robot_geoms = set(self._cap.tolist())
        self._phys_geom = {pb.geom_id: i for i, pb in enumerate(self.physical)}
        self._sphere_mocap = _mocap_ids(model, sphere_mocap)
        self._box_mocap = _mocap_ids(model, box_mocap)
        self._elbow = model.body(elbow_body).id
        self._floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR_GEOM)
        self._force6 = np.zeros(6)
        self._A = np.empty((len(self._cap), 3))
        self._B = np.empty((len(self._cap), 3))

    @property
    def channels(self) -> dict[str, tuple[int, ...]]:
        """Name -> shape of one sample of every value :meth:`measure` returns."""
        n, c, p = len(self._sphere_mocap), len(self._cap), len(self.physical)
        return {
            "true_clearance": (c,),
            "obstacle_clearance": (n,),
            "table_clearance": (),
            "obstacle_centers": (n, 3),
            "obstacle_radii": (n,),
            "elbow": (3,),
            "contact_force": (p,),
            "table_contact_force": (),
        }

    def place(self, plant: MuJoCoPlant, spheres: FloatArray, boxes: FloatArray | None = None) -> None:
        """Move the obstacle bodies: sphere slot i to ``spheres[i]`` (N, 3) [m], box j to ``boxes[j]`` (B, 3) [m]."""
        d = plant.data
        if self._sphere_mocap.size:
            d.mocap_pos[self._sphere_mocap] = spheres
        if boxes is not None and self._box_mocap.size:
            d.mocap_pos[self._box_mocap] = boxes

    def capsules(self, plant: MuJoCoPlant) -> tuple[FloatArray, FloatArray]:
        """The robot's capsule endpoints (C, 3) each [m] as MuJoCo placed them (fresh arrays)."""
        d = plant.data
        geom_capsule_endpoints(d.geom_xpos, d.geom_xmat, self._cap, self._half, self._A, self._B)
        return self._A.copy(), self._B.copy()

    def measure(self, plant: MuJoCoPlant, truth: Obstacles) -> dict[str, FloatArray | float]:
        """What happened in the plant's current state, with the true obstacles ``truth`` of this tick.

        Returns:
            Fresh values keyed as :attr:`channels`: ``true_clearance`` (C,) per capsule and ``obstacle_clearance``
            (N,) per sphere [m] (signed: negative in penetration), ``obstacle_centers`` (N, 3) and
            ``obstacle_radii`` (N,) [m] (these four only when there are spheres), ``table_clearance`` [m] (only
            when ``truth`` has a plane), ``elbow`` (3,) [m], ``contact_force`` (P,) and ``table_contact_force``
            [N] (normal force, summed over contacts).
        """
        d = plant.data
        out: dict[str, FloatArray | float] = {}
        A, B = self.capsules(plant)
        if self._sphere_mocap.size:
            centers = truth.sphere_centers.copy()
            for pb in self.physical:
                centers[pb.slot] = d.xpos[pb.body_id]
            radii = np.array(truth.sphere_radii, dtype=float)
            dist = capsule_sphere_distance_unchecked(A, B, self._radius, centers, radii)
            out["true_clearance"] = dist.min(axis=1)
            out["obstacle_clearance"] = dist.min(axis=0)
            out["obstacle_centers"] = centers
            out["obstacle_radii"] = radii
        if truth.n_planes:  # the workbench z = 0: the lower endpoint minus the radius
            out["table_clearance"] = float((np.minimum(A[:, 2], B[:, 2]) - self._radius).min())
        out["elbow"] = d.xpos[self._elbow].copy()
        out["contact_force"], out["table_contact_force"] = self._contact_forces(d)
        return out

    def _contact_forces(self, d: mujoco.MjData) -> tuple[FloatArray, float]:
        """Normal force [N] of every robot contact: per physical body (P,), and with the workbench."""
        forces = np.zeros(len(self.physical))
        floor = 0.0
        for j in range(d.ncon):
            con = d.contact[j]
            g1, g2 = int(con.geom1), int(con.geom2)
            if not ({g1, g2} & self._robot_geoms):
                continue
            mujoco.mj_contactForce(self.model, d, j, self._force6)
            body = self._phys_geom.get(g1, self._phys_geom.get(g2))
            if body is not None:
                forces[body] += abs(self._force6[0])
            elif self._floor >= 0 and self._floor in (g1, g2):
                floor += abs(self._force6[0])
        return forces, floor


def _mocap_ids(model: mujoco.MjModel, bodies: Sequence[str]) -> NDArray[np.intp]:
    """Mocap indices of the named bodies."""
    ids = [int(model.body_mocapid[model.body(name).id]) for name in bodies]
    fixed = [n for n, i in zip(bodies, ids, strict=True) if i < 0]
    if fixed:
        raise ConfigError(f"mocap bodies: expected bodies with mocap=True, got fixed or jointed bodies {fixed}")
    return np.array(ids, dtype=np.intp)
