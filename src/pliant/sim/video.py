"""Replay of a run log as a video: the poses of every frame from the log, the camera fitted to the run, a caption
(:func:`replay_log`), rendered offscreen by :func:`pliant.sim.render.render_video` (re-exported here).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported (pliant.sim.render says why)

from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from pliant._types import FloatArray
from pliant.errors import ConfigError, ShapeError
from pliant.sim.camera import AZIMUTH, ELEVATION, fit_camera
from pliant.sim.log import RunLog
from pliant.sim.render import Caption, FrameSetter, OffscreenView, render_video
from pliant.sim.scene import CAPSULE_GROUP

__all__ = ["AUTO_CAMERA", "FRAME_RANGE", "POSE_CHANNELS", "Caption", "FrameSetter", "render_video"]

#: The ``camera`` value of a free camera fitted to the run (:func:`pliant.sim.camera.fit_camera`).
AUTO_CAMERA = "auto"
#: Channels of a log that replay poses every mocap body (:meth:`GroundTruth.pose_channels`).
POSE_CHANNELS = ("sim_qpos", "mocap_pos", "mocap_quat")


def frame_ticks(t: FloatArray, fps: float) -> NDArray[np.int64]:
    """Index of the last log tick at or before each frame time ``t0 + i/fps`` (zero-order hold).

    The frame count is ``round(duration · fps)`` with ``duration = T · dt`` (T ticks of period dt).
    """
    t = np.asarray(t, dtype=float)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0 / fps
    n = max(1, round(len(t) * dt * fps))
    times = t[0] + np.arange(n) / fps
    return np.clip(np.searchsorted(t, times + 1e-9 * dt, side="right") - 1, 0, len(t) - 1)


#: A fitted camera frames the geoms within this distance of the robot base [m] (parked obstacles lie farther).
FRAME_RANGE = 1.8
#: Geoms with a bounding radius above this [m] (bench, belt, floor) are not framed: they would only zoom out.
FRAME_MAX_RBOUND = 0.5
#: Frames sampled to fit the camera to a run.
FIT_SAMPLES = 40


def replay_log(
    model: mujoco.MjModel,
    log: RunLog,
    out_path: str | Path,
    *,
    joint_names: tuple[str, ...] | None = None,
    obstacle_names: list[str] | None = None,
    fps: float = 30.0,
    width: int = 640,
    height: int = 480,
    camera: str | int | mujoco.MjvCamera | None = AUTO_CAMERA,
    overlay: bool = True,
    show_capsules: bool = False,
    progress: bool = True,
) -> Path:
    """Render a run from its log, with the time, the minimum true clearance and τ/τ0 drawn in each frame.

    The scene is posed per frame by :func:`pose_setter`: every mocap body where the log's ``mocap_pos`` /
    ``mocap_quat`` put it, and the joints (robot and springs of physical bodies) from ``sim_qpos``; a log
    without these channels places its ``obstacle_centers`` by name. The model is restored afterwards.

    Args:
        model: The scenario's scene, as simulated.
        log: The run log (``t``, ``q``, and the pose channels or ``obstacle_centers``).
        out_path: The ``.mp4`` file.
        joint_names: The robot's joints in log order (None: the log's ``joint_names``, else the iiwa14's).
        obstacle_names: Names of the logged obstacles (default ``meta["obstacle_names"]``).
        fps, width, height, progress, show_capsules: As for :func:`render_video`.
        camera: A model camera (name or id), an ``MjvCamera``, None for MuJoCo's default free camera, or
            ``"auto"``: a free camera fitted to the robot and the obstacles near it over the run (:func:`run_camera`).
        overlay: Draw the caption of :func:`run_caption`.

    Raises:
        ConfigError: a logged obstacle or mocap body is not in the model, or the log's mocap bodies differ.
        ShapeError: the log's channels do not match the model.
    """
    ticks = frame_ticks(log["t"], fps)
    setter, restore = pose_setter(model, log, joint_names, obstacle_names)
    try:
        cam = run_camera(model, log, setter, ticks) if camera == AUTO_CAMERA else camera
        caption = run_caption(log) if overlay else None
        return render_video(
            model,
            lambda i, data: setter(int(ticks[i]), data),
            out_path,
            n_frames=len(ticks),
            fps=fps,
            width=width,
            height=height,
            camera=cam,
            progress=progress,
            caption=(lambda i: caption(int(ticks[i]))) if caption is not None else None,
            show_capsules=show_capsules,
        )
    finally:
        restore()


#: ``setter(tick, data)`` poses the scene as it was at log tick ``tick``.
TickSetter = Callable[[int, mujoco.MjData], None]


def pose_setter(
    model: mujoco.MjModel,
    log: RunLog,
    joint_names: tuple[str, ...] | None = None,
    obstacle_names: list[str] | None = None,
) -> tuple[TickSetter, Callable[[], None]]:
    """A setter that poses ``model`` / its data as at a log tick, and a function that restores the model.

    Poses come from the channels :data:`POSE_CHANNELS` when the log has them (every mocap body, so any
    obstacle shape is drawn without code for it), else from ``obstacle_centers`` by obstacle name (logs
    written before those channels). A sphere geom of a named obstacle also takes its logged radius.

    Raises:
        ConfigError: a name (``meta["mocap_bodies"]``, an obstacle) has no mocap body in the model.
        ShapeError: a channel's shape does not match the model.
    """
    if joint_names is None:
        from pliant.robot.description import RobotDescription

        logged = log.meta.get("joint_names")
        joint_names = tuple(logged) if logged else RobotDescription.load().joint_names
    q = log["q"]
    qadr = np.array([model.joint(n).qposadr[0] for n in joint_names])
    if q.ndim != 2 or q.shape[1] != len(qadr):
        raise ShapeError(f"log q: expected {len(qadr)} joints ({joint_names}), got shape {q.shape}")
    ch = log.channels
    qpos0, size0 = model.qpos0.copy(), model.geom_size.copy()
    full_qpos = ch.get("sim_qpos")
    if full_qpos is not None and full_qpos.shape[1:] != (model.nq,):
        raise ShapeError(f"log sim_qpos: expected shape (T, {model.nq}) for this scene, got {full_qpos.shape}")
    mocap = _mocap_channels(model, log)
    radii = _radius_moves(model, log, obstacle_names)
    centres = None if mocap is not None else _centre_moves(model, log, obstacle_names)

    def setter(k: int, data: mujoco.MjData) -> None:
        if full_qpos is not None and np.isfinite(full_qpos[k]).all():
            data.qpos[:] = full_qpos[k]
        else:
            data.qpos[:] = qpos0
            data.qpos[qadr] = q[k]
        if mocap is not None:
            pos, quat = mocap
            ok = np.isfinite(pos[k]).all(axis=1)
            data.mocap_pos[ok] = pos[k][ok]
            if quat is not None:
                okq = np.isfinite(quat[k]).all(axis=1)
                data.mocap_quat[okq] = quat[k][okq]
        for mocap_id, c in centres or []:
            if np.isfinite(c[k]).all():
                data.mocap_pos[mocap_id] = c[k]
        for geoms, r in radii:
            if np.isfinite(r[k]):
                model.geom_size[geoms, 0] = r[k]

    def restore() -> None:
        model.geom_size[:] = size0

    return setter, restore


def mocap_names(model: mujoco.MjModel) -> list[str]:
    """The model's mocap bodies in mocap-index order (the rows of ``mocap_pos``)."""
    bodies = sorted((int(model.body_mocapid[b]), b) for b in range(model.nbody) if model.body_mocapid[b] >= 0)
    return [model.body(b).name for _, b in bodies]


