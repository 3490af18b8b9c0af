"""The camera of a video: a free camera fitted to what moves in a run, and the pinhole model it renders with.

:func:`fit_camera` aims MuJoCo's free camera at the centre of the bounding sphere of a point set (the robot's
links and the obstacles near it over a whole run) from a chosen azimuth and elevation, at the distance where
that sphere fills the vertical field of view. :func:`camera_pose` gives the pose and vertical field of view
of a free or fixed camera as MuJoCo renders it, and :func:`project` maps world points to pixel coordinates
with it, so a test can check that an obstacle lies inside the image and what colour its pixel has.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant.errors import ConfigError

#: Default view of a fitted camera [deg]: from the robot's front right (-y, +x side), looking down.
AZIMUTH, ELEVATION = 120.0, -22.0
#: Extra room around the bounding sphere [-] (1 = the sphere touches the image's top and bottom).
MARGIN = 1.05


@dataclass(frozen=True, slots=True)
class CameraPose:
    """A pinhole camera in the world frame.

    Attributes:
        pos: Optical centre [m], shape (3,).
        forward: Unit viewing direction, shape (3,).
        up: Unit image-up direction, shape (3,).
        fovy: Vertical field of view [deg].
    """

    pos: FloatArray
    forward: FloatArray
    up: FloatArray
    fovy: float

    @property
    def right(self) -> FloatArray:
        """Unit image-right direction, ``forward × up``."""
        return np.cross(self.forward, self.up)


def bounding_sphere(points: ArrayLike, radii: ArrayLike | None = None) -> tuple[FloatArray, float]:
    """A sphere (centre [m], radius [m]) that holds every ball (points (N, 3), radii (N,) [m], 0 when None).

    The centre is the middle of the axis-aligned bounding box of the balls: not the smallest sphere, but
    within a factor sqrt(3) of it and stable from frame to frame.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    r = np.zeros(len(p)) if radii is None else np.broadcast_to(np.asarray(radii, dtype=float), (len(p),))
    keep = np.isfinite(p).all(axis=1) & np.isfinite(r)
    if not keep.any():
        raise ConfigError("camera: expected at least one finite point to frame, got none")
    p, r = p[keep], r[keep]
    centre = ((p - r[:, None]).min(axis=0) + (p + r[:, None]).max(axis=0)) / 2.0
    return centre, float((np.linalg.norm(p - centre, axis=1) + r).max())


def fit_camera(
    model: mujoco.MjModel,
    points: ArrayLike,
    radii: ArrayLike | None = None,
    *,
    azimuth: float = AZIMUTH,
    elevation: float = ELEVATION,
    margin: float = MARGIN,
) -> mujoco.MjvCamera:
    """A free camera looking at the bounding sphere of ``points`` / ``radii`` [m] from ``azimuth`` / ``elevation``
    [deg], at the distance where the sphere fills the model's vertical field of view (``vis.global_.fovy``)."""
    centre, radius = bounding_sphere(points, radii)
    half = np.deg2rad(float(model.vis.global_.fovy)) / 2.0
    cam = mujoco.MjvCamera()
    mujoco.mjv_defaultFreeCamera(model, cam)
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = centre
    cam.distance = max(margin * radius / np.sin(half), 0.2)
    cam.azimuth, cam.elevation = float(azimuth), float(elevation)
    return cam


def camera_pose(model: mujoco.MjModel, data: mujoco.MjData, cam: mujoco.MjvCamera) -> CameraPose:
    """The pose MuJoCo renders ``cam`` with (free: from lookat, distance, azimuth, elevation; fixed: the model's
    camera in ``data``, after ``mj_forward``)."""
    if cam.type == mujoco.mjtCamera.mjCAMERA_FIXED:
        i = int(cam.fixedcamid)
        R = data.cam_xmat[i].reshape(3, 3)
        return CameraPose(data.cam_xpos[i].copy(), -R[:, 2].copy(), R[:, 1].copy(), float(model.cam_fovy[i]))
    if cam.type != mujoco.mjtCamera.mjCAMERA_FREE:
        raise ConfigError(f"camera: expected a free or fixed camera, got type {cam.type}")
    az, el = np.deg2rad(cam.azimuth), np.deg2rad(cam.elevation)
    forward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    up = np.array([-np.sin(el) * np.cos(az), -np.sin(el) * np.sin(az), np.cos(el)])
    pos = np.asarray(cam.lookat, dtype=float) - cam.distance * forward
    return CameraPose(pos, forward, up, float(model.vis.global_.fovy))


def project(pose: CameraPose, points: ArrayLike, width: int, height: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Pixel coordinates of world points (N, 3) [m]: column u and row v [px] (row 0 at the image top), depth [m].

    The vertical field of view spans the image height; the horizontal one follows from the aspect ratio
    (as in MuJoCo's renderer). A point behind the camera has depth <= 0 and NaN pixel coordinates.
    """
    rel = np.asarray(points, dtype=float).reshape(-1, 3) - pose.pos
    depth = rel @ pose.forward
    tan = np.tan(np.deg2rad(pose.fovy) / 2.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (rel @ pose.right) / (depth * tan)  # -aspect..aspect across the image
        y = (rel @ pose.up) / (depth * tan)  # -1..1 bottom to top
    u = (x * height / width + 1.0) / 2.0 * width
    v = (1.0 - y) / 2.0 * height
    behind = depth <= 0.0
    u[behind], v[behind] = np.nan, np.nan
    return u, v, depth
