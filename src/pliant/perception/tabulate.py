"""A scene's true obstacles tabulated for many times at once: the closed loop's per-tick truth as table rows.

A scripted scene is a function of time alone, so the truth of every tick of a run can be computed before the
ticks in compiled code (:mod:`pliant.perception._kernels`) instead of one Python evaluation per tick.
:class:`TruthTable` holds it for a sequence of times and hands out tick ``k``'s truth as an
:class:`~pliant.geometry.obstacles.Obstacles` of row views (each tick its own rows: the sensor may hold a
frame's arrays while later ticks come). The values are bit for bit those of
:meth:`~pliant.perception.scene.ObstacleScene.truth` at the same times: the kernels repeat its scalar
arithmetic. A motion type the kernels do not know (a user's own :class:`~pliant.perception.motion.Motion`)
makes :func:`truth_table` return None: the caller evaluates the scene per tick.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from pliant._types import FloatArray
from pliant.geometry.obstacles import Obstacles, obstacles_from_fields
from pliant.perception import _kernels as K
from pliant.perception.motion import Conveyor, Motion, Park, Sinusoid, Static, Waypoints

if TYPE_CHECKING:
    from pliant.perception.scene import ObstacleScene


def tabulate_motion(motion: Motion, t: FloatArray) -> tuple[FloatArray, FloatArray] | None:
    """Positions and velocities (T, 3) of ``motion`` at the times ``t`` (T,), as ``motion.state(t[k])`` gives them
    one by one; None for a motion type without a kernel."""
    n = t.shape[0]
    p, v = np.empty((n, 3)), np.empty((n, 3))
    kind = type(motion)
    if kind is Static:
        assert isinstance(motion, Static)
        p[:] = motion.point
        v[:] = 0.0
    elif kind is Sinusoid:
        assert isinstance(motion, Sinusoid)
        w = 2.0 * math.pi * motion.frequency  # as the scalar path computes it
        K.sinusoid_table(t, float(w), motion.phase, motion._mid, motion._half, p, v)
    elif kind is Waypoints:
        assert isinstance(motion, Waypoints)
        K.waypoints_table(t, motion.times, motion.points, motion._delta, p, v)
    elif kind is Conveyor:
        assert isinstance(motion, Conveyor)
        K.conveyor_table(t, motion.start, motion.belt_velocity, motion.t_start, motion.t_stop, p, v)
    elif kind is Park:
        assert isinstance(motion, Park)
        inner = tabulate_motion(motion.motion, t)
        if inner is None:
            return None
        p, v = inner
        to = np.ascontiguousarray(motion.to, dtype=float)
        K.park_table(t, motion.after, motion.after + motion.duration, motion.duration, to, p, v)
    else:
        return None
    return p, v


class TruthTable:
    """The true obstacles of a scene at the times ``times`` (T,) [s], row ``k`` for ``times[k]``.

    Build it with :func:`truth_table`.
    """

    def __init__(self, scene: ObstacleScene, times: FloatArray, rows: dict[str, FloatArray]) -> None:
        self.times = times
        #: The times as Python floats (a tick compares its time with one of them).
        self.time_list: list[float] = times.tolist()
        self.n = len(self.time_list)
        plane = scene._plane
        template = Obstacles.trusted(
            sphere_centers=rows["centers"][0],
            sphere_radii=scene._radii,
            sphere_velocities=rows["velocities"][0],
            plane_points=plane.plane_points,
            plane_normals=plane.plane_normals,
            plane_influence=plane.plane_influence,  # type: ignore[arg-type]
            capsule_A=rows["capsule_A"][0],
            capsule_B=rows["capsule_B"][0],
            capsule_radii=scene._cradii,
            box_centers=rows["box_centers"][0],
            box_rotations=scene._box_rot,
            box_half_extents=scene._box_half,
            timestamp=0.0,
        )
        # Per tick, the moving fields are rows of the tables; the others are the scene's arrays, as in truth().
        # A table without columns (no capsules, no boxes) gives every tick its first row: an empty array has
        # nothing a later tick could change, and a row view less to make per tick.
        self._rows = tuple(rows[r] for r in _MOVING)
        self._empty = tuple(r[0] if r.shape[1] == 0 else None for r in self._rows)
        t = template
        assert t.plane_influence is not None  # the scene's plane has its influence filled in
        self._fixed = (
            t.sphere_radii, t.plane_points, t.plane_normals, t.plane_influence, t.capsule_radii, t.box_rotations,
            t.box_half_extents,
        )  # fmt: skip

    def __len__(self) -> int:
        return self.n

    def obstacles(self, k: int) -> Obstacles:
        """Tick ``k``'s truth, as :meth:`ObstacleScene.truth` at ``times[k]`` returns it (arrays: row views)."""
        c, v, a, b, va, vb, bc, bv = self._rows
        c0, v0, a0, b0, va0, vb0, bc0, bv0 = self._empty
        r, pp, pn, pi, cr, rot, half = self._fixed
        # all 19 fields, positionally: what Obstacles.trusted makes of these, without its call and defaults
        return obstacles_from_fields(
            c[k] if c0 is None else c0, r, v[k] if v0 is None else v0, pp, pn, pi, a[k] if a0 is None else a0,
            b[k] if b0 is None else b0, cr, self.time_list[k], bc[k] if bc0 is None else bc0, rot, half,
            va[k] if va0 is None else va0, vb[k] if vb0 is None else vb0, bv[k] if bv0 is None else bv0,
            None, None, None,
        )  # fmt: skip