def _mocap_channels(model: mujoco.MjModel, log: RunLog) -> tuple[FloatArray, FloatArray | None] | None:
    pos = log.channels.get("mocap_pos")
    if pos is None:
        return None
    if pos.shape[1:] != (model.nmocap, 3):
        raise ShapeError(f"log mocap_pos: expected shape (T, {model.nmocap}, 3) for this scene, got {pos.shape}")
    logged = log.meta.get("mocap_bodies")
    if logged is not None and list(logged) != mocap_names(model):
        raise ConfigError(
            f"log mocap_bodies: expected the scene's mocap bodies {mocap_names(model)}, got {list(logged)}"
        )
    quat = log.channels.get("mocap_quat")
    if quat is not None and quat.shape[1:] != (model.nmocap, 4):
        raise ShapeError(f"log mocap_quat: expected shape (T, {model.nmocap}, 4), got {quat.shape}")
    return pos, quat


def _obstacle_names(log: RunLog, names: list[str] | None, count: int) -> list[str]:
    out = list(names if names is not None else log.meta.get("obstacle_names") or [])
    if len(out) != count:
        raise ConfigError(f"the log has {count} obstacles: expected as many names, got {out}")
    return out


def _obstacle_body(model: mujoco.MjModel, name: str) -> int:
    """The mocap body of obstacle ``name`` ("/" becomes "_", as in the scene; a physical body's ``_anchor``)."""
    base = name.replace("/", "_")
    for candidate in (base, base + "_anchor"):
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, candidate)
        if b >= 0 and model.body_mocapid[b] >= 0:
            return int(b)
    raise ConfigError(
        f"obstacle {name!r}: expected a mocap body {base!r} or {base + '_anchor'!r} in the scene, "
        f"got only {mocap_names(model)}"
    )


