"""The ground truth's measurement of each tick written straight into the log: one compiled call per tick.

:meth:`GroundTruth.measure <pliant.sim.ground_truth.GroundTruth.measure>` returns a dict of fresh arrays, which
the loop then stores: about twenty numpy operations and allocations per tick. :class:`TruthRecorder` writes the
same values into the log's preallocated rows with one numba call (:func:`pliant.sim._kernels.record_truth`),
reading MuJoCo's state through views made once. It covers the scenes whose obstacles are spheres (and the
workbench), the paper's; a scene with obstacle capsules or boxes is measured and stored as before. Contact
forces still come from ``mj_contactForce``, but only for the robot's contacts (none: no Python loop at all).
The logged values are the same, bit for bit (tests/sim/test_truth_record.py).
"""

from __future__ import annotations

import mujoco
import numpy as np

from pliant._types import FloatArray
from pliant.geometry.obstacles import Obstacles
from pliant.sim._kernels import record_truth
from pliant.sim.ground_truth import GroundTruth
from pliant.sim.plant import MuJoCoPlant


class TruthRecorder:
    """Writes ``ground_truth``'s measurement of the plant's state into ``channels`` (a log's arrays, (T, ...)).

    Args:
        ground_truth: The cell's ground truth.
        plant: The plant it measures (its MuJoCo data is read through views).
        channels: The log's channels, with every name of ``ground_truth.channels``.
    """

    def __init__(self, ground_truth: GroundTruth, plant: MuJoCoPlant, channels: dict[str, FloatArray]) -> None:
        gt, m, d = ground_truth, ground_truth.model, plant.data
        self._gt, self._plant, self._channels = gt, plant, channels
        #: Whether the compiled call records the ticks (False: obstacle capsules or boxes, measured as before).
        self.fused = not (gt._ocap_mocap.size or gt._obox_mocap.size) and np.array_equal(
            gt._order, np.arange(len(gt._columns))
        )
        n_c, n_p = len(gt._cap), len(gt.physical)
        c = channels
        # the kernel's arguments that stay the same for the run, in its order, as one tuple (a tick passes six more)
        self._fixed = (
            d.geom_xpos, d.geom_xmat, d.xpos, d.qpos, d.mocap_pos, d.mocap_quat, gt._cap, gt._half, gt._radius,
            np.array([pb.slot for pb in gt.physical], dtype=np.int64),
            np.array([pb.body_id for pb in gt.physical], dtype=np.int64),
            int(gt._elbow),
            np.empty((n_c, 3)), np.empty((n_c, 3)), np.empty((n_c, len(gt._columns))),  # A, B, distances
            *(
                c[k]
                for k in (
                    "true_clearance", "obstacle_clearance", "table_clearance", "obstacle_centers", "obstacle_radii",
                    "elbow", "contact_force", "table_contact_force", "sim_qpos", "mocap_pos", "mocap_quat",
                )
            ),
        )  # fmt: skip
        self._zeros = np.zeros(n_p)
        robot = np.zeros(m.ngeom, dtype=bool)
        robot[gt._cap] = True
        self._robot_geom = robot

    def record(self, i: int, truth: Obstacles) -> None:
        """Tick ``i``: what :meth:`GroundTruth.measure` returns for ``truth``, stored in row ``i``."""
        if not self.fused:
            values = self._gt.measure(self._plant, truth)
            c = self._channels
            for name, value in values.items():
                c[name][i] = value
            return
        d = self._plant.data
        forces, floor = self._zeros, 0.0
        if d.ncon:
            geoms = d.contact.geom
            hits = np.flatnonzero(self._robot_geom[geoms].any(axis=1))
            if hits.size:
                forces, floor = self._contact_forces(d, hits, geoms)
        tissue = self._plant.tissue
        if tissue is not None:  # the bodies' tissue springs, in physical order
            forces = forces + tissue.forces
        has_plane = truth.plane_points.shape[0] > 0
        record_truth(i, truth.sphere_centers, truth.sphere_radii, has_plane, forces, floor, *self._fixed)

    def _contact_forces(self, d: mujoco.MjData, hits: np.ndarray, geoms: np.ndarray) -> tuple[FloatArray, float]:
        """The normal forces of the robot's contacts ``hits`` summed as ``GroundTruth._contact_forces`` sums them."""
        gt = self._gt
        forces = np.zeros(len(gt.physical))
        floor = 0.0
        f6 = gt._force6
        for j in hits.tolist():
            g1, g2 = int(geoms[j, 0]), int(geoms[j, 1])
            mujoco.mj_contactForce(gt.model, d, j, f6)
            body = gt._phys_geom.get(g1, gt._phys_geom.get(g2))
            if body is not None:
                forces[body] += abs(f6[0])
            elif gt._floor >= 0 and gt._floor in (g1, g2):
                floor += abs(f6[0])
        return forces, floor
