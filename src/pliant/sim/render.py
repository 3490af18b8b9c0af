"""Offscreen MuJoCo rendering to MP4 (H.264 through imageio-ffmpeg): :func:`render_video` of qpos rows or of a frame
setter (:mod:`pliant.sim.video` replays a run log through it).

Headless rendering needs an OpenGL platform: this module sets ``MUJOCO_GL=egl`` (``os.environ.setdefault``,
so an explicit ``MUJOCO_GL=osmesa`` wins) *before* it imports mujoco. MuJoCo picks its default GL context
when it is first imported, and other modules may have imported it earlier without the variable, so the
renderer here does not use that default: it creates the EGL (or OSMesa) context of ``MUJOCO_GL`` itself.

Speed (measured here with Mesa's software renderer): shadows are off and multisampling (``offsamples``) is 0 while
rendering (the 4096² shadow map and 4× MSAA cost 10×), so 600 frames at 640×480 take a few seconds.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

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
from pliant.sim.scene import CAPSULE_GROUP

#: ``setter(frame_index, data)`` writes the state of one frame into ``data`` (qpos, mocap_pos, ...).
FrameSetter = Callable[[int, mujoco.MjData], None]
#: ``caption(frame_index)`` is the text drawn in the frame's top-left corner ("" for none).
Caption = Callable[[int], str]


def _gl_context(width: int, height: int) -> Any:
    backend = os.environ.get("MUJOCO_GL", "").lower().strip()
    if backend == "egl":
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        from mujoco.osmesa import GLContext
    else:
        from mujoco.gl_context import GLContext
    return GLContext(width, height)


class OffscreenView:
    """An offscreen framebuffer, scene and camera for one model (what ``mujoco.Renderer`` does, minus its GL pick)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int,
        height: int,
        camera: str | int | mujoco.MjvCamera | None,
        shadows: bool,
        groups: tuple[int, ...] = (),
    ) -> None:
        self.model, self.width, self.height = model, width, height
        self.ctx = _gl_context(width, height)
        self.ctx.make_current()
        q, g = model.vis.quality, model.vis.global_
        saved = (q.offsamples, q.shadowsize, g.offwidth, g.offheight)
        # Read by MjrContext at creation only: change them for this framebuffer, then give the model back.
        q.offsamples, q.shadowsize = 0, 1024
        g.offwidth, g.offheight = max(g.offwidth, width), max(g.offheight, height)
        try:
            scale = mujoco.mjtFontScale.mjFONTSCALE_150 if height >= 400 else mujoco.mjtFontScale.mjFONTSCALE_100
            self.mjr = mujoco.MjrContext(model, scale.value)
        finally:
            q.offsamples, q.shadowsize, g.offwidth, g.offheight = saved
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self.mjr)
        self.scene = mujoco.MjvScene(model, maxgeom=2000)
        self.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(shadows)
        self.option = mujoco.MjvOption()
        for g in groups:
            self.option.geomgroup[g] = 1
        self.camera = camera if isinstance(camera, mujoco.MjvCamera) else _camera(model, camera)
        self.rect = mujoco.MjrRect(0, 0, width, height)
        self.buffer = np.empty((height, width, 3), dtype=np.uint8)

    def render(self, data: mujoco.MjData, caption: str = "") -> NDArray[np.uint8]:
        mujoco.mjv_updateScene(
            self.model, data, self.option, None, self.camera, mujoco.mjtCatBit.mjCAT_ALL.value, self.scene
        )
        mujoco.mjr_render(self.rect, self.scene, self.mjr)
        if caption:
            mujoco.mjr_overlay(
                mujoco.mjtFont.mjFONT_NORMAL.value,
                mujoco.mjtGridPos.mjGRID_TOPLEFT.value,
                self.rect,
                caption,
                "",
                self.mjr,
            )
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
    camera: str | int | mujoco.MjvCamera | None = "overview",
    shadows: bool = False,
    progress: bool = True,
    caption: Caption | None = None,
    show_capsules: bool = False,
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
        camera: A camera name or id of the model, an ``MjvCamera``, or None for MuJoCo's default free camera.
        shadows: Draw shadows (10x slower on the CPU renderer).
        progress: Show a tqdm bar over frames.
        caption: Text per frame drawn in the top-left corner (MuJoCo's overlay).
        show_capsules: Also draw the robot's capsule cover (translucent; hidden by default).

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
    view = OffscreenView(model, width, height, camera, shadows, (CAPSULE_GROUP,) if show_capsules else ())
    writer = imageio_ffmpeg.write_frames(
        str(out), (width, height), fps=fps, codec="libx264", macro_block_size=1, ffmpeg_log_level="error"
    )
    writer.send(None)  # start ffmpeg
    try:
        for i in tqdm(range(count), desc="rendering", unit="frame", disable=not progress, leave=False):
            setter(i, data)
            mujoco.mj_forward(model, data)
            writer.send(np.ascontiguousarray(view.render(data, caption(i) if caption is not None else "")))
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