def _centre_moves(model: mujoco.MjModel, log: RunLog, names: list[str] | None) -> list[tuple[int, FloatArray]]:
    centres = log.channels.get("obstacle_centers")
    if centres is None:
        return []
    names = _obstacle_names(log, names, centres.shape[1])
    return [(int(model.body_mocapid[_obstacle_body(model, n)]), centres[:, i]) for i, n in enumerate(names)]


def _radius_moves(
    model: mujoco.MjModel, log: RunLog, names: list[str] | None
) -> list[tuple[NDArray[np.int64], FloatArray]]:
    """Per logged sphere radius: the sphere geoms of its body (or of the physical body on its anchor), radii (T,)."""
    radii = log.channels.get("obstacle_radii")
    if radii is None or radii.ndim != 2:
        return []
    names = _obstacle_names(log, names, radii.shape[1])
    sphere = model.geom_type == mujoco.mjtGeom.mjGEOM_SPHERE
    out = []
    for i, name in enumerate(names):
        body = _obstacle_body(model, name)
        owners = [body] + [b for b in range(model.nbody) if model.body_parentid[b] == body]
        geoms = np.flatnonzero(sphere & np.isin(model.geom_bodyid, owners)).astype(np.int64)
        if len(geoms):
            out.append((geoms, radii[:, i]))
    return out


def framed_geoms(model: mujoco.MjModel, data: mujoco.MjData) -> NDArray[np.int64]:
    """Geoms a fitted camera frames in the current pose: drawn (group < 3), not planes, bounding radius at most
    :data:`FRAME_MAX_RBOUND`, centre within :data:`FRAME_RANGE` of the world origin (the robot base)."""
    drawn = (model.geom_group < CAPSULE_GROUP) & (model.geom_type != mujoco.mjtGeom.mjGEOM_PLANE)
    small = model.geom_rbound <= FRAME_MAX_RBOUND
    near = np.linalg.norm(data.geom_xpos, axis=1) <= FRAME_RANGE
    return np.flatnonzero(drawn & small & near & (model.geom_rgba[:, 3] > 0)).astype(np.int64)


