"""Offscreen MuJoCo rendering to MP4 (H.264 through imageio-ffmpeg), and replay of a run log.

Headless rendering needs an OpenGL platform: this module sets ``MUJOCO_GL=egl`` (``os.environ.setdefault``,
so an explicit ``MUJOCO_GL=osmesa`` wins) *before* it imports mujoco. MuJoCo picks its default GL context
when it is first imported, and other modules may have imported it earlier without the variable, so the
renderer here does not use that default: it creates the EGL (or OSMesa) context of ``MUJOCO_GL`` itself.

Speed (spec performance_baseline.md §8): shadows are off and multisampling (``offsamples``) is 0 while
rendering (the 4096² shadow map and 4× MSAA cost 10×), so 600 frames at 640×480 take a few seconds.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import imageio_ffmpeg
import mujoco
import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from pliant._types import FloatArray
from pliant.errors import ConfigError, ShapeError
from pliant.sim.log import RunLog

#: ``setter(frame_index, data)`` writes the state of one frame into ``data`` (qpos, mocap_pos, ...).
FrameSetter = Callable[[int, mujoco.MjData], None]


def _gl_context(width: int, height: int) -> Any:
    backend = os.environ.get("MUJOCO_GL", "").lower().strip()
    if backend == "egl":
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        from mujoco.osmesa import GLContext
    else:
        from mujoco.gl_context import GLContext
    return GLContext(width, height)


class _Offscreen:
    """An offscreen framebuffer, scene and camera for one model (what ``mujoco.Renderer`` does, minus its GL pick)."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int, camera: str | int | None, shadows: bool) -> None:
        self.model, self.width, self.height = model, width, height
        self.ctx = _gl_context(width, height)
        self.ctx.make_current()
        q, g = model.vis.quality, model.vis.global_
        saved = (q.offsamples, q.shadowsize, g.offwidth, g.offheight)
        # Read by MjrContext at creation only: change them for this framebuffer, then give the model back.
        q.offsamples, q.shadowsize = 0, 1024
        g.offwidth, g.offheight = max(g.offwidth, width), max(g.offheight, height)
        try:
            self.mjr = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        finally:
            q.offsamples, q.shadowsize, g.offwidth, g.offheight = saved
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self.mjr)
        self.scene = mujoco.MjvScene(model, maxgeom=2000)
        self.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(shadows)
        self.option = mujoco.MjvOption()
        self.camera = _camera(model, camera)
        self.rect = mujoco.MjrRect(0, 0, width, height)
        self.buffer = np.empty((height, width, 3), dtype=np.uint8)

    def render(self, data: mujoco.MjData) -> NDArray[np.uint8]:
        mujoco.mjv_updateScene(
            self.model, data, self.option, None, self.camera, mujoco.mjtCatBit.mjCAT_ALL.value, self.scene
        )
        mujoco.mjr_render(self.rect, self.scene, self.mjr)
        mujoco.mjr_readPixels(self.buffer, None, self.rect, self.mjr)
        return np.flipud(self.buffer)  # OpenGL rows run bottom-up

    def close(self) -> None:
        self.mjr.free()
        self.ctx.free()


def _camera(model: mujoco.MjModel, camera: str | int | None) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    if camera is None:
        mujoco.mjv_defaultFreeCamera(model, cam)
        return cam
    cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) if isinstance(camera, str) else int(camera)
    if not 0 <= cid < model.ncam:
        names = [model.camera(i).name for i in range(model.ncam)]
        raise ConfigError(f"camera: expected one of {names} (or None for a free camera), got {camera!r}")
    cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
    cam.fixedcamid = cid
    return cam


