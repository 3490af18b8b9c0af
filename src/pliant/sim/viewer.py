"""Replay a run log in MuJoCo's interactive viewer (:mod:`mujoco.viewer`), at the logged speed.

The viewer needs a display: on Linux an X11 (``DISPLAY``) or Wayland (``WAYLAND_DISPLAY``) session
(:func:`display_available`); on macOS the passive viewer runs under ``mjpython``. Without one,
:func:`view_log` raises :class:`~pliant.errors.ConfigError` before it imports the viewer, and a
video (``pliant run ... --video``) is the way to look at a run.

The replay sets the robot's joints from ``q`` and moves the mocap body of each logged obstacle to its
``obstacle_centers`` (the body of that name, ``<name>_anchor`` for a compliant body, or the name with
``/`` written ``_``, as the human's spheres are named in the scene); other bodies follow ``tracks``.
"""

from __future__ import annotations

import os
import sys
import time
from typing import Any

import numpy as np

from pliant._types import FloatArray
from pliant.errors import ConfigError, ShapeError
from pliant.sim.log import RunLog


def display_available() -> bool:
    """Whether an interactive window can open: always on macOS and Windows, with X11 or Wayland on Linux."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def require_display() -> None:
    """Raise :class:`ConfigError` naming the missing display (no ``DISPLAY`` or ``WAYLAND_DISPLAY``)."""
    if not display_available():
        raise ConfigError(
            "no display: the interactive viewer needs an X11 or Wayland session (DISPLAY and WAYLAND_DISPLAY "
            "are unset); render a video instead with `pliant run SCENARIO --video`"
        )


def _mocap_id(model: Any, name: str) -> int | None:
    import mujoco

    for candidate in (name, name + "_anchor", name.replace("/", "_"), name.replace("/", "_") + "_anchor"):
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, candidate)
        if b >= 0 and model.body_mocapid[b] >= 0:
            return int(model.body_mocapid[b])
    return None


def log_tracks(model: Any, log: RunLog) -> tuple[dict[int, FloatArray], list[str]]:
    """Mocap id -> logged centres (T, 3) [m] of each obstacle with a mocap body; and the names without one."""
    centres = log.channels.get("obstacle_centers")
    names = list(log.meta.get("obstacle_names") or [])
    if centres is None:
        return {}, []
    if len(names) != centres.shape[1]:
        raise ConfigError(f"obstacle_centers has {centres.shape[1]} obstacles: expected as many names, got {names}")
    tracks: dict[int, FloatArray] = {}
    missing = []
    for i, name in enumerate(names):
        mid = _mocap_id(model, name)
        if mid is None:
            missing.append(name)
        else:
            tracks[mid] = centres[:, i]
    return tracks, missing


def view_log(
    model: Any,
    log: RunLog,
    *,
    joint_names: tuple[str, ...] | None = None,
    tracks: dict[str, FloatArray] | None = None,
    speed: float = 1.0,
    loop: bool = True,
) -> list[str]:
    """Play a run in MuJoCo's passive viewer until its window is closed.

    Args:
        model: The scenario's scene (``mujoco.MjModel``), as simulated.
        log: The run log (``t``, ``q``; optionally ``obstacle_centers`` (T, N, 3) with ``meta["obstacle_names"]``).
        joint_names: The robot's joints in log order (None: the log's ``joint_names``, else the iiwa14's).
        tracks: More mocap bodies to move: body name -> positions (T, 3) [m] per log tick (e.g. a chassis).
        speed: Playback speed relative to simulated time [-].
        loop: Start again at the end (else hold the last frame).

    Returns:
        The logged obstacles and ``tracks`` that have no mocap body in ``model`` (not drawn).

    Raises:
        ConfigError: no display or a non-positive speed.
        ShapeError: ``q`` does not match the joints.
    """
    require_display()
    if not speed > 0:
        raise ConfigError(f"speed: expected a playback speed > 0, got {speed}")
    import mujoco
    import mujoco.viewer

    if joint_names is None:
        from pliant.robot.description import RobotDescription

        logged = log.meta.get("joint_names")
        joint_names = tuple(logged) if logged else RobotDescription.load().joint_names
    q, t = log["q"], log["t"]
    qadr = np.array([model.joint(n).qposadr[0] for n in joint_names])
    if q.ndim != 2 or q.shape[1] != len(qadr) or len(q) == 0:
        raise ShapeError(f"log q: expected shape (T >= 1, {len(qadr)}), got {q.shape}")
    moves, missing = log_tracks(model, log)
    for name, positions in (tracks or {}).items():
        mid = _mocap_id(model, name)
        if mid is None:
            missing.append(name)
        else:
            moves[mid] = np.asarray(positions, dtype=float)
    data = mujoco.MjData(model)

    def show(k: int) -> None:
        data.qpos[:] = model.qpos0
        data.qpos[qadr] = q[k]
        for mid, centres in moves.items():
            if np.isfinite(centres[k]).all():
                data.mocap_pos[mid] = centres[k]
        mujoco.mj_forward(model, data)

    with mujoco.viewer.launch_passive(model, data) as viewer:
        start = time.perf_counter()
        while viewer.is_running():
            elapsed = (time.perf_counter() - start) * speed
            if loop and elapsed > t[-1] - t[0]:
                start, elapsed = time.perf_counter(), 0.0
            with viewer.lock():
                show(_tick_at(t, t[0] + elapsed))
            viewer.sync()
            time.sleep(1.0 / 60.0)
    return missing


def _tick_at(t: FloatArray, time_s: float) -> int:
    """Index of the last tick at or before ``time_s`` (clipped to the log)."""
    k = int(np.searchsorted(t, time_s, side="right")) - 1
    return min(max(k, 0), len(t) - 1)
