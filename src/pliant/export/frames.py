"""What a 3D export draws of the robot, computed once from a saved run: link frames and the capsule cover.

Both exporters (:mod:`pliant.export.rerun_log`, :mod:`pliant.export.mcap_bag`) draw the same frames: the log's
ticks sampled at an export rate, the forward kinematics of the logged ``q`` through the joint placements of the
robot model (``T_0_i = T_0_{i-1} P_i Rz(q_i)``, docs/algorithm.md §2), and the capsule endpoints fixed in those
link frames (paper Sec. III-C).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pliant._types import FloatArray
from pliant.errors import ConfigError
from pliant.robot.model import RobotModel
from pliant.sim.log import RunLog

#: The fixed frame the exported poses are expressed in (the robot's base = link 0 sits at its origin).
WORLD_FRAME = "world"


@dataclass(frozen=True)
class RobotFrames:
    """The robot at the exported ticks.

    Attributes:
        index: Log tick of each exported frame, shape (F,).
        t: Time of each frame [s], shape (F,).
        joint_names: The actuated joints (n).
        link_names: Link 0 (the base), links 1..n, then the flange frame (L = n + 2).
        q: Joint positions [rad], shape (F, n).
        dq: Joint velocities [rad/s], shape (F, n).
        tau: Commanded joint torques [Nm], shape (F, n).
        position: World position of each frame's origin [m], shape (F, L, 3).
        rotation: World-from-frame rotation of each frame, shape (F, L, 3, 3).
        local_position: Position of frame ``l`` in its parent ``l - 1`` [m], shape (F, L - 1, 3) (rows 1..L-1).
        local_rotation: Rotation of frame ``l`` in its parent ``l - 1``, shape (F, L - 1, 3, 3).
        capsule_names: Names of the capsules of the cover (C).
        capsule_A: First capsule endpoints, world frame [m], shape (F, C, 3).
        capsule_B: Second capsule endpoints, world frame [m], shape (F, C, 3).
        capsule_radius: Capsule radii [m], shape (C,).
    """

    index: np.ndarray
    t: FloatArray
    joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    q: FloatArray
    dq: FloatArray
    tau: FloatArray
    position: FloatArray
    rotation: FloatArray
    local_position: FloatArray
    local_rotation: FloatArray
    capsule_names: tuple[str, ...]
    capsule_A: FloatArray
    capsule_B: FloatArray
    capsule_radius: FloatArray

    @property
    def count(self) -> int:
        """Number of exported frames F."""
        return len(self.index)


def sample_ticks(t: FloatArray, rate: float | None) -> np.ndarray:
    """Indices of the ticks to export: the first tick of every ``1/rate`` interval, and always the last one.

    Args:
        t: Tick times [s], shape (T,), non-decreasing.
        rate: Export rate [Hz]; ``None`` exports every tick.

    Raises:
        ConfigError: ``rate`` is not a finite positive number.
    """
    t = np.asarray(t, dtype=float)
    if rate is None:
        return np.arange(len(t))
    if not np.isfinite(rate) or rate <= 0.0:
        raise ConfigError(f"rate: expected a finite export rate > 0 Hz, got {rate}")
    if len(t) == 0:
        return np.zeros(0, dtype=np.int64)
    bins = np.floor((t - t[0]) * rate + 1e-9).astype(np.int64)
    first = np.flatnonzero(np.concatenate(([True], bins[1:] != bins[:-1])))
    if first[-1] != len(t) - 1:
        first = np.append(first, len(t) - 1)
    return first


def _rot_z(angle: FloatArray) -> FloatArray:
    c, s = np.cos(angle), np.sin(angle)
    r = np.zeros((*np.shape(angle), 3, 3))
    r[..., 0, 0], r[..., 0, 1], r[..., 1, 0], r[..., 1, 1], r[..., 2, 2] = c, -s, s, c, 1.0
    return r


def robot_frames(log: RunLog, rate: float | None = 50.0, robot: RobotModel | None = None) -> RobotFrames:
    """Forward kinematics of the logged joint positions at ``rate``.

    Ticks whose ``q`` is not finite are left out.

    Args:
        log: A saved run (channels ``t`` and ``q``; ``dq`` and ``tau_cmd`` when logged).
        rate: Export rate [Hz] (``None``: every tick).
        robot: The robot model whose joint placements and capsule cover to use (default: the shipped iiwa14).

    Raises:
        ConfigError: the log has no ``t`` / ``q`` channel of the robot's size, or no tick with a finite ``q``.
    """
    robot = robot or RobotModel()
    n = robot.dof
    q_all = log.channels.get("q")
    t_all = log.channels.get("t")
    if q_all is None or t_all is None or q_all.ndim != 2 or q_all.shape[1] != n:
        raise ConfigError(
            f"the log needs channels 't' and 'q' (T, {n}) to export the robot; it has {sorted(log.channels)}"
        )
    idx = sample_ticks(t_all, rate)
    idx = idx[np.isfinite(q_all[idx]).all(axis=1) & np.isfinite(t_all[idx])]
    if len(idx) == 0:
        raise ConfigError("the log has no tick with finite joint positions q to export")
    q = np.asarray(q_all[idx], dtype=float)
    f = len(idx)
    place_R = np.array([robot.pin_model.jointPlacements[i].rotation for i in range(1, n + 1)])
    place_p = np.array([robot.pin_model.jointPlacements[i].translation for i in range(1, n + 1)])
    n_frames = n + 2
    loc_R = np.empty((f, n_frames - 1, 3, 3))
    loc_p = np.empty((f, n_frames - 1, 3))
    loc_R[:, :n] = place_R[None] @ _rot_z(q)  # P_i Rz(q_i)
    loc_p[:, :n] = place_p[None]
    loc_R[:, n] = robot.description.flange_rotation
    loc_p[:, n] = robot.description.flange_offset
    pos = np.zeros((f, n_frames, 3))
    rot = np.zeros((f, n_frames, 3, 3))
    rot[:, 0] = np.eye(3)
    for k in range(1, n_frames):  # chain over the 9 frames; batched over ticks
        pos[:, k] = pos[:, k - 1] + np.einsum("fij,fj->fi", rot[:, k - 1], loc_p[:, k - 1])
        rot[:, k] = rot[:, k - 1] @ loc_R[:, k - 1]
    caps = robot.description.capsules
    link = np.array([c.link_index for c in caps])
    a = np.array([c.a for c in caps])
    b = np.array([c.b for c in caps])
    cap_A = pos[:, link] + np.einsum("fcij,cj->fci", rot[:, link], a)
    cap_B = pos[:, link] + np.einsum("fcij,cj->fci", rot[:, link], b)

    def joint_channel(name: str) -> FloatArray:
        x = log.channels.get(name)
        return np.asarray(x[idx], dtype=float) if x is not None and x.shape[1:] == (n,) else np.full((f, n), np.nan)

    return RobotFrames(
        index=idx,
        t=np.asarray(t_all[idx], dtype=float),
        joint_names=tuple(robot.description.joint_names),
        link_names=(*robot.description.link_names, robot.description.flange_frame),
        q=q,
        dq=joint_channel("dq"),
        tau=joint_channel("tau_cmd"),
        position=pos,
        rotation=rot,
        local_position=loc_p,
        local_rotation=loc_R,
        capsule_names=tuple(c.name for c in caps),
        capsule_A=cap_A,
        capsule_B=cap_B,
        capsule_radius=np.array(robot.capsule_radius),
    )
