"""Oriented boxes in the avoidance kernel: the packed box rows, their validity test and the capsule-box pair.

Private module (docs/algorithm.md §6.1, §6.8). The functions set no fast-math flags of their own: numba compiles
them with the calling kernel's (which keep 'nnan'/'ninf' off, so the validity test's isfinite stays).
"""

from __future__ import annotations

import math

from numba import njit

from pliant.avoidance._structures import BOX_CENTER, BOX_HALF, BOX_ROTATION, BOX_VELOCITY, BOX_WIDTH
from pliant.geometry.box import segment_box_witness
from pliant.geometry.obstacles import ROTATION_TOLERANCE


@njit(cache=True)
def pack_boxes(centers, rotations, half_extents, velocities, out):  # pragma: no cover - jitted
    """Write ``ObstacleRows.box_rows`` (M, 18) from the four ``Obstacles`` box arrays (the caller checks shapes)."""
    for j in range(out.shape[0]):
        for k in range(3):
            out[j, BOX_CENTER + k] = centers[j, k]
            out[j, BOX_HALF + k] = half_extents[j, k]
            out[j, BOX_VELOCITY + k] = velocities[j, k]
            for m in range(3):
                out[j, BOX_ROTATION + 3 * k + m] = rotations[j, k, m]


@njit(cache=True, inline="always")
def _rot(bx, j, a, b):  # pragma: no cover - jitted
    return bx[j, 3 + 3 * a + b]


@njit(cache=True)
def _box_row_ok(bx, j):  # pragma: no cover - jitted
    """``Obstacles.sanitized``'s test of box row j: finite (velocity included), half extents >= 0, ``R^T R = I`` to
    ``ROTATION_TOLERANCE`` and ``det R > 0``."""
    for k in range(BOX_WIDTH):
        if not math.isfinite(bx[j, k]):
            return False
    if bx[j, BOX_HALF] < 0.0 or bx[j, BOX_HALF + 1] < 0.0 or bx[j, BOX_HALF + 2] < 0.0:
        return False
    for a in range(3):
        for b in range(3):
            g = _rot(bx, j, 0, a) * _rot(bx, j, 0, b) + _rot(bx, j, 1, a) * _rot(bx, j, 1, b)
            g += _rot(bx, j, 2, a) * _rot(bx, j, 2, b)
            if abs(g - (1.0 if a == b else 0.0)) > ROTATION_TOLERANCE:
                return False
    r0 = _rot(bx, j, 0, 0) * (_rot(bx, j, 1, 1) * _rot(bx, j, 2, 2) - _rot(bx, j, 1, 2) * _rot(bx, j, 2, 1))
    r1 = _rot(bx, j, 0, 1) * (_rot(bx, j, 1, 0) * _rot(bx, j, 2, 2) - _rot(bx, j, 1, 2) * _rot(bx, j, 2, 0))
    r2 = _rot(bx, j, 0, 2) * (_rot(bx, j, 1, 0) * _rot(bx, j, 2, 1) - _rot(bx, j, 1, 1) * _rot(bx, j, 2, 0))
    return r0 - r1 + r2 > 0.0


@njit(cache=True)
def _box_pair(A, B, i, bx, j):  # pragma: no cover - jitted
    """Capsule axis i against box row j: ``(t, sdf of the axis point [m], world normal)`` (docs/algorithm.md §6.1).

    The axis goes to the box frame (``x_box = Rᵀ (x - c)``), :func:`segment_box_witness` finds its exact
    minimum there, and the normal comes back as ``R n_box``: ``∇_P sdf`` at the witness, so ``∂d/∂q = nᵀ J_P``
    as for a sphere (the box does not move with q).
    """
    dx, dy, dz = A[i, 0] - bx[j, 0], A[i, 1] - bx[j, 1], A[i, 2] - bx[j, 2]
    ex, ey, ez = B[i, 0] - A[i, 0], B[i, 1] - A[i, 1], B[i, 2] - A[i, 2]
    r00, r01, r02 = bx[j, 3], bx[j, 4], bx[j, 5]
    r10, r11, r12 = bx[j, 6], bx[j, 7], bx[j, 8]
    r20, r21, r22 = bx[j, 9], bx[j, 10], bx[j, 11]
    ax, ay, az = r00 * dx + r10 * dy + r20 * dz, r01 * dx + r11 * dy + r21 * dz, r02 * dx + r12 * dy + r22 * dz
    ux, uy, uz = r00 * ex + r10 * ey + r20 * ez, r01 * ex + r11 * ey + r21 * ez, r02 * ex + r12 * ey + r22 * ez
    t, f, lx, ly, lz = segment_box_witness(ax, ay, az, ux, uy, uz, bx[j, 12], bx[j, 13], bx[j, 14])
    nx = r00 * lx + r01 * ly + r02 * lz
    ny = r10 * lx + r11 * ly + r12 * lz
    nz = r20 * lx + r21 * ly + r22 * lz
    return t, f, nx, ny, nz
