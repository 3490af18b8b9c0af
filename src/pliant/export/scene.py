"""The true obstacles of a saved run at the exported ticks, by shape, with their names and detection flags.

The ground truth logs one column per obstacle: ``obstacle_centers`` (T, N, 3) (a sphere's centre, a capsule's
mid point, a box's centre) and ``obstacle_radii`` (T, N) [m] (NaN for a box), with the meta lists
``obstacle_names``, ``obstacle_detected`` and ``obstacle_shapes`` ("sphere" | "capsule" | "box"; a log without
it holds spheres only). Motions translate and never rotate, so a capsule's half axis and a box's orientation and
size are the constants of its entry in the log's config (``obstacles``, by name):

* capsule: ``A, B = mid -/+ h`` with ``h = length/2 * axis/|axis|``, or ``(e1 - e0)/2`` for ``endpoints`` e0, e1;
* box: half extents ``size/2``, rotation from ``quat`` [w, x, y, z] or ``rpy`` (``Rz(yaw) Ry(pitch) Rx(roll)``).

A column the config does not describe is left out (and named in :attr:`ObstacleFrames.skipped`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pliant._types import FloatArray
from pliant.geometry.quaternion import quat_normalize, quat_to_rotmat, rpy_rotation
from pliant.sim.log import RunLog


@dataclass(frozen=True)
class ObstacleFrames:
    """The true obstacles at F exported ticks. Rows that are not finite at a tick are not drawn then.

    Attributes:
        sphere_names, sphere_detected: Per sphere (N): name, and whether perception reports it.
        sphere_centers: Centres [m], shape (F, N, 3).
        sphere_radii: Radii [m], shape (F, N).
        capsule_names, capsule_detected: Per capsule obstacle (K).
        capsule_A, capsule_B: Segment endpoints [m], shape (F, K, 3).
        capsule_radii: Radii [m], shape (F, K).
        box_names, box_detected: Per box (M).
        box_centers: Centres [m], shape (F, M, 3).
        box_rotations: World-from-box rotations, shape (F, M, 3, 3).
        box_half_extents: Half side lengths [m], shape (F, M, 3).
        skipped: Names of logged capsule / box columns whose geometry the config does not give.
    """

    sphere_names: tuple[str, ...]
    sphere_detected: np.ndarray
    sphere_centers: FloatArray
    sphere_radii: FloatArray
    capsule_names: tuple[str, ...]
    capsule_detected: np.ndarray
    capsule_A: FloatArray
    capsule_B: FloatArray
    capsule_radii: FloatArray
    box_names: tuple[str, ...]
    box_detected: np.ndarray
    box_centers: FloatArray
    box_rotations: FloatArray
    box_half_extents: FloatArray
    skipped: tuple[str, ...] = ()

    @property
    def counts(self) -> tuple[int, int, int]:
        """Numbers of spheres, capsules and boxes (N, K, M)."""
        return len(self.sphere_names), len(self.capsule_names), len(self.box_names)


def _half_axis(cfg: dict[str, Any]) -> FloatArray | None:
    """A capsule's mid-point-to-B vector h [m] from its config entry, or None."""
    if cfg.get("endpoints") is not None:
        e0, e1 = (np.asarray(e, dtype=float) for e in cfg["endpoints"])
        return 0.5 * (e1 - e0)
    if cfg.get("axis") is not None and cfg.get("length") is not None:
        u = np.asarray(cfg["axis"], dtype=float)
        return 0.5 * float(cfg["length"]) * u / np.linalg.norm(u)
    return None


def _box_pose(cfg: dict[str, Any]) -> tuple[FloatArray, FloatArray] | None:
    """A box's (rotation, half extents [m]) from its config entry, or None."""
    if cfg.get("size") is None:
        return None
    if cfg.get("quat") is not None:
        rot = quat_to_rotmat(quat_normalize(np.asarray(cfg["quat"], dtype=float)))
    else:
        rot = rpy_rotation(np.asarray(cfg.get("rpy") or [0.0, 0.0, 0.0], dtype=float))
    return rot, 0.5 * np.asarray(cfg["size"], dtype=float)


def obstacle_frames(log: RunLog, idx: np.ndarray) -> ObstacleFrames:
    """The true obstacles of ``log`` at ticks ``idx``."""
    f = len(idx)
    centers_all, radii_all = log.channels.get("obstacle_centers"), log.channels.get("obstacle_radii")
    if centers_all is None or radii_all is None or centers_all.ndim != 3 or radii_all.shape != centers_all.shape[:2]:
        centers, radii = np.zeros((f, 0, 3)), np.zeros((f, 0))
    else:
        centers, radii = np.asarray(centers_all[idx], dtype=float), np.asarray(radii_all[idx], dtype=float)
    n = centers.shape[1]
    names = [str(x) for x in (log.meta.get("obstacle_names") or [])]
    names = [names[i] if i < len(names) else f"obstacle{i}" for i in range(n)]
    seen = list(log.meta.get("obstacle_detected") or [])
    detected = np.array([bool(seen[i]) if i < len(seen) else True for i in range(n)], dtype=bool)
    shapes = list(log.meta.get("obstacle_shapes") or [])
    shapes = [str(shapes[i]) if i < len(shapes) else "sphere" for i in range(n)]
    config = {str(o.get("name")): o for o in (log.config.get("obstacles") or []) if isinstance(o, dict)}

    sph = [i for i in range(n) if shapes[i] == "sphere"]
    caps: list[tuple[int, FloatArray]] = []
    boxes: list[tuple[int, FloatArray, FloatArray]] = []
    skipped: list[str] = []
    for i in range(n):
        cfg = config.get(names[i], {})
        if shapes[i] == "capsule":
            h = _half_axis(cfg)
            if h is None:
                skipped.append(names[i])
            else:
                caps.append((i, h))
        elif shapes[i] == "box":
            pose = _box_pose(cfg)
            if pose is None:
                skipped.append(names[i])
            else:
                boxes.append((i, *pose))
    ci = [i for i, _ in caps]
    bi = [i for i, _, _ in boxes]
    half = np.array([h for _, h in caps]).reshape(len(caps), 3)
    mid = centers[:, ci]
    return ObstacleFrames(
        sphere_names=tuple(names[i] for i in sph),
        sphere_detected=detected[sph],
        sphere_centers=centers[:, sph],
        sphere_radii=radii[:, sph],
        capsule_names=tuple(names[i] for i in ci),
        capsule_detected=detected[ci],
        capsule_A=mid - half[None],
        capsule_B=mid + half[None],
        capsule_radii=radii[:, ci],
        box_names=tuple(names[i] for i in bi),
        box_detected=detected[bi],
        box_centers=centers[:, bi],
        box_rotations=np.broadcast_to(np.array([r for _, r, _ in boxes]).reshape(len(bi), 3, 3), (f, len(bi), 3, 3)),
        box_half_extents=np.broadcast_to(np.array([e for _, _, e in boxes]).reshape(len(bi), 3), (f, len(bi), 3)),
        skipped=tuple(skipped),
    )
