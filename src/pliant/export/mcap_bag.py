"""A saved run as a ROS 2 bag in MCAP (``.mcap``), written without a ROS install (the ``mcap`` writer, CDR).

Topics (stamps are the run's simulated time, from 0 s; frame ``world`` = the robot's base):

* ``/joint_states`` (sensor_msgs/JointState): q [rad], dq [rad/s], the commanded torque [Nm];
* ``/tf`` (tf2_msgs/TFMessage): each link in its parent link (iiwa_link_0 -> ... -> iiwa_link_7);
* ``/tf_static`` (tf2_msgs/TFMessage, once): world -> iiwa_link_0 and iiwa_link_7 -> iiwa_link_ee (the flange);
* ``/pliant/obstacles`` (visualization_msgs/MarkerArray): the true obstacles, SPHERE / CUBE markers and each
  capsule as a CYLINDER plus two end SPHEREs, perceived in green, undetected in magenta;
* ``/pliant/robot_capsules`` (visualization_msgs/MarkerArray): the robot's capsule cover, the same way;
* ``/pliant/reference`` (geometry_msgs/PoseStamped): the DMP reference y [m] with Q_d.

All topics but ``/tf_static`` have one message per exported frame (the export rate, default 50 Hz). Every
MarkerArray starts with a DELETEALL marker, so a viewer shows exactly the obstacles of that instant.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pliant._types import FloatArray
from pliant.export import cdr
from pliant.export import ros2_msgs as msgs
from pliant.export._deps import require
from pliant.export.frames import WORLD_FRAME, RobotFrames, robot_frames
from pliant.export.scene import ObstacleFrames, obstacle_frames
from pliant.export.style import ROBOT_RGBA, obstacle_rgba, z_to
from pliant.geometry.quaternion import rotmat_to_quat
from pliant.robot.model import RobotModel
from pliant.sim.log import RunLog

JOINT_STATES = "/joint_states"
TF = "/tf"
TF_STATIC = "/tf_static"
OBSTACLES = "/pliant/obstacles"
ROBOT_CAPSULES = "/pliant/robot_capsules"
REFERENCE = "/pliant/reference"


def _stamp(t: float) -> dict[str, int]:
    ns = round(t * 1e9)
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _header(t: float, frame: str = WORLD_FRAME) -> dict[str, Any]:
    return {"stamp": _stamp(t), "frame_id": frame}


def _quat(q_wxyz: FloatArray) -> dict[str, float]:
    return {"x": float(q_wxyz[1]), "y": float(q_wxyz[2]), "z": float(q_wxyz[3]), "w": float(q_wxyz[0])}


def _vec(v: FloatArray) -> dict[str, float]:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _rgba(c: Sequence[float]) -> dict[str, float]:
    return {"r": float(c[0]), "g": float(c[1]), "b": float(c[2]), "a": float(c[3])}


def _transform(t: float, parent: str, child: str, p: FloatArray, q_wxyz: FloatArray) -> dict[str, Any]:
    return {
        "header": _header(t, parent),
        "child_frame_id": child,
        "transform": {"translation": _vec(p), "rotation": _quat(q_wxyz)},
    }


def _marker(
    t: float,
    ns: str,
    ident: int,
    kind: int,
    p: FloatArray,
    q_wxyz: FloatArray,
    scale: FloatArray,
    rgba: Sequence[float],
) -> dict[str, Any]:
    return {
        "header": _header(t),
        "ns": ns,
        "id": ident,
        "type": kind,
        "action": msgs.MARKER_ADD,
        "pose": {"position": _vec(p), "orientation": _quat(q_wxyz)},
        "scale": _vec(scale),
        "color": _rgba(rgba),
        "frame_locked": False,
    }


def _capsule_markers(
    t: float,
    ns: str,
    A: FloatArray,
    B: FloatArray,
    radii: FloatArray,
    rgba: FloatArray,
    first_id: int = 0,
    quats: FloatArray | None = None,
) -> list[dict[str, Any]]:
    """Capsule i as markers 3i (CYLINDER between the endpoints), 3i+1, 3i+2 (SPHEREs at A and B).

    ``quats`` (C, 4): the rotations of +z onto ``B - A`` when already computed."""
    out = []
    quats = z_to(B - A) if quats is None else quats
    lengths = np.linalg.norm(B - A, axis=-1)
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    for i in range(len(A)):
        d = 2.0 * radii[i]
        base = first_id + 3 * i
        mid = 0.5 * (A[i] + B[i])
        out.append(_marker(t, ns, base, msgs.MARKER_CYLINDER, mid, quats[i], np.array([d, d, lengths[i]]), rgba[i]))
        out.append(_marker(t, ns, base + 1, msgs.MARKER_SPHERE, A[i], identity, np.full(3, d), rgba[i]))
        out.append(_marker(t, ns, base + 2, msgs.MARKER_SPHERE, B[i], identity, np.full(3, d), rgba[i]))
    return out


def _obstacle_markers(t: float, obs: ObstacleFrames, f: int) -> list[dict[str, Any]]:
    """The obstacles of frame ``f``: ns "spheres" (id = sphere index), "capsules" (3 per capsule), "boxes"."""
    out: list[dict[str, Any]] = [{"header": _header(t), "action": msgs.MARKER_DELETEALL}]
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    n, k, m = obs.counts
    if n:
        c, r = obs.sphere_centers[f], obs.sphere_radii[f]
        rgba = obstacle_rgba(obs.sphere_detected)
        for i in np.flatnonzero(np.isfinite(c).all(axis=1) & np.isfinite(r)):
            out.append(_marker(t, "spheres", int(i), msgs.MARKER_SPHERE, c[i], identity, np.full(3, 2 * r[i]), rgba[i]))
    if k:
        A, B, r = obs.capsule_A[f], obs.capsule_B[f], obs.capsule_radii[f]
        ok = np.isfinite(A).all(axis=1) & np.isfinite(B).all(axis=1) & np.isfinite(r)
        rgba = obstacle_rgba(obs.capsule_detected)
        for i in np.flatnonzero(ok):
            out += _capsule_markers(
                t, "capsules", A[i : i + 1], B[i : i + 1], r[i : i + 1], rgba[i : i + 1], 3 * int(i)
            )
    if m:
        c, R, h = obs.box_centers[f], obs.box_rotations[f], obs.box_half_extents[f]
        ok = np.isfinite(c).all(axis=1) & np.isfinite(R).all(axis=(1, 2)) & np.isfinite(h).all(axis=1)
        rgba = obstacle_rgba(obs.box_detected)
        for i in np.flatnonzero(ok):
            q = rotmat_to_quat(R[i])
            out.append(_marker(t, "boxes", int(i), msgs.MARKER_CUBE, c[i], q, 2.0 * h[i], rgba[i]))
    return out


def export_mcap(
    log: RunLog, path: str | Path, *, rate: float | None = 50.0, robot: RobotModel | None = None
) -> dict[str, int]:
    """Write ``log`` as a ROS 2 MCAP bag (topics in the module docstring).

    Args:
        log: A saved run (:meth:`pliant.sim.log.RunLog.load`).
        path: The ``.mcap`` file to write (its folder is created).
        rate: Export rate [Hz] (``None``: every tick).
        robot: The robot model (default: the shipped iiwa14).

    Returns:
        Topic -> number of messages written.

    Raises:
        MissingDependencyError: mcap is not installed.
        ConfigError: the log has no joint positions, or ``rate`` is not positive.
    """
    writer_mod: Any = require("mcap.writer", "mcap")
    frames = robot_frames(log, rate, robot)
    obstacles = obstacle_frames(log, frames.index)
    y, Q_d = log.channels.get("y"), log.channels.get("Q_d")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    counts: dict[str, int] = {}
    with path.open("wb") as stream:
        writer = writer_mod.Writer(stream)
        writer.start(profile="ros2", library="pliant")
        schema_ids = {
            name: writer.register_schema(name=name, encoding="ros2msg", data=msgs.schema_text(name).encode())
            for name in sorted(set(_TYPES.values()))
        }
        channels = {
            topic: writer.register_channel(topic=topic, message_encoding="cdr", schema_id=schema_ids[kind])
            for topic, kind in _TYPES.items()
        }

        def write(topic: str, message: dict[str, Any], t: float) -> None:
            ns = round(t * 1e9)
            data = _ENCODERS[_TYPES[topic]](message)
            writer.add_message(channels[topic], log_time=ns, data=data, publish_time=ns, sequence=counts.get(topic, 0))
            counts[topic] = counts.get(topic, 0) + 1

        t0 = float(frames.t[0])
        write(TF_STATIC, {"transforms": _static_transforms(frames, t0)}, t0)
        n_links = len(frames.link_names)
        local_q = rotmat_to_quat(frames.local_rotation)
        cap_rgba = np.tile(ROBOT_RGBA, (len(frames.capsule_names), 1))
        cap_quats = z_to(frames.capsule_B - frames.capsule_A)
        for f, tick in enumerate(frames.index):
            t = float(frames.t[f])
            write(JOINT_STATES, _joint_state(frames, f, t), t)
            tfs = [
                _transform(
                    t,
                    frames.link_names[k - 1],
                    frames.link_names[k],
                    frames.local_position[f, k - 1],
                    local_q[f, k - 1],
                )
                for k in range(1, n_links - 1)
            ]
            write(TF, {"transforms": tfs}, t)
            write(OBSTACLES, {"markers": _obstacle_markers(t, obstacles, f)}, t)
            caps = _capsule_markers(
                t, "robot", frames.capsule_A[f], frames.capsule_B[f], frames.capsule_radius, cap_rgba, 0, cap_quats[f]
            )
            write(ROBOT_CAPSULES, {"markers": caps}, t)
            if y is not None and Q_d is not None and np.isfinite(y[tick]).all() and np.isfinite(Q_d[tick]).all():
                pose = {"position": _vec(y[tick]), "orientation": _quat(Q_d[tick])}
                write(REFERENCE, {"header": _header(t), "pose": pose}, t)
        writer.finish()
    return counts


_TYPES = {
    JOINT_STATES: msgs.JOINT_STATE,
    TF: msgs.TF_MESSAGE,
    TF_STATIC: msgs.TF_MESSAGE,
    OBSTACLES: msgs.MARKER_ARRAY,
    ROBOT_CAPSULES: msgs.MARKER_ARRAY,
    REFERENCE: msgs.POSE_STAMPED,
}
_ENCODERS = {
    msgs.JOINT_STATE: cdr.joint_state,
    msgs.TF_MESSAGE: cdr.tf_message,
    msgs.MARKER_ARRAY: cdr.marker_array,
    msgs.POSE_STAMPED: cdr.pose_stamped,
}


def _joint_state(frames: RobotFrames, f: int, t: float) -> dict[str, Any]:
    def finite(x: FloatArray) -> list[float]:
        return [float(v) for v in x] if np.isfinite(x).all() else []

    return {
        "header": _header(t, ""),
        "name": list(frames.joint_names),
        "position": finite(frames.q[f]),
        "velocity": finite(frames.dq[f]),
        "effort": finite(frames.tau[f]),
    }


def _static_transforms(frames: RobotFrames, t: float) -> list[dict[str, Any]]:
    """world -> link 0 (the base, at the world origin) and the last link -> the flange."""
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    names = frames.link_names
    flange_q = rotmat_to_quat(frames.local_rotation[0, -1])
    return [
        _transform(t, WORLD_FRAME, names[0], np.zeros(3), identity),
        _transform(t, names[-2], names[-1], frames.local_position[0, -1], flange_q),
    ]