#: The tables of the moving fields, in ``obstacles``' order: sphere centres and velocities, capsule endpoints A
#: and B, their velocities (one table for both), box centres and velocities.
_MOVING = ("centers", "velocities", "capsule_A", "capsule_B", "capsule_v", "capsule_v", "box_centers", "box_v")


def _tracks(tracks: tuple[Motion, ...], t: FloatArray) -> tuple[FloatArray, FloatArray] | None:
    """Positions and velocities (T, N, 3) of N motions (None if one has no kernel)."""
    p, v = np.empty((t.shape[0], len(tracks), 3)), np.empty((t.shape[0], len(tracks), 3))
    for i, motion in enumerate(tracks):
        pv = tabulate_motion(motion, t)
        if pv is None:
            return None
        p[:, i], v[:, i] = pv
    return p, v


def truth_table(scene: ObstacleScene, times: FloatArray) -> TruthTable | None:
    """The scene's truth at each of ``times`` (T,) [s]; None when a motion has no kernel (evaluate per tick)."""
    t = np.ascontiguousarray(times, dtype=np.float64)
    spheres = _tracks(tuple(tr.motion for tr in scene._spheres), t)
    capsules = _tracks(tuple(tr.motion for tr in scene._capsules), t)
    boxes = _tracks(tuple(tr.motion for tr in scene._boxes), t)
    if spheres is None or capsules is None or boxes is None:
        return None
    n_tr, n = scene._n_tr, scene._radii.shape[0]
    centers, vel = np.empty((t.shape[0], n, 3)), np.empty((t.shape[0], n, 3))
    centers[:, :n_tr], vel[:, :n_tr] = spheres
    if scene.human is not None:  # its Hermite table at each time, then lifted to the floor it stands on
        table = scene.human._p["table"]
        hc, hv = np.empty((t.shape[0], n - n_tr, 3)), np.empty((t.shape[0], n - n_tr, 3))
        K.hermite_table(t, table.t0, table.h, table.t_wrap, table.period, table.last, table.pos, table.hvel, hc, hv)
        centers[:, n_tr:] = hc
        centers[:, n_tr:, 2] += scene._human_floor
        vel[:, n_tr:] = hv
    mid, cap_v = capsules
    mid += scene._cap_offsets
    half = 0.5 * scene._segments
    box_c, box_v = boxes
    box_c += scene._box_offsets
    rows = {
        "centers": centers,
        "velocities": vel,
        "capsule_A": mid - half,
        "capsule_B": mid + half,
        "capsule_v": cap_v,
        "box_centers": box_c,
        "box_v": box_v,
    }
    return TruthTable(scene, t, rows)