def render_video(
    model: mujoco.MjModel,
    frames: FloatArray | FrameSetter,
    out_path: str | Path,
    *,
    mocap_pos: FloatArray | None = None,
    n_frames: int | None = None,
    fps: float = 30.0,
    width: int = 640,
    height: int = 480,
    camera: str | int | None = "overview",
    shadows: bool = False,
    progress: bool = True,
) -> Path:
    """Render one image per frame and encode them as an H.264 MP4 at ``fps``.

    Args:
        model: The scene (e.g. from :class:`~pliant.sim.scene.SceneBuilder`); left unchanged.
        frames: Either ``qpos`` per frame, shape (F, nq), or a :data:`FrameSetter` called per frame.
        out_path: The ``.mp4`` file to write (parent folders are created).
        mocap_pos: Mocap body positions per frame [m], shape (F, nmocap, 3) (array ``frames`` only).
        n_frames: Number of frames F (required with a setter).
        fps: Frame rate [1/s].
        width: Image width [px] (even: H.264 with yuv420p).
        height: Image height [px] (even).
        camera: A camera name or id of the model, or None for MuJoCo's default free camera.
        shadows: Draw shadows (10x slower on the CPU renderer).
        progress: Show a tqdm bar over frames.

    Returns:
        The written path.

    Raises:
        ConfigError: odd or too small image size, non-positive fps, missing ``n_frames``, unknown camera.
        ShapeError: ``frames`` or ``mocap_pos`` do not match the model.
    """
    if width < 16 or height < 16 or width % 2 or height % 2:
        raise ConfigError(f"video size: expected even width and height >= 16 px, got {width}x{height}")
    if not fps > 0:
        raise ConfigError(f"fps: expected a frame rate > 0, got {fps}")
    setter, count = _as_setter(model, frames, mocap_pos, n_frames)
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    data = mujoco.MjData(model)
    view = _Offscreen(model, width, height, camera, shadows)
    writer = imageio_ffmpeg.write_frames(
        str(out), (width, height), fps=fps, codec="libx264", macro_block_size=1, ffmpeg_log_level="error"
    )
    writer.send(None)  # start ffmpeg
    try:
        for i in tqdm(range(count), desc="rendering", unit="frame", disable=not progress, leave=False):
            setter(i, data)
            mujoco.mj_forward(model, data)
            writer.send(np.ascontiguousarray(view.render(data)))
    finally:
        writer.close()
        view.close()
    return out


def _as_setter(
    model: mujoco.MjModel, frames: FloatArray | FrameSetter, mocap_pos: FloatArray | None, n_frames: int | None
) -> tuple[FrameSetter, int]:
    if callable(frames):
        if n_frames is None or n_frames < 1:
            raise ConfigError(f"n_frames: expected a frame count >= 1 with a frame setter, got {n_frames}")
        return frames, int(n_frames)
    qpos = np.asarray(frames, dtype=float)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq or len(qpos) == 0:
        raise ShapeError(f"frames: expected qpos of shape (F, {model.nq}) with F >= 1, got {qpos.shape}")
    mocap = None
    if mocap_pos is not None:
        mocap = np.asarray(mocap_pos, dtype=float)
        if mocap.shape != (len(qpos), model.nmocap, 3):
            raise ShapeError(f"mocap_pos: expected shape {(len(qpos), model.nmocap, 3)}, got {mocap.shape}")

    def setter(i: int, data: mujoco.MjData) -> None:
        data.qpos[:] = qpos[i]
        if mocap is not None:
            data.mocap_pos[:] = mocap[i]

    return setter, len(qpos)


