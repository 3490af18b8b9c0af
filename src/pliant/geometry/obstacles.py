"""Obstacles as batched arrays: spheres, planes, capsules and oriented boxes (what perception hands the controller)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pliant._records import slot_constructor
from pliant._types import FloatArray, IntArray
from pliant._validate import as_array
from pliant.errors import ShapeError

#: Influence distance of the workbench plane [m] (docs/decisions.md: at rho it biases the goal by 2-17 mm).
WORKBENCH_INFLUENCE = 0.10

#: Tolerance on ``R^T R = I`` (largest entry of the difference) for a box rotation (with ``det R > 0``).
ROTATION_TOLERANCE = 1e-6

#: Shared empty box rows of :meth:`Obstacles.trusted` (writable like every other row: a read-only array is
#: another numba type, i.e. a second compiled avoidance kernel; with no rows there is nothing to write).
_NO_ROWS3 = np.zeros((0, 3))
_NO_ROWS33 = np.zeros((0, 3, 3))


def _rows(value: ArrayLike | None, width: int | None, name: str) -> FloatArray:
    if value is None:
        return np.zeros((0, width) if width else (0,))
    shape: tuple[int | None, ...] = (None, width) if width else (None,)
    return as_array(value, shape, name, finite=False)


def _zeros3(rows: int) -> FloatArray:
    return _NO_ROWS3 if rows == 0 else np.zeros((rows, 3))


def _ids(value: ArrayLike, name: str) -> IntArray:
    arr = np.asarray(value)
    if arr.ndim != 1 or arr.dtype.kind not in "iu":
        raise ShapeError(f"{name}: expected a 1-D array of integer track ids, got {arr.dtype} {arr.shape}")
    ids = arr.astype(np.int64)
    if np.unique(ids).shape[0] != ids.shape[0]:
        raise ShapeError(f"{name}: expected unique track ids, got {ids.tolist()}")
    return ids


def _rotations(value: ArrayLike | None) -> FloatArray:
    if value is None:
        return np.zeros((0, 3, 3))
    return as_array(value, (None, 3, 3), "box_rotations", finite=False)


def proper_rotations(rot: FloatArray, tol: float = ROTATION_TOLERANCE) -> NDArray[np.bool_]:
    """Which of the (N, 3, 3) matrices are finite proper rotations: ``R^T R = I`` to ``tol`` (largest entry of
    the difference) and ``det R > 0`` (the avoidance kernel applies the same test per tick).

    Returns:
        A boolean mask of shape (N,).
    """
    if rot.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    finite: NDArray[np.bool_] = np.asarray(np.isfinite(rot).all(axis=(1, 2)))
    r = np.where(finite[:, None, None], rot, 0.0)
    gram_err = np.abs(np.einsum("nki,nkj->nij", r, r) - np.eye(3)).max(axis=(1, 2))
    ok: NDArray[np.bool_] = finite & (gram_err <= tol) & (np.linalg.det(r) > 0.0)
    return ok


@dataclass(frozen=True, slots=True)
class Obstacles:
    """A set of obstacles at one instant, stored as arrays (no per-obstacle objects).

    The constructor converts every array to float64 and validates its shape and row count; :meth:`trusted`
    skips that (for internal producers). Values are not validated: rows may contain NaN/inf or a negative
    radius (a faulty sensor). The avoidance kernel skips and counts such rows itself, per tick, by the rules of
    :meth:`sanitized` (docs/algorithm.md §6.8), which makes a clean copy for code that needs one. The
    controller's safety layer rejects a whole observation whose time stamp is not a finite real number or whose
    finite values exceed ``SafetyParams.obstacle_bound`` (docs/algorithm.md §7.3).

    Attributes:
        sphere_centers: Sphere centres, world frame [m], shape (N, 3).
        sphere_radii: Sphere radii [m], shape (N,).
        sphere_velocities: Sphere centre velocities [m/s], shape (N, 3) (zeros when unknown).
        plane_points: A point on each plane [m], shape (P, 3).
        plane_normals: Unit normals pointing into free space, shape (P, 3).
        plane_influence: Influence distance of each plane [m], shape (P,); NaN means "use rho".
        capsule_A: First endpoints of obstacle capsules (e.g. human limbs) [m], shape (K, 3).
        capsule_B: Second endpoints [m], shape (K, 3).
        capsule_radii: Radii [m], shape (K,).
        timestamp: Time of the observation [s]; ``None`` means "when the controller received it" (it then ages
            from its arrival while it is reused).
        box_centers: Oriented-box centres (fixtures, a conveyor's parts), world frame [m], shape (M, 3).
        box_rotations: World-from-box rotation matrices, shape (M, 3, 3): ``x_world = c + R x_box``. A row
            that is not a proper rotation (``R^T R = I`` to :data:`ROTATION_TOLERANCE`, ``det R > 0``) is
            dropped like a NaN row.
        box_half_extents: Half side lengths along the box axes [m], shape (M, 3).
        capsule_velocities_A: Velocities of the capsule endpoints A [m/s], shape (K, 3) (zeros when unknown).
        capsule_velocities_B: Velocities of the capsule endpoints B [m/s], shape (K, 3) (zeros when unknown).
        box_velocities: Velocities of the box centres [m/s], shape (M, 3) (zeros when unknown; boxes translate).
        sphere_ids: Track ids of the sphere rows, shape (N,) int64; ``None`` means the row index. A sensor that
            tracks bodies (a skeleton tracker) gives them; the estimator (:mod:`pliant.estimation`) associates
            measurements with tracks by id.
        capsule_ids: Track ids of the capsule rows, shape (K,) int64 (``None``: the row index).
        box_ids: Track ids of the box rows, shape (M,) int64 (``None``: the row index).

    Velocities are what the velocity-aware barrier uses (docs/algorithm.md §6.9); the paper's law ignores them.
    """

    sphere_centers: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    sphere_radii: FloatArray = field(default_factory=lambda: np.zeros(0))
    sphere_velocities: FloatArray | None = None
    plane_points: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    plane_normals: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    plane_influence: FloatArray | None = None
    capsule_A: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    capsule_B: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    capsule_radii: FloatArray = field(default_factory=lambda: np.zeros(0))
    timestamp: float | None = None
    box_centers: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    box_rotations: FloatArray = field(default_factory=lambda: np.zeros((0, 3, 3)))
    box_half_extents: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    capsule_velocities_A: FloatArray | None = None
    capsule_velocities_B: FloatArray | None = None
    box_velocities: FloatArray | None = None
    sphere_ids: IntArray | None = None
    capsule_ids: IntArray | None = None
    box_ids: IntArray | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "sphere_centers", _rows(self.sphere_centers, 3, "sphere_centers"))
        n = self.sphere_centers.shape[0]
        set_(self, "sphere_radii", _rows(self.sphere_radii, None, "sphere_radii"))
        if self.sphere_velocities is None:
            set_(self, "sphere_velocities", np.zeros((n, 3)))
        else:
            set_(self, "sphere_velocities", _rows(self.sphere_velocities, 3, "sphere_velocities"))
        set_(self, "plane_points", _rows(self.plane_points, 3, "plane_points"))
        set_(self, "plane_normals", _rows(self.plane_normals, 3, "plane_normals"))
        p = self.plane_points.shape[0]
        if self.plane_influence is None:
            set_(self, "plane_influence", np.full(p, np.nan))
        else:
            set_(self, "plane_influence", _rows(self.plane_influence, None, "plane_influence"))
        set_(self, "capsule_A", _rows(self.capsule_A, 3, "capsule_A"))
        set_(self, "capsule_B", _rows(self.capsule_B, 3, "capsule_B"))
        set_(self, "capsule_radii", _rows(self.capsule_radii, None, "capsule_radii"))
        k = self.capsule_A.shape[0]
        set_(self, "box_centers", _rows(self.box_centers, 3, "box_centers"))
        set_(self, "box_rotations", _rotations(self.box_rotations))
        set_(self, "box_half_extents", _rows(self.box_half_extents, 3, "box_half_extents"))
        m = self.box_centers.shape[0]
        for name, rows in (("capsule_velocities_A", k), ("capsule_velocities_B", k), ("box_velocities", m)):
            value = getattr(self, name)
            set_(self, name, np.zeros((rows, 3)) if value is None else _rows(value, 3, name))
        for name in ("sphere_ids", "capsule_ids", "box_ids"):
            if getattr(self, name) is not None:
                set_(self, name, _ids(getattr(self, name), name))
        _same("box", m, box_rotations=self.box_rotations, box_half_extents=self.box_half_extents)
        _same("box", m, box_velocities=self.box_velocities, box_ids=self.box_ids)
        _same("sphere", n, sphere_radii=self.sphere_radii, sphere_velocities=self.sphere_velocities)
        _same("sphere", n, sphere_ids=self.sphere_ids)
        _same("plane", p, plane_normals=self.plane_normals, plane_influence=self.plane_influence)
        _same("capsule", k, capsule_B=self.capsule_B, capsule_radii=self.capsule_radii)
        _same("capsule", k, capsule_velocities_A=self.capsule_velocities_A, capsule_ids=self.capsule_ids)
        _same("capsule", k, capsule_velocities_B=self.capsule_velocities_B)

    # -- constructors ---------------------------------------------------------------------------
    @classmethod
    def trusted(
        cls,
        sphere_centers: FloatArray,
        sphere_radii: FloatArray,
        sphere_velocities: FloatArray,
        plane_points: FloatArray,
        plane_normals: FloatArray,
        plane_influence: FloatArray,
        capsule_A: FloatArray,
        capsule_B: FloatArray,
        capsule_radii: FloatArray,
        timestamp: float | None,
        box_centers: FloatArray | None = None,
        box_rotations: FloatArray | None = None,
        box_half_extents: FloatArray | None = None,
        capsule_velocities_A: FloatArray | None = None,
        capsule_velocities_B: FloatArray | None = None,
        box_velocities: FloatArray | None = None,
        sphere_ids: IntArray | None = None,
        capsule_ids: IntArray | None = None,
        box_ids: IntArray | None = None,
    ) -> Obstacles:
        """Build without validation, for internal producers whose arrays are float64 with consistent shapes.

        Perception makes one of these per control tick; validation would cost ~14 us of the tick. Boxes left
        out (``None``) mean no boxes (shared empty arrays); velocities left out are zeros, ids the row index.
        """
        if box_centers is None:
            box_centers = _NO_ROWS3
        k, m = capsule_A.shape[0], box_centers.shape[0]
        # The generated constructor (pliant._records), all fields positionally: about twice per control tick, and
        # ~1.3 us less than 19 object.__setattr__ calls by name.
        return obstacles_from_fields(
            sphere_centers, sphere_radii, sphere_velocities, plane_points, plane_normals, plane_influence, capsule_A,
            capsule_B, capsule_radii, timestamp, box_centers,
            _NO_ROWS33 if box_rotations is None else box_rotations,
            _NO_ROWS3 if box_half_extents is None else box_half_extents,
            _zeros3(k) if capsule_velocities_A is None else capsule_velocities_A,
            _zeros3(k) if capsule_velocities_B is None else capsule_velocities_B,
            _zeros3(m) if box_velocities is None else box_velocities,
            sphere_ids, capsule_ids, box_ids,
        )  # fmt: skip

    @classmethod
    def none(cls) -> Obstacles:
        """No obstacles at all."""
        return cls()

    @classmethod
    def workbench(cls, height: float = 0.0, influence: float = WORKBENCH_INFLUENCE) -> Obstacles:
        """Only the workbench plane ``z = height`` with normal +z and its own influence distance [m]."""
        return cls(
            plane_points=np.array([[0.0, 0.0, height]]),
            plane_normals=np.array([[0.0, 0.0, 1.0]]),
            plane_influence=np.array([float(influence)]),
        )

    def with_spheres(self, centers: ArrayLike, radii: ArrayLike, velocities: ArrayLike | None = None) -> Obstacles:
        """A copy with the sphere set replaced (centres [m] (N, 3), radii [m] (N,), velocities [m/s]); the sphere
        ids are reset to the row index."""
        return replace(
            self,
            sphere_centers=_rows(centers, 3, "sphere_centers"),
            sphere_radii=_rows(radii, None, "sphere_radii"),
            sphere_velocities=None if velocities is None else _rows(velocities, 3, "sphere_velocities"),
            sphere_ids=None,
        )

    def with_boxes(
        self, centers: ArrayLike, rotations: ArrayLike, half_extents: ArrayLike, velocities: ArrayLike | None = None
    ) -> Obstacles:
        """A copy with the box set replaced (centres [m] (M, 3), world-from-box rotations (M, 3, 3), half extents
        [m] (M, 3), centre velocities [m/s] (M, 3) or None for zeros); the box ids are reset to the row index."""
        return replace(
            self,
            box_centers=_rows(centers, 3, "box_centers"),
            box_rotations=_rotations(rotations),
            box_half_extents=_rows(half_extents, 3, "box_half_extents"),
            box_velocities=None if velocities is None else _rows(velocities, 3, "box_velocities"),
            box_ids=None,
        )

    # -- properties -----------------------------------------------------------------------------
    @property
    def n_spheres(self) -> int:
        return int(self.sphere_centers.shape[0])

    @property
    def n_planes(self) -> int:
        return int(self.plane_points.shape[0])

    @property
    def n_capsules(self) -> int:
        return int(self.capsule_A.shape[0])

    @property
    def n_boxes(self) -> int:
        return int(self.box_centers.shape[0])

    @property
    def count(self) -> int:
        """Total number of obstacle rows (spheres + planes + capsules + boxes)."""
        return self.n_spheres + self.n_planes + self.n_capsules + self.n_boxes

    def sanitized(self) -> tuple[Obstacles, int]:
        """Drop every row with a non-finite value or a negative radius; return (clean copy, dropped count).

        Plane normals are re-normalised; a plane with a (near) zero normal is dropped. A NaN plane
        influence is kept (it means "use rho"). A box with a negative half extent or a rotation that is not
        proper (:func:`proper_rotations`) is dropped.
        """
        assert self.sphere_velocities is not None  # set by __post_init__
        s_ok = (
            np.isfinite(self.sphere_centers).all(axis=1)
            & np.isfinite(self.sphere_radii)
            & (self.sphere_radii >= 0.0)
            & np.isfinite(self.sphere_velocities).all(axis=1)
        )
        nrm = np.linalg.norm(self.plane_normals, axis=1) if self.n_planes else np.zeros(0)
        infl = self.plane_influence
        assert infl is not None
        p_ok = (
            np.isfinite(self.plane_points).all(axis=1)
            & np.isfinite(nrm)
            & (nrm > 1e-9)
            & ~np.isinf(infl)
            & ~(infl <= 0.0)
        )
        c_ok = (
            np.isfinite(self.capsule_A).all(axis=1)
            & np.isfinite(self.capsule_B).all(axis=1)
            & np.isfinite(self.capsule_radii)
            & (self.capsule_radii >= 0.0)
        )
        b_ok = (
            np.isfinite(self.box_centers).all(axis=1)
            & np.isfinite(self.box_half_extents).all(axis=1)
            & (self.box_half_extents >= 0.0).all(axis=1)
            & proper_rotations(self.box_rotations)
        )
        assert self.capsule_velocities_A is not None and self.capsule_velocities_B is not None
        assert self.box_velocities is not None
        c_ok &= np.isfinite(self.capsule_velocities_A).all(axis=1) & np.isfinite(self.capsule_velocities_B).all(axis=1)
        b_ok &= np.isfinite(self.box_velocities).all(axis=1)
        dropped = int((~s_ok).sum() + (~p_ok).sum() + (~c_ok).sum() + (~b_ok).sum())
        if dropped == 0 and np.allclose(nrm, 1.0):
            return self, 0
        assert self.sphere_velocities is not None
        clean = Obstacles(
            sphere_centers=self.sphere_centers[s_ok],
            sphere_radii=self.sphere_radii[s_ok],
            sphere_velocities=self.sphere_velocities[s_ok],
            plane_points=self.plane_points[p_ok],
            plane_normals=self.plane_normals[p_ok] / nrm[p_ok, None],
            plane_influence=infl[p_ok],
            capsule_A=self.capsule_A[c_ok],
            capsule_B=self.capsule_B[c_ok],
            capsule_radii=self.capsule_radii[c_ok],
            timestamp=self.timestamp,
            box_centers=self.box_centers[b_ok],
            box_rotations=self.box_rotations[b_ok],
            box_half_extents=self.box_half_extents[b_ok],
            capsule_velocities_A=self.capsule_velocities_A[c_ok],
            capsule_velocities_B=self.capsule_velocities_B[c_ok],
            box_velocities=self.box_velocities[b_ok],
            sphere_ids=None if self.sphere_ids is None else self.sphere_ids[s_ok],
            capsule_ids=None if self.capsule_ids is None else self.capsule_ids[c_ok],
            box_ids=None if self.box_ids is None else self.box_ids[b_ok],
        )
        return clean, dropped


#: ``Obstacles`` from all of its fields, positionally and unchecked (:meth:`Obstacles.trusted`'s order is the fields').
#: An ``Obstacles`` from all of its fields, positionally and unchecked (:meth:`Obstacles.trusted` without the defaults:
#: the hot paths of the library's own producers, perception and the tabulated truth, whose arrays are float64 and
#: consistent).
obstacles_from_fields = slot_constructor(Obstacles)


def _same(kind: str, n: int, **arrays: FloatArray | IntArray | None) -> None:
    for name, arr in arrays.items():
        if arr is not None and arr.shape[0] != n:
            raise ShapeError(f"{name}: expected {n} rows (one per {kind}), got {arr.shape[0]}")
