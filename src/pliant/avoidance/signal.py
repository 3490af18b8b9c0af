"""The per-tick entry point: ``AvoidanceField.evaluate(kin, obstacles) -> AvoidanceSignal`` (eqs. 6, 11-14)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.avoidance._box_rows import pack_boxes
from pliant.avoidance._kernels import avoidance_kernel
from pliant.avoidance._sphere_pass import MIN_SPHERES, new_scratch
from pliant.avoidance._structures import BOX_WIDTH, KernelParams, Workspace
from pliant.avoidance.params import DEFAULT_SELF_PAIRS, AvoidanceParams
from pliant.errors import ConfigError, ShapeError
from pliant.geometry.obstacles import Obstacles
from pliant.robot.kinematics import Kinematics

_EMPTY2 = np.zeros((0, 0))
_EMPTY3 = np.zeros((0, 0, 0))
_NO_PAIRS = np.zeros((0, 3), np.int64)
_NO_BOXES = np.zeros((0, BOX_WIDTH))
#: What :meth:`AvoidanceField.kernel_args` returns: the plain-tuple forms of the kernel's four structures.
KernelArgs = tuple[tuple[Any, ...], tuple[Any, ...], tuple[Any, ...], tuple[Any, ...]]


@dataclass(frozen=True, slots=True)
class AvoidanceSignal:
    """The avoidance output of one tick.

    Attributes:
        m: Metric of eqs. (11)-(13) on saturated/floored distances [m], in (0, ρ].
        dm_dq: q̇_c = (∂m/∂q)ᵀ [m/rad], shape (n,).
        dq_obs: Avoidance joint velocity of eq. (14), after uniform saturation [rad/s], shape (n,).
        v_obs: ``J q̇_obs`` (eq. 6), flange twist [m/s; rad/s], shape (6,), scaled down as a whole when its
            translational part exceeds ``AvoidanceParams.max_task_speed``.
        d_min: True signed minimum distance over all pairs [m] (not floored or saturated; +inf if none).
        closest: ``(capsule index, kind, obstacle row)`` of that pair; kind is ``"sphere"``, ``"plane"``,
            ``"capsule"``, ``"box"`` or ``"self"`` (row = the other robot capsule, 0-based), ``(-1, "none", -1)``
            if none. Rows index the ``Obstacles`` as given (dropped rows keep their place).
        capsule_min_distance: True minimum distance per capsule [m] (+inf if none), shape (C,).
        dropped: Obstacle rows skipped as invalid (non-finite values, negative radius or half extent, zero
            normal, a box rotation that is not proper).
        denominator_min: The printed law's ``1 + ξ ||q̇_c||²`` this tick (negative: L would push inwards).
        contact: Any true distance <= 0.
        saturated: q̇_obs was scaled down to the joint velocity bound, or v_obs to the task speed bound.
        dm_dt: Explicit time rate ∂m/∂t of the metric from the obstacle velocities [m/s] (negative: the
            obstacles close in; 0 without moving obstacles in the influence zone), computed with the option on
            or off (docs/algorithm.md §6.9).
    """

    m: float
    dm_dq: FloatArray
    dq_obs: FloatArray
    v_obs: FloatArray
    d_min: float
    closest: tuple[int, str, int]
    capsule_min_distance: FloatArray
    dropped: int
    denominator_min: float
    contact: bool
    saturated: bool
    dm_dt: float = 0.0


@dataclass(frozen=True, slots=True)
class PairTable:
    """Every pair's true distance and its gradient (diagnostics and tests; not computed per tick).

    Attributes:
        distance: d_ij [m], shape (C, columns); +inf for dropped rows and non-pairs.
        gradient: ∂d_ij/∂q [m/rad], shape (C, columns, n); zero where ``distance`` is +inf.
        kinds: Kind of each column (``"sphere"``, ``"plane"``, ``"capsule"``, ``"box"``, ``"self"``).
        rows: Obstacle row (or robot capsule for ``"self"``) of each column.
    """

    distance: FloatArray
    gradient: FloatArray
    kinds: tuple[str, ...]
    rows: tuple[int, ...]


class AvoidanceField:
    """Computes the avoidance signal every tick with preallocated buffers (one numba call).

    Holds the previous tick's normals for the coincident-point fallback of docs/algorithm.md §6.1.

    Args:
        params: Avoidance parameters.
        velocity_limits: Joint velocity limits [rad/s], shape (n,).

    Raises:
        ConfigError: a limit is not positive.
    """

    def __init__(self, params: AvoidanceParams, velocity_limits: ArrayLike) -> None:
        lim = as_array(velocity_limits, (None,), "velocity_limits")
        if np.any(lim <= 0.0):
            raise ConfigError(f"velocity_limits: expected positive limits [rad/s], got {lim}")
        self.params = params
        self.velocity_limits = lim.copy()
        self._n = lim.shape[0]
        self._C = -1
        self._self_rows: tuple[int, ...] = ()
        self._params_args: tuple[Any, ...] = ()
        self._work = Workspace(*(np.zeros(0),) * 11)
        self._work_args: tuple[Any, ...] = ()
        self._boxes = _NO_BOXES

    def _setup(self, c: int) -> None:
        """(Re)build the parameters and the buffers for C capsules, with the self-collision pair list."""
        p, n = self.params, self._n
        self._C = c
        pairs_arr = _NO_PAIRS
        self._self_rows = ()
        if p.self_collision:
            given = DEFAULT_SELF_PAIRS if p.self_pairs is None else p.self_pairs
            pairs = [(a - 1, b - 1) if a < b else (b - 1, a - 1) for a, b in given]
            if max(max(q) for q in pairs) >= c:
                raise ConfigError(f"self_pairs: expected capsule indices <= {c}, got {given}")
            cols = sorted({b for _, b in pairs})
            pairs_arr = np.array([(a, b, cols.index(b)) for a, b in pairs], np.int64)
            self._self_rows = tuple(cols)
        prm = KernelParams(
            rho=float(p.rho),
            d_min=float(p.d_min),
            kappa=float(p.kappa),
            lambda_c=float(p.lambda_c),
            influence=float(p.default_influence),
            box_influence=float(p.box_influence_distance),
            beta=float(p.beta),
            law=int(p.law_code),
            slots=float(p.obstacle_slots),
            soft=p.saturation == "soft",
            max_task_speed=math.inf if p.max_task_speed is None else float(p.max_task_speed),
            velocity_bound=np.ascontiguousarray(p.velocity_fraction * self.velocity_limits),
            self_pairs=pairs_arr,
            velocity_aware=bool(p.velocity_aware),
            velocity_gain=float(p.velocity_gain),
            velocity_lambda=float(p.velocity_lambda),
        )
        self._params_args = tuple(prm)
        self._work = Workspace(
            prev_normals=np.zeros((0, c, 3)),
            acc=np.zeros((2 * c, 3)),
            column_weight=np.zeros(len(self._self_rows)),
            dm_dq=np.zeros(n),
            dq_obs=np.zeros(n),
            v_obs=np.zeros(6),
            capsule_min=np.zeros(c),
            distance=_EMPTY2,
            gradient=_EMPTY3,
            bounds=np.zeros((c, 5)),
            sphere_scratch=new_scratch(c, 0),
        )
        self._work_args = tuple(self._work)

    def kernel_args(
        self, kin: Kinematics, ob: Obstacles, d_tab: FloatArray = _EMPTY2, g_tab: FloatArray = _EMPTY3
    ) -> KernelArgs:
        """The arguments of :func:`~pliant.avoidance._kernels.avoidance_kernel` for this tick: ``(capsules,
        obstacles, params, workspace)`` as plain tuples, with the field's buffers sized for them (benchmarks time
        the bare kernel with these). Non-empty ``d_tab``/``g_tab`` (C, columns[, n]) also get the pair table."""
        caps = kin.capsules
        if caps.J_A.shape[2] != self._n:
            raise ShapeError(f"capsule Jacobians: expected {self._n} joints, got {caps.J_A.shape[2]}")
        obstacles, params, work = self.kernel_tuples(ob, caps.A.shape[0])
        if d_tab.shape[0]:
            work = tuple(self._work._replace(distance=d_tab, gradient=g_tab))
        capsules = (caps.A, caps.B, caps.J_A, caps.J_B, caps.radius, caps.weight, kin.J)  # CapsuleSet order
        return capsules, obstacles, params, work

    def kernel_tuples(self, ob: Obstacles, capsules: int) -> tuple[tuple[Any, ...], tuple[Any, ...], tuple[Any, ...]]:
        """``(obstacles, params, workspace)`` of the kernel for ``capsules`` robot capsules and the observation
        ``ob``, with the field's buffers sized for them (the part of :meth:`kernel_args` that does not depend on the
        configuration; the fused tick builds it once per observation).

        Raises:
            ShapeError: box arrays of mismatched shapes (an unvalidated ``Obstacles.trusted``).
        """
        if capsules != self._C:
            self._setup(capsules)
        cols = ob.sphere_centers.shape[0] + ob.plane_points.shape[0] + ob.capsule_A.shape[0]
        nb = ob.box_centers.shape[0]
        cols += nb + len(self._self_rows)
        if self._work.prev_normals.shape[0] != cols:  # obstacle set changed: forget old normals
            self._work = self._work._replace(prev_normals=np.zeros((cols, capsules, 3)))
            self._work_args = tuple(self._work)
        ns = ob.sphere_centers.shape[0]
        if self._work.sphere_scratch.shape[1] != (ns if ns >= MIN_SPHERES else 0):
            self._work = self._work._replace(sphere_scratch=new_scratch(capsules, ns))
            self._work_args = tuple(self._work)
        # without box centres there are no box rows (mismatched rotations or extents of an unvalidated
        # ``Obstacles.trusted`` are the safety layer's to reject, and _box_rows raises on them)
        boxes = _box_rows(ob, self._boxes) if nb else _NO_BOXES
        if nb:
            self._boxes = boxes
        obstacles = (
            ob.sphere_centers, ob.sphere_radii, ob.sphere_velocities,
            ob.plane_points, ob.plane_normals, ob.plane_influence,
            ob.capsule_A, ob.capsule_B, ob.capsule_radii,
            ob.capsule_velocities_A, ob.capsule_velocities_B,
            boxes,
        )  # fmt: skip  # ObstacleRows order
        return obstacles, self._params_args, self._work_args

    def evaluate(self, kin: Kinematics, obstacles: Obstacles) -> AvoidanceSignal:
        """The avoidance signal for this tick (distances, eqs. 11-13, eq. 14, eq. 6).

        Invalid obstacle rows are skipped and counted (same rules as ``Obstacles.sanitized``).

        Args:
            kin: This tick's kinematics (capsule endpoints and Jacobians, flange Jacobian).
            obstacles: The obstacles seen this tick.

        Returns:
            The signal; its arrays are fresh copies (the field's buffers are reused next tick).
        """
        stats = avoidance_kernel(*self.kernel_args(kin, obstacles))
        m, d_min, bi, bj, printed, sat, contact, dropped, _, _, dm_dt = stats
        w = self._work
        return AvoidanceSignal(
            m,
            w.dm_dq.copy(),
            w.dq_obs.copy(),
            w.v_obs.copy(),
            d_min,
            self._closest(bi, bj, obstacles),
            w.capsule_min.copy(),
            dropped,
            printed,
            contact,
            sat,
            dm_dt,
        )

    def pair_table(self, kin: Kinematics, obstacles: Obstacles) -> PairTable:
        """Every pair's true distance and ∂d/∂q from the same kernel (diagnostics, tests)."""
        c, n = kin.capsules.count, self._n
        if c != self._C:
            self._setup(c)
        ob = obstacles
        kinds = ("sphere",) * ob.n_spheres + ("plane",) * ob.n_planes + ("capsule",) * ob.n_capsules
        kinds += ("box",) * ob.n_boxes
        rows = tuple(range(ob.n_spheres)) + tuple(range(ob.n_planes)) + tuple(range(ob.n_capsules))
        rows += tuple(range(ob.n_boxes))
        kinds += ("self",) * len(self._self_rows)
        rows += self._self_rows
        d_tab, g_tab = np.empty((c, len(kinds))), np.empty((c, len(kinds), n))
        avoidance_kernel(*self.kernel_args(kin, ob, d_tab, g_tab))
        return PairTable(d_tab, g_tab, kinds, rows)

    def _closest(self, bi: int, bj: int, ob: Obstacles) -> tuple[int, str, int]:
        if bi < 0:
            return (-1, "none", -1)
        j = bj  # the column, less each kind's rows in turn (shapes read directly: properties cost ~0.15 µs each)
        for kind, rows in (("sphere", ob.sphere_centers), ("plane", ob.plane_points), ("capsule", ob.capsule_A)):
            if j < rows.shape[0]:
                return (bi, kind, j)
            j -= rows.shape[0]
        if j < ob.box_centers.shape[0]:
            return (bi, "box", j)
        return (bi, "self", self._self_rows[j - ob.box_centers.shape[0]])


def _box_rows(ob: Obstacles, buffer: FloatArray) -> FloatArray:
    """The kernel's packed box rows (centre, rotation row-major, half extents, centre velocity), (M, 18), written
    into ``buffer`` when it has M rows (else into a new array); ~1 µs, only with boxes.

    Raises:
        ShapeError: the four box arrays do not have matching (M, 3), (M, 3, 3), (M, 3), (M, 3) float64 shapes (an
            unvalidated ``Obstacles.trusted``).
    """
    c, r, h = ob.box_centers, ob.box_rotations, ob.box_half_extents
    m = c.shape[0]
    if m == 0 and r.shape[0] == 0 and h.shape[0] == 0:
        return _NO_BOXES
    v = ob.box_velocities
    if v is None:  # pragma: no cover - Obstacles fills zeros
        v = np.zeros((m, 3))
    if c.shape != (m, 3) or r.shape != (m, 3, 3) or h.shape != (m, 3) or v.shape != (m, 3):
        raise ShapeError(
            f"box rows: expected (M, 3), (M, 3, 3), (M, 3), (M, 3), got {c.shape}, {r.shape}, {h.shape}, {v.shape}"
        )
    out = buffer if buffer.shape[0] == m else np.empty((m, BOX_WIDTH))
    if c.dtype == r.dtype == h.dtype == v.dtype == np.float64:
        pack_boxes(c, r, h, v, out)
    else:
        out[:] = np.concatenate((c, r.reshape(m, 9), h, v), axis=1)
    return out


def is_finite_signal(sig: AvoidanceSignal) -> bool:
    """True when every number in the signal is finite (``d_min`` may be +inf without obstacles)."""
    arrays_ok = all(np.all(np.isfinite(a)) for a in (sig.dm_dq, sig.dq_obs, sig.v_obs))
    return arrays_ok and math.isfinite(sig.m) and math.isfinite(sig.denominator_min) and math.isfinite(sig.dm_dt)
