"""A saved run as a rerun recording (``.rrd``): the robot's capsules and link frames, the obstacles, the paths, and
the clearance and τ/τ0 as time series (open it with ``rerun out.rrd``).

Entity paths (timeline ``time``, seconds of simulated time):

* ``world/robot/capsules``: the capsule cover (Capsules3D), ``world/robot/frames/<link>``: each link frame's
  world pose (Transform3D + axes), both at the export rate;
* ``world/obstacles/spheres`` (Ellipsoids3D), ``.../capsules`` (Capsules3D), ``.../boxes`` (Boxes3D): the true
  obstacles at the export rate, perceived in green, undetected in magenta;
* ``world/paths/flange``, ``world/paths/reference``, ``world/paths/demo``: static line strips;
* ``series/<name>`` (Scalars) for every :func:`pliant.export.series.log_series` signal, at every logged tick.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from pliant._types import FloatArray
from pliant.export._deps import require
from pliant.export.frames import RobotFrames, robot_frames
from pliant.export.scene import ObstacleFrames, obstacle_frames
from pliant.export.series import log_series
from pliant.export.style import (
    DEMO_RGBA,
    PATH_RGBA,
    REFERENCE_RGBA,
    ROBOT_RGBA,
    obstacle_rgba,
    z_to,
)
from pliant.geometry.quaternion import rotmat_to_quat
from pliant.robot.model import RobotModel
from pliant.sim.log import RunLog

TIMELINE = "time"
#: Axis length of the drawn link frames [m]
FRAME_AXIS_LENGTH = 0.08


def _xyzw(q_wxyz: FloatArray) -> FloatArray:
    return np.asarray(q_wxyz)[..., [1, 2, 3, 0]]


def _finite_rows(*arrays: FloatArray) -> np.ndarray:
    """(F, K) mask: obstacle k is finite in every array (each (F, K, ...)) at frame f."""
    ok = np.ones(arrays[0].shape[:2], dtype=bool)
    for a in arrays:
        ok &= np.isfinite(a.reshape(*a.shape[:2], -1)).all(axis=2)
    return ok


def export_rerun(
    log: RunLog, path: str | Path, *, rate: float | None = 50.0, robot: RobotModel | None = None
) -> dict[str, int]:
    """Write ``log`` as a rerun recording.

    Args:
        log: A saved run (:meth:`pliant.sim.log.RunLog.load`).
        path: The ``.rrd`` file to write (its folder is created).
        rate: Rate of the 3D data [Hz] (``None``: every tick); the time series keep every tick.
        robot: The robot model (default: the shipped iiwa14).

    Returns:
        Entity path -> number of time-stamped rows written.

    Raises:
        MissingDependencyError: rerun-sdk is not installed.
        ConfigError: the log has no joint positions, or ``rate`` is not positive.
    """
    rr: Any = require("rerun", "rerun-sdk")
    frames = robot_frames(log, rate, robot)
    obstacles = obstacle_frames(log, frames.index)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream("pliant", recording_id=str(log.meta.get("scenario") or "run"), send_properties=False)
    rec.save(path)
    counts: dict[str, int] = {}
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    _log_robot(rr, rec, frames, counts)
    _log_obstacles(rr, rec, frames, obstacles, counts)
    _log_paths(rr, rec, log)
    t_all = np.asarray(log["t"], dtype=float)
    for s in log_series(log):
        ok = np.isfinite(s.values)
        if not ok.any():
            continue
        entity = f"series/{s.name}"
        rec.log(entity, rr.SeriesLines(names=[f"{s.name} [{s.unit}]"]), static=True)
        rec.send_columns(
            entity,
            indexes=[rr.TimeColumn(TIMELINE, duration=t_all[ok])],
            columns=rr.Scalars.columns(scalars=s.values[ok]),
        )
        counts[entity] = int(ok.sum())
    rec.flush()
    rec.disconnect()
    return counts


def _log_robot(rr: Any, rec: Any, frames: RobotFrames, counts: dict[str, int]) -> None:
    time = [rr.TimeColumn(TIMELINE, duration=frames.t)]
    for k, name in enumerate(frames.link_names):
        entity = f"world/robot/frames/{name}"
        rec.log(entity, rr.TransformAxes3D(FRAME_AXIS_LENGTH), static=True)
        quat = _xyzw(rotmat_to_quat(frames.rotation[:, k]))
        rec.send_columns(
            entity, indexes=time, columns=rr.Transform3D.columns(translation=frames.position[:, k], quaternion=quat)
        )
        counts[entity] = frames.count
    axis = frames.capsule_B - frames.capsule_A
    lengths = np.linalg.norm(axis, axis=-1)
    quats = _xyzw(z_to(axis))
    c = len(frames.capsule_names)
    entity = "world/robot/capsules"
    rec.log(
        entity,
        rr.Capsules3D.from_fields(
            radii=frames.capsule_radius, colors=[ROBOT_RGBA] * c, labels=list(frames.capsule_names)
        ),
        static=True,
    )
    rec.send_columns(
        entity,
        indexes=time,
        columns=rr.Capsules3D.columns(
            lengths=lengths.reshape(-1), translations=frames.capsule_A.reshape(-1, 3), quaternions=quats.reshape(-1, 4)
        ).partition([c] * frames.count),
    )
    counts[entity] = frames.count


def _log_obstacles(rr: Any, rec: Any, frames: RobotFrames, obs: ObstacleFrames, counts: dict[str, int]) -> None:
    """Every obstacle shape as one column send per entity (a frame holds the rows that are finite then)."""
    time = [rr.TimeColumn(TIMELINE, duration=frames.t)]
    n, k, m = obs.counts
    if n:
        ok = _finite_rows(obs.sphere_centers, obs.sphere_radii)
        radii = obs.sphere_radii[ok]
        cols = rr.Ellipsoids3D.columns(
            centers=obs.sphere_centers[ok],
            half_sizes=np.repeat(radii[:, None], 3, axis=1),
            colors=obstacle_rgba(np.broadcast_to(obs.sphere_detected, ok.shape)[ok]),
            labels=np.broadcast_to(np.array(obs.sphere_names, dtype=object), ok.shape)[ok].tolist(),
            fill_mode=["solid"] * int(ok.sum()),
        )
        rec.send_columns("world/obstacles/spheres", indexes=time, columns=cols.partition(ok.sum(axis=1)))
        counts["world/obstacles/spheres"] = frames.count
    if k:
        ok = _finite_rows(obs.capsule_A, obs.capsule_B, obs.capsule_radii)
        axis = obs.capsule_B[ok] - obs.capsule_A[ok]
        cols = rr.Capsules3D.columns(
            lengths=np.linalg.norm(axis, axis=-1),
            radii=obs.capsule_radii[ok],
            translations=obs.capsule_A[ok],
            quaternions=_xyzw(z_to(axis)),
            colors=obstacle_rgba(np.broadcast_to(obs.capsule_detected, ok.shape)[ok]),
            labels=np.broadcast_to(np.array(obs.capsule_names, dtype=object), ok.shape)[ok].tolist(),
        )
        rec.send_columns("world/obstacles/capsules", indexes=time, columns=cols.partition(ok.sum(axis=1)))
        counts["world/obstacles/capsules"] = frames.count
    if m:
        ok = _finite_rows(obs.box_centers, obs.box_rotations, obs.box_half_extents)
        cols = rr.Boxes3D.columns(
            centers=obs.box_centers[ok],
            half_sizes=obs.box_half_extents[ok],
            quaternions=_xyzw(rotmat_to_quat(obs.box_rotations[ok])),
            colors=obstacle_rgba(np.broadcast_to(obs.box_detected, ok.shape)[ok]),
            labels=np.broadcast_to(np.array(obs.box_names, dtype=object), ok.shape)[ok].tolist(),
            fill_mode=["solid"] * int(ok.sum()),
        )
        rec.send_columns("world/obstacles/boxes", indexes=time, columns=cols.partition(ok.sum(axis=1)))
        counts["world/obstacles/boxes"] = frames.count


def _log_paths(rr: Any, rec: Any, log: RunLog) -> None:
    for name, source, rgba in (("flange", "p", PATH_RGBA), ("reference", "y", REFERENCE_RGBA)):
        x = log.channels.get(source)
        if x is not None and x.ndim == 2 and x.shape[1] == 3:
            pts = x[np.isfinite(x).all(axis=1)]
            if len(pts) > 1:
                rec.log(f"world/paths/{name}", rr.LineStrips3D([pts], colors=[rgba], radii=[0.002]), static=True)
    demo = log.static.get("demo_p")
    if demo is not None and np.ndim(demo) == 2 and np.shape(demo)[1] == 3 and len(demo) > 1:
        rec.log(
            "world/paths/demo", rr.LineStrips3D([np.asarray(demo)], colors=[DEMO_RGBA], radii=[0.0015]), static=True
        )
