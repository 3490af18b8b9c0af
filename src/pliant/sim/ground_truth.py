"""Ground truth of a simulated run: the obstacle bodies placed where the world is, and what really happened.

The controller sees what perception delivers; a run is judged by what MuJoCo simulated. :class:`GroundTruth`
writes the true obstacle positions into the scene's mocap bodies (:meth:`GroundTruth.place`) and, after each
physics step, measures from MuJoCo's own state (:meth:`GroundTruth.measure`):

- the true signed clearance of every robot capsule to every obstacle (sphere, capsule, oriented box), from the
  capsule geoms as MuJoCo placed them (independent of the controller's Pinocchio model) and the obstacle geoms'
  poses in MuJoCo (their mocap bodies' poses and the geoms' frames on them); a physical body is taken where its
  springs carried it, not where its anchor is;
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
from pliant.geometry.box import capsule_box
from pliant.geometry.distances import capsule_capsule, capsule_sphere_distance_unchecked
from pliant.geometry.obstacles import Obstacles
from pliant.geometry.quaternion import quat_to_rotmat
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
        box_mocap: Mocap bodies of boxes that the world moves (e.g. a chassis on a conveyor), in the row order of
            ``place``'s boxes; no clearance is measured to them.
        elbow_body: Body logged as ``elbow``.
        obstacle_capsules: Per true capsule row (K), the mocap body whose one capsule geom is that obstacle.
        obstacle_boxes: Per true box row (M), the mocap body whose one box geom is that obstacle.
        columns: The order of the per-obstacle channels (``obstacle_clearance``, ``obstacle_centers``,
            ``obstacle_radii``) as (shape, row) pairs, shape ``"sphere"``, ``"capsule"`` or ``"box"``, each row once
            (e.g. the scenario's obstacle order); None: the spheres, then the capsules, then the boxes.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        capsule_geoms: Sequence[str],
        sphere_mocap: Sequence[str],
        physical: Sequence[PhysicalBody] = (),
        box_mocap: Sequence[str] = (),
        elbow_body: str = ELBOW_BODY,
        *,
        obstacle_capsules: Sequence[str] = (),
        obstacle_boxes: Sequence[str] = (),
        columns: Sequence[tuple[str, int]] | None = None,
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
        # the rows place() writes: a slice where the bodies are consecutive mocap rows (a third of the cost)
        self._sphere_rows, self._box_rows = _rows(self._sphere_mocap), _rows(self._box_mocap)
        self._elbow = model.body(elbow_body).id
        self._floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR_GEOM)
        self._force6 = np.zeros(6)
        self._A = np.empty((len(self._cap), 3))
        self._B = np.empty((len(self._cap), 3))
        self._ocap_mocap = _mocap_ids(model, obstacle_capsules)
        self._ocap_geom = _only_geom(model, obstacle_capsules, mujoco.mjtGeom.mjGEOM_CAPSULE)
        self._obox_mocap = _mocap_ids(model, obstacle_boxes)
        self._obox_geom = _only_geom(model, obstacle_boxes, mujoco.mjtGeom.mjGEOM_BOX)
        self._columns, self._order = _column_order(
            columns, len(self._sphere_mocap), len(self._ocap_mocap), len(self._obox_mocap)
        )

    @property
    def channels(self) -> dict[str, tuple[int, ...]]:
        """Name -> shape of one sample of every value :meth:`measure` returns."""
        n, c, p = len(self._columns), len(self._cap), len(self.physical)
        return {
            "true_clearance": (c,),
            "obstacle_clearance": (n,),
            "table_clearance": (),
            "obstacle_centers": (n, 3),
            "obstacle_radii": (n,),
            "elbow": (3,),
            "contact_force": (p,),
            "table_contact_force": (),
            **self.pose_channels,
        }

    @property
    def pose_channels(self) -> dict[str, tuple[int, ...]]:
        """Name -> shape of the scene's pose per tick, what a replay draws: ``sim_qpos`` (nq,) (the robot and the
        springs of physical bodies), ``mocap_pos`` (nmocap, 3) [m] and ``mocap_quat`` (nmocap, 4) (w, x, y, z)."""
        m = self.model
        return {"sim_qpos": (m.nq,), "mocap_pos": (m.nmocap, 3), "mocap_quat": (m.nmocap, 4)}

    @property
    def mocap_body_names(self) -> tuple[str, ...]:
        """Names of the scene's mocap bodies, in the row order of the ``mocap_pos`` / ``mocap_quat`` channels."""
        m = self.model
        bodies = sorted((int(m.body_mocapid[b]), b) for b in range(m.nbody) if m.body_mocapid[b] >= 0)
        return tuple(m.body(b).name for _, b in bodies)

    def place(
        self, plant: MuJoCoPlant, spheres: FloatArray, boxes: FloatArray | None = None, truth: Obstacles | None = None
    ) -> None:
        """Move the obstacle bodies: sphere slot i to ``spheres[i]`` (N, 3) [m], box j to ``boxes[j]`` (B, 3) [m].

        With ``truth`` (the true obstacles of this tick), obstacle capsule k goes to its mid point
        ``(capsule_A[k] + capsule_B[k]) / 2`` and obstacle box m to ``box_centers[m]`` [m]; their orientations are
        the geoms' own (fixed when the cell is built).
        """
        pos = plant.mocap_pos  # a view made once: each data.mocap_pos makes a new array object
        if self._sphere_mocap.size:
            pos[self._sphere_rows] = spheres
        if boxes is not None and self._box_mocap.size:
            pos[self._box_rows] = boxes
        if truth is not None:
            if self._ocap_mocap.size:
                pos[self._ocap_mocap] = 0.5 * (truth.capsule_A + truth.capsule_B)
            if self._obox_mocap.size:
                pos[self._obox_mocap] = truth.box_centers

    def capsules(self, plant: MuJoCoPlant) -> tuple[FloatArray, FloatArray]:
        """The robot's capsule endpoints (C, 3) each [m] as MuJoCo placed them (fresh arrays)."""
        d = plant.data
        geom_capsule_endpoints(d.geom_xpos, d.geom_xmat, self._cap, self._half, self._A, self._B)
        return self._A.copy(), self._B.copy()

    def measure(self, plant: MuJoCoPlant, truth: Obstacles) -> dict[str, FloatArray | float]:
        """What happened in the plant's current state, with the true obstacles ``truth`` of this tick.

        Returns:
            Fresh values keyed as :attr:`channels`: ``true_clearance`` (C,) per robot capsule to the nearest
            obstacle and ``obstacle_clearance`` (N,) per obstacle column [m] (signed: negative in penetration),
            ``obstacle_centers`` (N, 3) (a sphere's centre, a capsule's mid point, a box's centre) and
            ``obstacle_radii`` (N,) [m] (NaN for a box) (these four only when there are obstacles),
            ``table_clearance`` [m] (only when ``truth`` has a plane), ``elbow`` (3,) [m], ``contact_force`` (P,)
            and ``table_contact_force`` [N] (normal force, summed over contacts). Spheres are taken from ``truth``
            (a physical one where its springs carried it), capsules and boxes from their MuJoCo geoms.
        """
        d = plant.data
        out: dict[str, FloatArray | float] = {}
        A, B = self.capsules(plant)
        if self._columns:
            centers = truth.sphere_centers.copy()
            for pb in self.physical:
                centers[pb.slot] = d.xpos[pb.body_id]
            radii = np.array(truth.sphere_radii, dtype=float)
            dist = capsule_sphere_distance_unchecked(A, B, self._radius, centers, radii)
            if self._ocap_mocap.size or self._obox_mocap.size:
                dist, centers, radii = self._with_solids(d, A, B, dist, centers, radii)
            out["true_clearance"] = dist.min(axis=1)
            out["obstacle_clearance"] = dist.min(axis=0)
            out["obstacle_centers"] = centers
            out["obstacle_radii"] = radii
        if truth.n_planes:  # the workbench z = 0: the lower endpoint minus the radius
            out["table_clearance"] = float((np.minimum(A[:, 2], B[:, 2]) - self._radius).min())
        out["elbow"] = d.xpos[self._elbow].copy()
        out["contact_force"], out["table_contact_force"] = self._contact_forces(d)
        if plant.tissue is not None:  # the bodies' tissue springs (pliant.sim.tissue), in physical order
            out["contact_force"] = out["contact_force"] + plant.tissue.forces
        out["sim_qpos"], out["mocap_pos"], out["mocap_quat"] = d.qpos.copy(), d.mocap_pos.copy(), d.mocap_quat.copy()
        return out

    def _geom_poses(self, d: mujoco.MjData, mocap: NDArray[np.intp], geoms: NDArray[np.intp]) -> tuple[FloatArray, ...]:
        """World position (G, 3) [m] and rotation (G, 3, 3) of geoms on mocap bodies, from the bodies' current
        ``mocap_pos`` / ``mocap_quat`` and the geoms' frames in the model (valid before any physics step)."""
        m = self.model
        body_rot = quat_to_rotmat(d.mocap_quat[mocap])
        pos = d.mocap_pos[mocap] + np.einsum("gij,gj->gi", body_rot, m.geom_pos[geoms])
        return pos, body_rot @ quat_to_rotmat(m.geom_quat[geoms])

    def _with_solids(
        self, d: mujoco.MjData, A: FloatArray, B: FloatArray, dist: FloatArray, centers: FloatArray, radii: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Append the capsule and box columns to the sphere distances (C, N) and put all in column order."""
        m = self.model
        dists, cents, rads = [dist], [centers], [radii]
        if self._ocap_mocap.size:
            pos, rot = self._geom_poses(d, self._ocap_mocap, self._ocap_geom)
            half = m.geom_size[self._ocap_geom, 1]
            axis = rot[:, :, 2] * half[:, None]
            r = m.geom_size[self._ocap_geom, 0].copy()
            dists.append(capsule_capsule(A, B, self._radius, pos - axis, pos + axis, r).distance)
            cents.append(pos)
            rads.append(r)
        if self._obox_mocap.size:
            pos, rot = self._geom_poses(d, self._obox_mocap, self._obox_geom)
            half3 = m.geom_size[self._obox_geom]
            dists.append(capsule_box(A, B, self._radius, pos, rot, half3).distance)
            cents.append(pos)
            rads.append(np.full(len(self._obox_geom), np.nan))
        order = self._order
        return (
            np.concatenate(dists, axis=1)[:, order],
            np.concatenate(cents)[order],
            np.concatenate(rads)[order],
        )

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


def _only_geom(model: mujoco.MjModel, bodies: Sequence[str], kind: mujoco.mjtGeom) -> NDArray[np.intp]:
    """The one geom of type ``kind`` on each named body."""
    ids = []
    for name in bodies:
        b = model.body(name).id
        geoms = [g for g in range(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b])]
        match = [g for g in geoms if model.geom_type[g] == kind]
        if len(match) != 1:
            raise ConfigError(f"obstacle body {name!r}: expected one {kind.name} geom, got {len(match)}")
        ids.append(match[0])
    return np.array(ids, dtype=np.intp)


def _column_order(
    columns: Sequence[tuple[str, int]] | None, n_spheres: int, n_capsules: int, n_boxes: int
) -> tuple[tuple[tuple[str, int], ...], NDArray[np.intp]]:
    """The validated columns and, per column, its index among [spheres, capsules, boxes] concatenated."""
    counts = {"sphere": n_spheres, "capsule": n_capsules, "box": n_boxes}
    start = {"sphere": 0, "capsule": n_spheres, "box": n_spheres + n_capsules}
    if columns is None:
        cols = [(k, i) for k in ("sphere", "capsule", "box") for i in range(counts[k])]
    else:
        cols = [(str(k), int(i)) for k, i in columns]
    expected = sorted((k, i) for k in counts for i in range(counts[k]))
    if sorted(cols) != expected:
        raise ConfigError(
            f"columns: expected each of the {n_spheres} sphere, {n_capsules} capsule and {n_boxes} box rows once "
            f"as (shape, row) pairs, got {cols}"
        )
    return tuple(cols), np.array([start[k] + i for k, i in cols], dtype=np.intp)


def _rows(ids: NDArray[np.intp]) -> slice | NDArray[np.intp]:
    """``ids`` as a slice when they are consecutive ascending rows (the same rows, written faster), else ``ids``."""
    if ids.size and np.array_equal(ids, np.arange(ids[0], ids[0] + ids.size)):
        return slice(int(ids[0]), int(ids[0]) + ids.size)
    return ids


def _mocap_ids(model: mujoco.MjModel, bodies: Sequence[str]) -> NDArray[np.intp]:
    """Mocap indices of the named bodies."""
    ids = [int(model.body_mocapid[model.body(name).id]) for name in bodies]
    fixed = [n for n, i in zip(bodies, ids, strict=True) if i < 0]
    if fixed:
        raise ConfigError(f"mocap bodies: expected bodies with mocap=True, got fixed or jointed bodies {fixed}")
    return np.array(ids, dtype=np.intp)
