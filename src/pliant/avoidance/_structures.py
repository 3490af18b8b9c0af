"""The four structures :func:`~pliant.avoidance._kernels.avoidance_kernel` takes, and the stats it returns.

Named tuples for Python; they cross into numba as plain tuples in field order (``tuple(structure)``) and the kernel
rebuilds them inside (free), see the kernel module's docstring. Private module.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from pliant._types import FloatArray


class CapsuleSet(NamedTuple):
    """The robot this tick, from ``Kinematics`` (C capsules, n joints).

    Attributes:
        A: Capsule first endpoints [m], (C, 3).
        B: Capsule second endpoints [m], (C, 3).
        J_A: Linear Jacobians of A [m/rad], (C, 3, n).
        J_B: Linear Jacobians of B [m/rad], (C, 3, n).
        radius: Capsule radii [m], (C,).
        weight: Weights w_i of eq. (12), (C,).
        J: Flange Jacobian, rows [v; ω], (6, n).
    """

    A: FloatArray
    B: FloatArray
    J_A: FloatArray
    J_B: FloatArray
    radius: FloatArray
    weight: FloatArray
    J: FloatArray


class ObstacleRows(NamedTuple):
    """The obstacle arrays of ``Obstacles`` as given (rows may be invalid; the kernel skips and counts them); the
    four box arrays packed as ``box_rows`` (M, 18), see :data:`BOX_WIDTH`. Velocities [m/s] feed ∂m/∂t."""

    sphere_centers: FloatArray
    sphere_radii: FloatArray
    sphere_velocities: FloatArray
    plane_points: FloatArray
    plane_normals: FloatArray
    plane_influence: FloatArray
    capsule_A: FloatArray
    capsule_B: FloatArray
    capsule_radii: FloatArray
    capsule_velocities_A: FloatArray
    capsule_velocities_B: FloatArray
    box_rows: FloatArray


#: Columns of ``ObstacleRows.box_rows``: centre [m], world-from-box rotation (row-major), half extents [m], centre
#: velocity [m/s]. One array instead of four because each array argument costs ~0.15 µs of the call, also when it
#: has no rows.
BOX_CENTER, BOX_ROTATION, BOX_HALF, BOX_VELOCITY, BOX_WIDTH = 0, 3, 12, 15, 18


class KernelParams(NamedTuple):
    """What stays fixed between ticks (``AvoidanceParams`` and the robot's limits), built once.

    Attributes:
        rho: ρ [m]. d_min: floor of d' [m]. kappa: κ of eq. (14). lambda_c: λ_c of law A [m/rad].
        influence: Influence distance of spheres and capsules [m] (also the NaN plane influence).
        box_influence: Influence distance of oriented boxes [m].
        beta: Soft saturation steepness [1/m]. law: 0 (B'), 1 (A), 2 (L). slots: obstacle slots N (float).
        soft: Soft saturation. max_task_speed: Bound on ``‖v_obs,P‖`` [m/s] (inf: none).
        velocity_bound: ``velocity_fraction * limit`` [rad/s], (n,).
        self_pairs: Self-collision pairs ``(a, b, column)`` (0-based capsules, self column), int64 (P, 3).
        velocity_aware: Add the velocity-aware compensation to the law (docs/algorithm.md §6.9).
        velocity_gain: γ of the class-K function ``α(m) = γ m`` [1/s].
        velocity_lambda: λ_v, the compensation divides by ``max(‖q̇_c‖², λ_v²)`` [m/rad].
    """

    rho: float
    d_min: float
    kappa: float
    lambda_c: float
    influence: float
    box_influence: float
    beta: float
    law: int
    slots: float
    soft: bool
    max_task_speed: float
    velocity_bound: FloatArray
    self_pairs: NDArray[np.int64]
    velocity_aware: bool
    velocity_gain: float
    velocity_lambda: float


class Workspace(NamedTuple):
    """Buffers the kernel writes (the outputs and its scratch), allocated once and reused.

    Attributes:
        prev_normals: Last normal of each pair inside the influence zone, for the coincident-point fallback,
            (columns, C, 3) (column-major, so that the loop over a column's capsules reads it in order).
        acc: Scratch: ``Σ coef (1-t) n`` (row 2i) and ``Σ coef t n`` (row 2i+1) per capsule, (2C, 3).
        column_weight: Scratch: ``W_j`` of each self-collision column, (self columns,).
        dm_dq: Output q̇_c = (∂m/∂q)ᵀ [m/rad], (n,).
        dq_obs: Output q̇_obs of eq. (14) [rad/s], (n,).
        v_obs: Output ``J q̇_obs`` [m/s; rad/s], (6,).
        capsule_min: Output true minimum distance per capsule [m], (C,).
        distance: Pair table d_ij [m], (C, columns), or (0, 0) to skip the table.
        gradient: Pair table ∂d_ij/∂q [m/rad], (C, columns, n), or (0, 0, 0).
        bounds: Scratch: each capsule's axis midpoint [m], half length [m] and squared axis length [m²], (C, 5), for
            the cheap pass that skips a sphere no nearer than the influence distance and the capsule's minimum.
        sphere_scratch: Scratch of the data-parallel sphere pass (``_sphere_pass``), (rows, spheres), or with no
            columns below ``MIN_SPHERES`` spheres.
    """

    prev_normals: FloatArray
    acc: FloatArray
    column_weight: FloatArray
    dm_dq: FloatArray
    dq_obs: FloatArray
    v_obs: FloatArray
    capsule_min: FloatArray
    distance: FloatArray
    gradient: FloatArray
    bounds: FloatArray
    sphere_scratch: FloatArray


class KernelStats(NamedTuple):
    """The scalars :func:`avoidance_kernel` returns (as a plain tuple, in this order)."""

    m: float
    d_min: float
    best_capsule: int
    best_column: int
    denominator: float
    saturated: bool
    contact: bool
    dropped: int
    n_valid: int
    n_eff: float
    dm_dt: float