def frame_ticks(t: FloatArray, fps: float) -> NDArray[np.int64]:
    """Index of the last log tick at or before each frame time ``t0 + i/fps`` (zero-order hold).

    The frame count is ``round(duration · fps)`` with ``duration = T · dt`` (T ticks of period dt).
    """
    t = np.asarray(t, dtype=float)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0 / fps
    n = max(1, round(len(t) * dt * fps))
    times = t[0] + np.arange(n) / fps
    return np.clip(np.searchsorted(t, times + 1e-9 * dt, side="right") - 1, 0, len(t) - 1)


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
    camera: str | int | None = "overview",
    progress: bool = True,
) -> Path:
    """Render a run from its log: robot ``q`` and obstacle ``obstacle_centers`` / ``obstacle_radii`` per frame.

    Obstacle ``i`` (``obstacle_names`` or ``meta["obstacle_names"]``) moves the mocap body of that name,
    or ``<name>_anchor`` for a compliant body (its springs are drawn at rest, so the sphere sits at the
    logged centre). A sphere geom on a mocap body gets the logged radius of its frame. Names without a
    mocap body (planes, ...) are skipped with a warning. The model is restored afterwards.

    Args:
        model: The scenario's scene, as simulated.
        log: The run log (``t``, ``q``; optionally ``obstacle_centers`` (T, N, 3), ``obstacle_radii`` (T, N)).
        out_path: The ``.mp4`` file.
        joint_names: The robot's joints in log order (the shipped iiwa14's when None).
        obstacle_names: Names of the N logged obstacles (default ``meta["obstacle_names"]``).
        fps, width, height, camera, progress: As for :func:`render_video`.
    """
    if joint_names is None:
        from pliant.robot.description import RobotDescription

        joint_names = RobotDescription.load().joint_names
    q = log["q"]
    qadr = np.array([model.joint(n).qposadr[0] for n in joint_names])
    if q.shape[1] != len(qadr):
        raise ShapeError(f"log q: expected {len(qadr)} joints ({joint_names}), got shape {q.shape}")
    ticks = frame_ticks(log["t"], fps)
    moves = _obstacle_moves(model, log, obstacle_names)
    size0 = model.geom_size.copy()
    qpos0 = model.qpos0.copy()

    def setter(i: int, data: mujoco.MjData) -> None:
        k = ticks[i]
        data.qpos[:] = qpos0
        data.qpos[qadr] = q[k]
        for mocap_id, geoms, centres, radii in moves:
            if np.isfinite(centres[k]).all():
                data.mocap_pos[mocap_id] = centres[k]
            if radii is not None and np.isfinite(radii[k]):
                model.geom_size[geoms, 0] = radii[k]

    try:
        return render_video(
            model,
            setter,
            out_path,
            n_frames=len(ticks),
            fps=fps,
            width=width,
            height=height,
            camera=camera,
            progress=progress,
        )
    finally:
        model.geom_size[:] = size0


def _obstacle_moves(
    model: mujoco.MjModel, log: RunLog, names: list[str] | None
) -> list[tuple[int, NDArray[np.int64], FloatArray, FloatArray | None]]:
    """Per logged obstacle with a mocap body: (mocap id, its sphere geoms, centres (T, 3), radii (T,) or None)."""
    centres = log.channels.get("obstacle_centers")
    if centres is None:
        return []
    radii = log.channels.get("obstacle_radii")
    names = list(names if names is not None else log.meta.get("obstacle_names") or [])
    if len(names) != centres.shape[1]:
        raise ConfigError(f"obstacle_centers has {centres.shape[1]} obstacles: expected as many names, got {names}")
    moves, missing = [], []
    for i, name in enumerate(names):
        body = _mocap_body(model, name)
        if body is None:
            missing.append(name)
            continue
        # Geoms of the mocap body, or of the physical body it carries on springs.
        owners = {body} | {b for b in range(model.nbody) if model.body_parentid[b] == body}
        sphere = model.geom_type == mujoco.mjtGeom.mjGEOM_SPHERE
        geoms = np.flatnonzero(sphere & np.isin(model.geom_bodyid, list(owners))).astype(np.int64)
        r = radii[:, i] if radii is not None and len(geoms) else None
        moves.append((int(model.body_mocapid[body]), geoms, centres[:, i], r))
    if missing:
        warnings.warn(f"replay_log: no mocap body for obstacles {missing}; they are not drawn", stacklevel=3)
    return moves


def _mocap_body(model: mujoco.MjModel, name: str) -> int | None:
    for candidate in (name, name + "_anchor"):
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, candidate)
        if b >= 0 and model.body_mocapid[b] >= 0:
            return int(b)
    return None
