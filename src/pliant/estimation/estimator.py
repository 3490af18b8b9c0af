"""Obstacle state estimation: a constant-velocity Kalman filter per tracked point (docs/algorithm.md §9).

:class:`ObstacleEstimator` takes the sensor's frames (:meth:`~ObstacleEstimator.update`, at the sensor rate, on the
frame's own time stamp: the time it was *taken*) and predicts every tracked obstacle to the control tick's time
(:meth:`~ObstacleEstimator.predict`, every tick, allocation-free). Tracked points: sphere centres, both capsule
endpoints, box centres. Radii, box rotations and half extents and the planes pass through from the latest frame
that measured them; measured velocities are not used (the filter estimates its own).

Association is by id (``Obstacles.sphere_ids``, ``capsule_ids``, ``box_ids``; ``None`` is the row index), per shape
kind. A new id opens a track at the measurement (velocity 0, std ``initial_velocity_std``). An id a frame leaves
out, or whose row is bad (a non-finite point or size, a negative size, a box rotation that is not proper), coasts;
after ``lost_timeout`` of frame time without a good row its track is deleted. A frame whose time stamp is not
later than the last one is ignored and counted.
"""

from __future__ import annotations

import math

import numpy as np

from pliant._types import BoolArray, FloatArray, IntArray
from pliant.estimation._kernels import (
    PREDICT_INFLATE,
    STATE_COLS,
    init_point,
    layout,
    predict_points,
    update_points,
    update_same_tracks,
    workspace_size,
)
from pliant.estimation.estimate import EstimatedObstacles
from pliant.estimation.frame import read_frame, track_slots
from pliant.estimation.params import EstimatorParams
from pliant.geometry.obstacles import ROTATION_TOLERANCE, Obstacles

_KINDS = ("sphere", "capsule", "box")
_NO_ROT = np.zeros((0, 3, 3))
_NO_IDS = np.zeros(0, dtype=np.int64)  # a kind without ids in the fast path (its by-row bit is set)
_set = object.__setattr__


