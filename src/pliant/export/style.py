"""Colours (RGBA in [0, 1]) and shape helpers shared by the exporters: the robot, perceived and undetected obstacles
in clearly different colours."""

from __future__ import annotations

import numpy as np

from pliant._types import FloatArray

#: The robot's capsule cover (steel blue)
ROBOT_RGBA = (0.30, 0.47, 0.75, 0.85)
#: Obstacles the perception reports (green)
DETECTED_RGBA = (0.15, 0.70, 0.30, 0.55)
#: Obstacles the perception misses, e.g. an undetected hand (magenta)
UNDETECTED_RGBA = (0.85, 0.10, 0.60, 0.55)
#: Executed flange path, reference path, demonstration
PATH_RGBA = (0.10, 0.10, 0.10, 1.0)
REFERENCE_RGBA = (0.95, 0.55, 0.05, 1.0)
DEMO_RGBA = (0.55, 0.55, 0.55, 1.0)


def obstacle_rgba(detected: np.ndarray) -> FloatArray:
    """One colour per obstacle (K, 4): :data:`DETECTED_RGBA` or :data:`UNDETECTED_RGBA`."""
    return np.where(np.asarray(detected, dtype=bool)[:, None], DETECTED_RGBA, UNDETECTED_RGBA)


def z_to(direction: FloatArray) -> FloatArray:
    """Unit quaternions [w, x, y, z] (..., 4) of the shortest rotations taking +z onto ``direction`` (..., 3).

    A zero direction gives the identity; the exact opposite of +z a half turn about x.
    """
    d = np.asarray(direction, dtype=float)
    norm = np.linalg.norm(d, axis=-1, keepdims=True)
    u = np.divide(d, norm, out=np.zeros_like(d), where=norm > 0.0)
    u[..., 2] = np.where(norm[..., 0] > 0.0, u[..., 2], 1.0)
    # q = (1 + z.u, z x u) normalised; z x u = (-u_y, u_x, 0)
    q = np.stack((1.0 + u[..., 2], -u[..., 1], u[..., 0], np.zeros_like(u[..., 0])), axis=-1)
    qn = np.linalg.norm(q, axis=-1, keepdims=True)
    flip = qn[..., 0] < 1e-9
    q = np.divide(q, qn, out=np.zeros_like(q), where=qn > 1e-9)
    q[flip] = (0.0, 1.0, 0.0, 0.0)
    return q
