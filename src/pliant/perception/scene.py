"""A scene of scripted obstacles: named tracks, an optional human worker and the workbench plane.

:meth:`ObstacleScene.truth` gives every body (detected or not) for the simulator's mocap bodies and for
the true clearance; :meth:`ObstacleScene.perceived` gives what the controller sees through a
:class:`~pliant.perception.sensor.Perception`. Slot order is fixed: sphere rows are the sphere tracks in the
order given, then the human's spheres; capsule rows are the capsule tracks in order, box rows the box tracks in
order. In ``perceived`` the undetected rows are left out, and the remaining rows keep their relative order.

Besides the rows of each shape, the scene numbers its obstacles in one *column* order: the tracks in the order
given (every shape), then the human's spheres (:attr:`ObstacleScene.obstacle_names`, :attr:`ObstacleScene.columns`).
It is the order of the true-clearance recorder's ``obstacle_clearance`` columns.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.body.iso15066 import BodyRegion, effective_mass, stiffness
from pliant.errors import ConfigError
from pliant.geometry.obstacles import WORKBENCH_INFLUENCE, Obstacles
from pliant.perception.human import HumanWorker
from pliant.perception.motion import Motion
from pliant.perception.sensor import Perception, PerceptionModel


@dataclass(frozen=True)
class ObstacleTrack:
    """One scripted obstacle: a sphere, a capsule or an oriented box translating rigidly with its motion.

    The motion moves a point; the shape's centre is that point plus ``offset``. Motions translate, never rotate:
    a capsule's axis and a box's orientation are the same at every instant.

    Attributes:
        name: Unique name of the track.
        motion: Trajectory of the motion point.
        radius: Radius [m] (≥ 0) of a sphere or a capsule (unused for a box: 0).
        detected: Whether the perception sees it (False: it exists physically, the controller never sees it).
        region: ISO/TS 15066 body region if the body stands for a human part, else None.
        segment: For a capsule, the vector from endpoint A to endpoint B [m], (3,); None otherwise.
        half_extents: For a box, half side lengths along its axes [m], (3,), all > 0; None otherwise.
        rotation: For a box, world-from-box rotation matrix (3, 3) (None: the identity).
        offset: Shape centre (capsule mid point, box centre) minus motion point [m], (3,) (None: zero).
    """

    name: str
    motion: Motion
    radius: float
    detected: bool = True
    region: BodyRegion | None = None
    segment: FloatArray | None = None
    half_extents: FloatArray | None = None
    rotation: FloatArray | None = None
    offset: FloatArray | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"name: expected a non-empty string, got {self.name!r}")
        if not isinstance(self.motion, Motion):
            raise ConfigError(f"motion: expected a Motion, got {type(self.motion).__name__}")
        r = float(self.radius)
        if not (math.isfinite(r) and r >= 0.0):
            raise ConfigError(f"radius of {self.name!r}: expected a finite radius >= 0 m, got {self.radius!r}")
        set_(self, "radius", r)
        if not isinstance(self.detected, bool | np.bool_):
            raise ConfigError(f"detected: expected a bool, got {self.detected!r}")
        if self.region is not None:
            set_(self, "region", BodyRegion.parse(self.region))
        if self.segment is not None:
            set_(self, "segment", as_array(self.segment, (3,), "segment"))
        if self.half_extents is not None:
            if self.segment is not None:
                raise ConfigError(f"track {self.name!r}: expected a segment (capsule) or half_extents (box), not both")
            half = as_array(self.half_extents, (3,), "half_extents")
            if not np.all(half > 0.0):
                raise ConfigError(f"half_extents of {self.name!r}: expected 3 values > 0 m, got {half}")
            set_(self, "half_extents", half)
            rot = np.eye(3) if self.rotation is None else as_array(self.rotation, (3, 3), "rotation")
            if np.abs(rot.T @ rot - np.eye(3)).max() > 1e-9 or np.linalg.det(rot) < 0.0:
                raise ConfigError(f"rotation of {self.name!r}: expected a proper rotation matrix (R^T R = I, det +1)")
            set_(self, "rotation", rot)
        elif self.rotation is not None:
            raise ConfigError(f"rotation of {self.name!r}: only a box (half_extents) has an orientation")
        set_(self, "offset", np.zeros(3) if self.offset is None else as_array(self.offset, (3,), "offset"))

    @property
    def shape(self) -> str:
        """``"sphere"``, ``"capsule"`` or ``"box"``."""
        if self.segment is not None:
            return "capsule"
        return "box" if self.half_extents is not None else "sphere"

    @property
    def is_capsule(self) -> bool:
        return self.segment is not None

    @property
    def is_box(self) -> bool:
        return self.half_extents is not None


class ObstacleScene:
    """Tracks + an optional :class:`HumanWorker` + the workbench plane, evaluated as :class:`Obstacles`.

    Args:
        tracks: The scripted obstacles (unique names).
        human: A human worker, or None.
        human_detected: Whether the perception sees the human (all spheres) or not at all.
        human_undetected: Names of human spheres the perception misses even when it sees the human
            (e.g. ``("hand_r",)``: the paper's deactivated wrist sphere, Fig. 9).
        human_floor: Height of the floor the worker stands on [m] (the robot's workbench is z = 0; a worker
            beside the bench stands lower, e.g. -0.75).
        workbench_height: Height of the workbench plane z = h [m], or None for no plane.
        workbench_influence: Influence distance of the plane [m] (docs/algorithm.md §6.2).
        perception: Sensor model used by :meth:`perceived`.
    """

    def __init__(
        self,
        tracks: Sequence[ObstacleTrack] = (),
        human: HumanWorker | None = None,
        *,
        human_detected: bool = True,
        human_undetected: Sequence[str] = (),
        human_floor: float = 0.0,
        workbench_height: float | None = 0.0,
        workbench_influence: float = WORKBENCH_INFLUENCE,
        perception: PerceptionModel | None = None,
    ) -> None:
        tracks = tuple(tracks)
        for tr in tracks:
            if not isinstance(tr, ObstacleTrack):
                raise ConfigError(f"tracks: expected ObstacleTrack items, got {type(tr).__name__}")
        names = [tr.name for tr in tracks]
        if human is not None:
            names += [f"human/{n}" for n in human.names]
        if len(set(names)) != len(names):
            raise ConfigError(f"tracks: expected unique names, got {names}")
        self.tracks = tracks
        self.human = human
        self._spheres = tuple(tr for tr in tracks if tr.shape == "sphere")
        self._capsules = tuple(tr for tr in tracks if tr.is_capsule)
        self._boxes = tuple(tr for tr in tracks if tr.is_box)
        n_tr = len(self._spheres)
        n_h = human.n_spheres if human is not None else 0
        self.sphere_names: tuple[str, ...] = tuple(tr.name for tr in self._spheres) + tuple(
            f"human/{n}" for n in (human.names if human is not None else ())
        )
        self.capsule_names: tuple[str, ...] = tuple(tr.name for tr in self._capsules)
        self.box_names: tuple[str, ...] = tuple(tr.name for tr in self._boxes)
        self.sphere_regions: tuple[BodyRegion | None, ...] = tuple(tr.region for tr in self._spheres) + (
            human.regions if human is not None else ()
        )
        human_seen = [human_detected] * n_h
        for name in human_undetected:
            if human is None or name not in human.names:
                known = human.names if human is not None else ()
                raise ConfigError(f"human_undetected: expected names of human spheres {known}, got {name!r}")
            human_seen[human.names.index(name)] = False
        self.detected_spheres = np.array([tr.detected for tr in self._spheres] + human_seen, dtype=bool)
        self.detected_capsules = np.array([tr.detected for tr in self._capsules], dtype=bool)
        self.detected_boxes = np.array([tr.detected for tr in self._boxes], dtype=bool)
        rows = {"sphere": 0, "capsule": 0, "box": 0}
        columns: list[tuple[str, int]] = []
        for tr in tracks:
            columns.append((tr.shape, rows[tr.shape]))
            rows[tr.shape] += 1
        columns += [("sphere", n_tr + i) for i in range(n_h)]
        #: Per obstacle column (tracks in the order given, then the human's spheres): (shape, truth row).
        self.columns: tuple[tuple[str, int], ...] = tuple(columns)
        names_of = {"sphere": self.sphere_names, "capsule": self.capsule_names, "box": self.box_names}
        seen_of = {"sphere": self.detected_spheres, "capsule": self.detected_capsules, "box": self.detected_boxes}
        #: Obstacle names in column order.
        self.obstacle_names: tuple[str, ...] = tuple(names_of[k][i] for k, i in columns)
        #: Whether the perception sees each obstacle, in column order.
        self.obstacle_detected: tuple[bool, ...] = tuple(bool(seen_of[k][i]) for k, i in columns)
        self._radii = np.concatenate(
            [np.array([tr.radius for tr in self._spheres]), human.radii if human is not None else np.zeros(0)]
        )
        self._cradii = np.array([tr.radius for tr in self._capsules])
        self._segments = np.array([tr.segment for tr in self._capsules]).reshape(-1, 3)
        self._cap_offsets = np.array([tr.offset for tr in self._capsules]).reshape(-1, 3)
        self._box_offsets = np.array([tr.offset for tr in self._boxes]).reshape(-1, 3)
        self._box_rot = np.array([tr.rotation for tr in self._boxes]).reshape(-1, 3, 3)
        self._box_half = np.array([tr.half_extents for tr in self._boxes]).reshape(-1, 3)
        self._n_tr = n_tr
        self._human_floor = float(human_floor)
        if not math.isfinite(self._human_floor):
            raise ConfigError(f"human_floor: expected a finite height [m], got {human_floor!r}")
        if workbench_height is None:
            self._plane = Obstacles()
        else:
            h = float(workbench_height)
            if not math.isfinite(h):
                raise ConfigError(f"workbench_height: expected a finite height [m], got {workbench_height!r}")
            self._plane = Obstacles.workbench(h, workbench_influence)
        self.perception_model = perception if perception is not None else PerceptionModel()
        self.perception = Perception(
            self.perception_model,
            self.detected_spheres,
            self.detected_capsules,
            self.detected_boxes,
            sphere_names=self.sphere_names,  # the targets of the sensor's scripted outliers
            capsule_names=self.capsule_names,
            box_names=self.box_names,
        )

    # -- evaluation -----------------------------------------------------------------------------
    def truth(self, t: float) -> Obstacles:
        """Every body at time ``t`` [s], detected or not (fixed slots; see the module docstring)."""
        n = self._radii.shape[0]
        centers = np.empty((n, 3))
        vel = np.empty((n, 3))
        # One call per scripted track (a handful); the human's 17 spheres come in one vectorised call.
        for i, tr in enumerate(self._spheres):
            centers[i], vel[i] = tr.motion.state(t)
        if self.human is not None:
            hc, _, hv = self.human.spheres(t)
            centers[self._n_tr :] = hc
            centers[self._n_tr :, 2] += self._human_floor
            vel[self._n_tr :] = hv
        k = len(self._capsules)
        mid, cap_v = np.empty((k, 3)), np.empty((k, 3))
        for i, tr in enumerate(self._capsules):
            mid[i], cap_v[i] = tr.motion.state(t)
        mid += self._cap_offsets
        half = 0.5 * self._segments
        box_c, box_v = np.empty((len(self._boxes), 3)), np.empty((len(self._boxes), 3))
        for i, tr in enumerate(self._boxes):
            box_c[i], box_v[i] = tr.motion.state(t)
        box_c += self._box_offsets
        pl = self._plane
        assert pl.plane_influence is not None
        return Obstacles.trusted(
            sphere_centers=centers,
            sphere_radii=self._radii,
            sphere_velocities=vel,
            plane_points=pl.plane_points,
            plane_normals=pl.plane_normals,
            plane_influence=pl.plane_influence,
            capsule_A=mid - half,
            capsule_B=mid + half,
            capsule_radii=self._cradii,
            box_centers=box_c,
            box_rotations=self._box_rot,
            box_half_extents=self._box_half,
            timestamp=float(t),
            capsule_velocities_A=cap_v,  # tracks translate: both endpoints move with the motion point
            capsule_velocities_B=cap_v,
            box_velocities=box_v,
        )

    def perceived(self, t: float, truth: Obstacles | None = None) -> Obstacles:
        """What the controller sees at ``t`` [s] (call once per tick, ``t`` non-decreasing).

        Args:
            t: Time [s].
            truth: :meth:`truth` at ``t`` if already computed this tick (saves a second evaluation).
        """
        return self.perception.step(t, self.truth(t) if truth is None else truth)

    def reset(self) -> None:
        """Restart the perception (its buffers and random stream)."""
        self.perception.reset()

    # -- data -----------------------------------------------------------------------------------
    def sphere_index(self, name: str) -> int:
        """Truth slot of the sphere called ``name`` (human spheres are ``"human/<name>"``)."""
        try:
            return self.sphere_names.index(name)
        except ValueError:
            raise ConfigError(f"sphere name: expected one of {self.sphere_names}; got {name!r}") from None

    def perceived_index(self, name: str) -> int:
        """Slot of sphere ``name`` in :meth:`perceived` (raises if the sensor does not see it)."""
        i = self.sphere_index(name)
        if not self.detected_spheres[i]:
            raise ConfigError(f"sphere {name!r} is undetected: it has no slot in the perceived obstacles")
        return int(self.detected_spheres[:i].sum())

    def contact_model(self) -> tuple[FloatArray, FloatArray]:
        """ISO/TS 15066 effective mass [kg] and stiffness [N/m] per truth sphere slot (NaN if no region)."""
        m = np.array([effective_mass(r) if r is not None else np.nan for r in self.sphere_regions])
        k = np.array([stiffness(r) if r is not None else np.nan for r in self.sphere_regions])
        return m, k