def run_camera(
    model: mujoco.MjModel,
    log: RunLog,
    setter: TickSetter,
    ticks: NDArray[np.int64],
    *,
    azimuth: float | None = None,
    elevation: float = ELEVATION,
) -> mujoco.MjvCamera:
    """A free camera that frames, over the whole run, the robot and every geom near it (:func:`framed_geoms`).

    One camera for the whole video (no jitter): fitted to the geoms' bounding balls at up to
    :data:`FIT_SAMPLES` frames spread over ``ticks``. Without ``azimuth`` [deg] it looks across the line from
    the robot base to the centroid of the mocap bodies near it (90 deg to its left), so that neither hides
    the other; with no such body, from :data:`~pliant.sim.camera.AZIMUTH`.
    """
    data = mujoco.MjData(model)
    pts, rad, others = [], [], []
    for k in np.unique(ticks[np.linspace(0, len(ticks) - 1, min(FIT_SAMPLES, len(ticks))).astype(int)]):
        setter(int(k), data)
        mujoco.mj_kinematics(model, data)
        g = framed_geoms(model, data)
        pts.append(data.geom_xpos[g].copy())
        rad.append(np.minimum(model.geom_rbound[g], FRAME_MAX_RBOUND))
        moving = data.mocap_pos[np.linalg.norm(data.mocap_pos, axis=1) <= FRAME_RANGE]
        others.append(moving)
    if azimuth is None:
        azimuth = _side_azimuth(np.concatenate(others))
    return fit_camera(model, np.concatenate(pts), np.concatenate(rad), azimuth=azimuth, elevation=elevation)


def run_caption(log: RunLog) -> Caption:
    """``tick -> text``: time [s], the minimum true clearance over the capsules [m] and τ/τ0 (paper eq. 4)."""
    t = log["t"]
    clear = log.channels.get("true_clearance")
    scale, index = log.channels.get("time_scale"), log.channels.get("dmp_index")
    timing = log.meta.get("dmp_timing")
    tau0 = np.atleast_1d(np.asarray(timing["tau0"] if isinstance(timing, dict) else log.meta.get("tau0", np.nan)))
    tau0 = tau0.astype(float)

    def caption(k: int) -> str:
        lines = [f"t = {t[k]:6.2f} s"]
        if clear is not None:
            row = clear[k].reshape(-1)
            finite = row[np.isfinite(row)]
            lines.append(f"clearance = {finite.min():.3f} m" if finite.size else "clearance = -")
        if scale is not None and np.isfinite(scale[k]):
            i = int(index[k]) if index is not None and np.isfinite(index[k]) else 0
            t0 = tau0[min(max(i, 0), len(tau0) - 1)]
            lines.append(f"tau/tau0 = {scale[k] / t0:.2f}" if np.isfinite(t0) and t0 > 0 else "tau/tau0 = -")
        return "\n".join(lines)

    return caption


def render_log_frames(
    model: mujoco.MjModel,
    log: RunLog,
    ticks: NDArray[np.int64] | list[int],
    *,
    width: int = 640,
    height: int = 480,
    camera: str | int | mujoco.MjvCamera | None = AUTO_CAMERA,
    overlay: bool = True,
    show_capsules: bool = False,
    joint_names: tuple[str, ...] | None = None,
) -> tuple[NDArray[np.uint8], mujoco.MjvCamera]:
    """Render the log ticks ``ticks`` into images (F, height, width, 3) as :func:`replay_log` draws them.

    Returns the images and the camera used (an ``"auto"`` camera is fitted to ``ticks``), e.g. to project
    points into the images with :func:`pliant.sim.camera.project`.
    """
    ticks = np.asarray(ticks, dtype=np.int64)
    setter, restore = pose_setter(model, log, joint_names)
    view = None
    try:
        cam = run_camera(model, log, setter, ticks) if camera == AUTO_CAMERA else camera
        view = OffscreenView(model, width, height, cam, False, (CAPSULE_GROUP,) if show_capsules else ())
        caption = run_caption(log) if overlay else None
        data = mujoco.MjData(model)
        frames = []
        for k in ticks:
            setter(int(k), data)
            mujoco.mj_forward(model, data)
            frames.append(view.render(data, caption(int(k)) if caption is not None else "").copy())
        return np.stack(frames), view.camera
    finally:
        if view is not None:
            view.close()
        restore()


def _side_azimuth(points: FloatArray) -> float:
    """Azimuth [deg] of a view across the base-to-centroid line of ``points`` (N, 3) [m] (90 deg to its left)."""
    if len(points) == 0:
        return AZIMUTH
    c = points[:, :2].mean(axis=0)
    if np.linalg.norm(c) < 0.05:
        return AZIMUTH
    return float(np.rad2deg(np.arctan2(c[1], c[0]))) + 90.0