class ObstacleEstimator:
    """Tracks of every obstacle point, updated at the sensor rate and predicted at the control rate.

    Args:
        params: Filter, gate and track-management parameters (default :class:`EstimatorParams`).

    Counters (since the last :meth:`reset`): ``outliers`` (point measurements the gate rejected),
    ``reinitialised`` (points restarted after ``reinit_frames`` consecutive outliers), ``bad_rows`` (rows skipped
    for non-finite or invalid values: they open no track, and a track they belong to coasts), ``stamps_ignored``
    (frames with a repeated, backward or non-finite time stamp), ``tracks_opened``, ``tracks_deleted``.
    """

    _est: EstimatedObstacles

    def __init__(self, params: EstimatorParams | None = None) -> None:
        self.params = params if params is not None else EstimatorParams()
        self._q, self._coast = self.params.process_noise, self.params.coast_time  # (per tick: no attribute chain)
        self._counts = np.zeros(2, dtype=np.int64)  # outliers, re-initialisations (written by the kernel)
        prm = self.params
        self._r2, self._v02 = prm.measurement_std**2, prm.initial_velocity_std**2
        # the fast path's parameters (one array: each kernel argument costs ~0.1 us of dispatch)
        self._prm = np.array([self._q, self._r2, self._v02, prm.gate, float(prm.reinit_frames), ROTATION_TOLERANCE])
        #: Take frames that measure exactly the current tracks in one kernel call (False: always the general path;
        #: the tests compare both).
        self.fast_path = True
        #: Frames the fast path took (since the last :meth:`reset`).
        self.fast_frames = 0
        self.reset()

    def __setstate__(self, state: dict[str, object]) -> None:
        """A copy (``copy.deepcopy``, pickle) gets its arrays as separate copies, no longer views of its kernels'
        workspace: lay them out again from the copied values, or the copy would predict from a frozen state."""
        self.__dict__.update(state)
        self._build(np.array(self._state), np.array(self._est.sizes), self._rot)

    @property
    def outliers(self) -> int:
        return int(self._counts[0])

    @property
    def reinitialised(self) -> int:
        return int(self._counts[1])

    @property
    def estimate(self) -> EstimatedObstacles:
        """The current output object (as last predicted)."""
        return self._est

    @property
    def n_tracks(self) -> int:
        """Tracked rows (spheres + capsules + boxes)."""
        return sum(ids.shape[0] for ids in self._ids)

    def reset(self) -> None:
        """Forget every track and counter."""
        self._counts[:] = 0
        self.bad_rows = 0
        #: Bad rows of the newest frame taken (the controller flags ``OBSTACLES_DROPPED`` while it is > 0).
        self.frame_bad_rows = 0
        self.stamps_ignored = 0
        self.tracks_opened = 0
        self.tracks_deleted = 0
        self.fast_frames = 0
        self._last_stamp = -math.inf
        self._ids: list[IntArray] = [np.zeros(0, dtype=np.int64) for _ in _KINDS]
        self._seen: list[FloatArray] = [np.zeros(0) for _ in _KINDS]
        self._planes = (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
        self._plane_src: tuple[object, object, object] = (None, None, None)
        self._identity = [True, True, True]  # per kind: the track ids are 0, 1, ... (the frames' row index)
        self._build(np.zeros((0, STATE_COLS)), np.zeros(0), np.zeros((0, 3, 3)))
        self._est.measured = None

    # -- the output layout --------------------------------------------------------------------------
    def _build(self, state: FloatArray, sizes: FloatArray, rot: FloatArray) -> None:
        """(Re)allocate the output for the track set in ``self._ids``: points [spheres | capsule A | capsule B |
        boxes], rows [spheres | capsules | boxes], sizes [sphere radii | capsule radii | box half extents]."""
        n, k, m = (ids.shape[0] for ids in self._ids)
        p = n + 2 * k + m
        # state, predictions, row sigmas, sizes and seen times in one buffer (the kernels' workspace), views of it
        r, s = n + k + m, n + k + 3 * m
        self._ws = np.zeros(workspace_size(p, r, s))
        self._state, self._pv, row_sigma, sizes_ws, inflated, self._seen_all = layout(self._ws, p, r, s)
        self._state[:] = state
        sizes_ws[:] = sizes
        self._seen_all[:] = np.concatenate(self._seen)
        self._pos, self._vel = self._pv[0], self._pv[1]
        point_row = np.concatenate([np.arange(n), n + np.arange(k), n + np.arange(k), n + k + np.arange(m)])
        size_row = np.concatenate([np.arange(n), n + np.arange(k), np.repeat(n + k + np.arange(m), 3)])
        self._rows = np.ascontiguousarray(np.concatenate([point_row, size_row]), dtype=np.int64)
        # PREDICT_INFLATE (no type dispatch) reads these two as float64 / int64 C-contiguous: they are
        assert self._ws.dtype == np.float64 and self._ws.flags.c_contiguous and self._rows.flags.c_contiguous
        # ids and seen times of every kind in one buffer each (the fast path's arguments), per kind a view
        self._known = np.concatenate(self._ids).astype(np.int64)
        self._ids = [self._known[:n], self._known[n : n + k], self._known[n + k :]]
        self._seen = [self._seen_all[:n], self._seen_all[n : n + k], self._seen_all[n + k :]]
        self._by_row_ok = sum(1 << j for j in range(3) if self._identity[j])
        sizes = sizes_ws
        self._rot = np.ascontiguousarray(rot, dtype=np.float64)
        pos, vel = self._pos, self._vel
        pp, pn, pi = self._planes
        measured = self._est.measured if hasattr(self, "_est") else None
        obstacles = Obstacles.trusted(
            pos[:n], sizes[:n], vel[:n], pp, pn, pi,
            pos[n : n + k], pos[n + k : n + 2 * k], sizes[n : n + k], None,
            pos[n + 2 * k :], self._rot, sizes[n + k :].reshape(m, 3),
            vel[n : n + k], vel[n + k : n + 2 * k], vel[n + 2 * k :],
            self._ids[0], self._ids[1], self._ids[2],
        )  # fmt: skip
        self._est = EstimatedObstacles(obstacles, row_sigma, sizes, self._rows[p:], n, k, inflated)
        self._est.measured = measured
        self._nkm = (n, k, m)
        self._n_points = p

    # -- the control rate -----------------------------------------------------------------------------
    def predict(self, t: float) -> EstimatedObstacles:
        """Every track predicted to the control time ``t`` [s] (docs/algorithm.md §9.3); allocation-free.

        Returns the same :class:`EstimatedObstacles` until the track set changes; its arrays are overwritten.
        """
        est = self._est
        predict_points(self._ws, self._rows, t, self._q, self._coast, self._n_points)
        _set(est.obstacles, "timestamp", t)
        est.t = t
        return est

    def predict_inflated(self, t: float, k: float, bound: float) -> EstimatedObstacles:
        """:meth:`predict` and the uncertainty inflation of docs/algorithm.md §9.4 in one compiled call (the tick's).

        Also writes ``estimate.inflated[i] = sizes[i] + min(k sigma_row(i), bound)`` [m] (a NaN sigma grows by
        ``bound``): the numbers of :meth:`predict` followed by
        :meth:`pliant.control.safety.SafetyLayer.filter_estimated`. Allocation-free.

        Args:
            t: Control time [s].
            k: Sigmas of inflation [-].
            bound: Largest growth [m].
        """
        est = self._est
        PREDICT_INFLATE(self._ws, self._rows, t, self._q, self._coast, k, bound, self._n_points)
        _set(est.obstacles, "timestamp", t)
        est.t = t
        return est

    # -- the sensor rate ------------------------------------------------------------------------------
    def update(self, obs: Obstacles, received: float | None = None) -> bool:
        """Take one frame (docs/algorithm.md §9.2). Returns whether it was used.

        The measurement time is ``obs.timestamp`` (when the frame was taken), or ``received`` for a frame without
        one; a stamp later than ``received`` counts from ``received``. A frame without either, or whose stamp is not
        later than the previous frame's, is ignored and counted in ``stamps_ignored``.

        A frame that measures exactly the current tracks in their order (the same ids, or none on tracks that are the
        row index), every row good, in float64 / int64 C-contiguous arrays, is taken in one kernel call (~7 us for 20
        spheres; counted in ``fast_frames``); any other frame takes the general path (~100 us), with the same numbers.

        Raises:
            Exception: arrays that cannot be read as float rows of the documented shapes (the controller checks
                frames with :meth:`pliant.control.safety.SafetyLayer.check_obstacles` first and counts a failure).
        """
        stamp = obs.timestamp if obs.timestamp is not None else received
        if stamp is not None and received is not None and stamp > received:
            stamp = received
        if stamp is None or not math.isfinite(stamp) or stamp <= self._last_stamp:
            self.stamps_ignored += 1
            return False
        stamp = float(stamp)
        if self.fast_path and self._update_same_tracks(obs, stamp):
            return True
        frames = read_frame(obs)  # everything that can raise happens before the state changes
        self._last_stamp = stamp
        prm = self.params
        n, k, _m = self._nkm
        offsets = ((0,), (n, n + k), (n + 2 * k,))  # first point of each kind's point blocks
        size_off = (0, n, n + k)
        width = (1, 1, 3)
        meas = np.full((self._state.shape[0], 3), np.nan)
        sizes = self._est.sizes
        new_rows: list[tuple[IntArray, list[FloatArray], FloatArray, FloatArray | None]] = []
        keep: list[BoolArray] = []
        changed = False
        bad = 0
        raw_ids = (obs.sphere_ids, obs.capsule_ids, obs.box_ids)
        for j, (ids, points, size, rot, valid) in enumerate(frames):
            known = self._ids[j]
            nk, rows_in = known.shape[0], ids.shape[0]
            if nk == 0 and rows_in == 0:  # a kind this scene does not have
                new_rows.append((ids, points, size, rot))
                keep.append(np.ones(0, dtype=bool))
                continue
            n_bad = rows_in - int(np.count_nonzero(valid))
            bad += n_bad
            w = width[j]
            if (
                n_bad == 0
                and rows_in == nk
                and ((self._identity[j] and raw_ids[j] is None) or np.array_equal(ids, known))
            ):
                # the common case: the same tracks in the same order, every row good (slices, no index arrays)
                for block, pts in zip(offsets[j], points, strict=True):
                    meas[block : block + nk] = pts
                sizes[size_off[j] : size_off[j] + w * nk] = size.reshape(-1)
                if rot is not None:
                    self._rot[:] = rot
                self._seen[j][:] = stamp
                new_rows.append((ids[:0], [pts[:0] for pts in points], size[:0], None if rot is None else rot[:0]))
                keep.append(np.ones(nk, dtype=bool))
                continue
            slots = track_slots(known, ids, self._identity[j] and raw_ids[j] is None)
            good = valid & (slots >= 0)
            gs, rows = slots[good], np.flatnonzero(good)
            for block, pts in zip(offsets[j], points, strict=True):
                meas[block + gs] = pts[rows]
            for c in range(w):
                sizes[size_off[j] + w * gs + c] = size[rows, c]
            if rot is not None and gs.shape[0]:
                self._rot[gs] = rot[rows]
            self._seen[j][gs] = stamp
            fresh = valid & (slots < 0)
            new_rows.append(
                (ids[fresh], [pts[fresh] for pts in points], size[fresh], None if rot is None else rot[fresh])
            )
            alive = stamp - self._seen[j] <= prm.lost_timeout
            keep.append(alive)
            changed = changed or bool(fresh.any()) or not bool(alive.all())
        r2, v02 = self._r2, self._v02
        self.bad_rows += bad
        self.frame_bad_rows = bad
        update_points(self._state, meas, stamp, prm.process_noise, r2, v02, prm.gate, prm.reinit_frames, self._counts)
        changed = self._take_planes(obs) or changed
        if changed:
            self._rebuild(keep, new_rows, stamp, r2, v02)
        self._est.measured = stamp
        return True

    def _update_same_tracks(self, obs: Obstacles, stamp: float) -> bool:
        """The common frame, whole in one kernel call: the same ids in the same order as the tracks (or none, on
        tracks that are rows 0, 1, ...), float64 C-contiguous arrays, every row good. False: nothing changed, take
        the general path (new or lost tracks, bad rows, reordering, other array types)."""
        s_ids, c_ids, b_ids = obs.sphere_ids, obs.capsule_ids, obs.box_ids
        by_row = (s_ids is None) | (c_ids is None) << 1 | (b_ids is None) << 2
        if by_row & ~self._by_row_ok:  # no ids on tracks that are not the row index
            return False
        n, k, m = self._nkm
        try:
            took = update_same_tracks(
                self._ws, stamp, self._prm, self._counts, self._known, n, k, m,
                obs.sphere_centers, obs.sphere_radii, obs.capsule_A, obs.capsule_B, obs.capsule_radii,
                obs.box_centers, obs.box_half_extents, obs.box_rotations,
                _NO_IDS if s_ids is None else s_ids, _NO_IDS if c_ids is None else c_ids,
                _NO_IDS if b_ids is None else b_ids, by_row, self._rot,
            )  # fmt: skip
        except TypeError:  # not float64 / int64 C-contiguous arrays of the kernel's ranks: the general path reads them
            return False
        if not took:
            return False
        self._last_stamp = stamp
        self.frame_bad_rows = 0
        self.fast_frames += 1
        if self._take_planes(obs):
            keep = [np.ones(ids.shape[0], dtype=bool) for ids in self._ids]
            z3, z1 = np.zeros((0, 3)), np.zeros((0, 1))
            none: list[tuple[IntArray, list[FloatArray], FloatArray, FloatArray | None]] = [
                (_NO_IDS, [z3], z1, None),
                (_NO_IDS, [z3, z3], z1, None),
                (_NO_IDS, [z3], z3, _NO_ROT),
            ]
            self._rebuild(keep, none, stamp, self._r2, self._v02)
        self._est.measured = stamp
        return True

    def _take_planes(self, obs: Obstacles) -> bool:
        """Keep the frame's planes; True when they differ from the ones in force."""
        src = self._plane_src
        if obs.plane_points is src[0] and obs.plane_normals is src[1] and obs.plane_influence is src[2]:
            return False  # the same arrays as the last frame's (the scene's workbench)
        pp = np.asarray(obs.plane_points, dtype=np.float64).reshape(-1, 3)
        pn = np.asarray(obs.plane_normals, dtype=np.float64).reshape(-1, 3)
        self._plane_src = (obs.plane_points, obs.plane_normals, obs.plane_influence)
        raw = obs.plane_influence
        pi = np.full(pp.shape[0], np.nan) if raw is None else np.asarray(raw, dtype=np.float64).reshape(-1)
        old = self._planes
        if all(
            a.shape == b.shape and np.array_equal(a, b, equal_nan=True) for a, b in zip(old, (pp, pn, pi), strict=True)
        ):
            return False
        self._planes = (pp.copy(), pn.copy(), pi.copy())
        return True

    def _rebuild(
        self,
        keep: list[BoolArray],
        new_rows: list[tuple[IntArray, list[FloatArray], FloatArray, FloatArray | None]],
        stamp: float,
        r2: float,
        v02: float,
    ) -> None:
        """Delete lost tracks, open new ones, reallocate the output."""
        n, k, m = self._nkm
        st, sizes = self._state, self._est.sizes
        blocks = ((st[:n],), (st[n : n + k], st[n + k : n + 2 * k]), (st[n + 2 * k :],))
        size_blocks = (sizes[:n].reshape(n, 1), sizes[n : n + k].reshape(k, 1), sizes[n + k :].reshape(m, 3))
        out_state: list[list[FloatArray]] = []
        out_sizes: list[FloatArray] = []
        rot = self._rot
        for j in range(3):
            alive = keep[j]
            ids_new, pts_new, size_new, rot_new = new_rows[j]
            self.tracks_deleted += int((~alive).sum())
            self.tracks_opened += int(ids_new.shape[0])
            parts = []
            for block, pts in zip(blocks[j], pts_new, strict=True):
                fresh = np.zeros((pts.shape[0], STATE_COLS))
                for i in range(pts.shape[0]):
                    init_point(fresh, i, pts[i, 0], pts[i, 1], pts[i, 2], stamp, r2, v02)
                parts.append(np.concatenate([block[alive], fresh]))
            out_state.append(parts)
            out_sizes.append(np.concatenate([size_blocks[j][alive], size_new]).reshape(-1))
            self._ids[j] = np.concatenate([self._ids[j][alive], ids_new])
            self._identity[j] = bool(np.array_equal(self._ids[j], np.arange(self._ids[j].shape[0])))
            self._seen[j] = np.concatenate([self._seen[j][alive], np.full(ids_new.shape[0], stamp)])
            if j == 2:
                assert rot_new is not None
                rot = np.concatenate([rot[alive], rot_new])
        state = np.concatenate([out_state[0][0], out_state[1][0], out_state[1][1], out_state[2][0]])
        self._build(state, np.concatenate(out_sizes), rot)
