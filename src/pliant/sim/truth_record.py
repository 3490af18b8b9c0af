"""The ground truth's measurement of each tick written into preallocated rows: one compiled call per tick.

:meth:`GroundTruth.measure <pliant.sim.ground_truth.GroundTruth.measure>` returns a dict of fresh arrays, which
the loop then stores: about twenty numpy operations and allocations per tick. :class:`TruthRecorder` writes the
same values with one numba call (:func:`pliant.sim._kernels.record_truth`), reading MuJoCo's state through
views made once, into a row of a block that is copied into the log's channels every :data:`CHUNK` ticks and
by :meth:`TruthRecorder.flush`. It covers the scenes whose obstacles are spheres (and the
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

#: Rows of the recorder's block: flushed into the log every CHUNK ticks.
CHUNK = 1000

#: The ground truth's channels the kernel writes, in the order of its row's columns.
_CHANNELS = (
    "true_clearance", "obstacle_clearance", "table_clearance", "obstacle_centers", "obstacle_radii", "elbow",
    "contact_force", "table_contact_force", "sim_qpos", "mocap_pos", "mocap_quat",
)  # fmt: skip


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
        # The kernel writes a tick's values into a row of a block of CHUNK rows (its channels flattened side by
        # side) that flush copies into the log's channels: one output array for the call instead of eleven.
        shapes = [c[k].shape[1:] for k in _CHANNELS]
        self._cols = np.cumsum([0, *(int(np.prod(sh)) for sh in shapes)]).astype(np.int64)
        n_rows = len(c["true_clearance"]) if self.fused else 0
        self._rows = np.full((min(CHUNK, max(n_rows, 1)), int(self._cols[-1])), np.nan)
        self._base = 0  # the log row of the block's first row
        ids = np.array(
            [*gt._cap, *(pb.slot for pb in gt.physical), *(pb.body_id for pb in gt.physical), gt._elbow],
            dtype=np.int64,
        )
        # the kernel's arguments that stay the same for the run, in its order, as one tuple (a tick passes six more)
        self._fixed = (
            d.geom_xpos, d.geom_xmat, d.xpos, d.qpos, d.mocap_pos, d.mocap_quat, ids,
            np.stack([gt._half, gt._radius]).astype(float).reshape(2, n_c), np.empty((2, n_c, 3)),
            np.empty((n_c, len(gt._columns))), self._rows, self._cols,
        )  # fmt: skip
        self._zeros = np.zeros(n_p)
        robot = np.zeros(m.ngeom, dtype=bool)
        robot[gt._cap] = True
        self._robot_geom = robot

    def record(self, i: int, truth: Obstacles) -> None:
        """Tick ``i``: what :meth:`GroundTruth.measure` returns for ``truth``, stored in row ``i`` (in the log's
        channels after :meth:`flush`; ticks in increasing order, as the loop records them: a block flushed
        again after going back rewrites its rows that were not recorded again with NaN)."""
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
        j = i - self._base
        if not 0 <= j < self._rows.shape[0]:  # past the block (or before it): start a block at row i
            self.flush()
            self._rows.fill(np.nan)  # a row no tick writes stays NaN, as the log's rows are allocated
            self._base, j = i, 0
        has_plane = truth.plane_points.shape[0] > 0
        record_truth(j, truth.sphere_centers, truth.sphere_radii, has_plane, forces, floor, *self._fixed)

    def flush(self) -> None:
        """Copy the block's rows into the log's channels (call after the last tick; recording may go on: the block
        keeps its rows until the next block starts)."""
        if not self.fused:
            return
        rows, c, cols = self._rows, self._channels, self._cols
        n = max(0, min(rows.shape[0], len(c["true_clearance"]) - self._base))
        for k, name in enumerate(_CHANNELS):
            out = c[name][self._base : self._base + n]
            out[...] = rows[:n, cols[k] : cols[k + 1]].reshape(out.shape)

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
