"""Batched signed distances between capsules and spheres, planes and capsules (docs/algorithm.md §6.1).

Every function takes C capsules (segments ``A[i] -> B[i]`` of radius ``radius[i]``) and N obstacles and
returns all C x N pairs at once from one numba kernel (no Python loop over pairs). The signed distance
is the surface-to-surface distance: positive when apart, zero at contact, negative in penetration (then
it is minus the penetration depth along the normal of the axis-to-axis closest points).

Degenerate cases (docs/algorithm.md §6.1) give finite answers: a sphere centre on the capsule axis or intersecting
axes (the normal is undefined, ``delta < 1e-9 m``) take ``prev_normals`` when given, else a unit vector
perpendicular to the axis/axes; zero-length segments are points; parallel segments use the midpoint of
their overlap; a segment parallel to a plane uses its midpoint as witness.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.errors import ShapeError
from pliant.geometry.segment import (
    NORMAL_EPS,
    fallback_normal,
    point_segment_t,
    segment_segment_st,
)

#: Two endpoint heights closer than this [m] count as a tie for the capsule-plane witness (docs/algorithm.md §6.1).
PLANE_TIE_EPS = 1e-9


@dataclass(frozen=True, slots=True)
class PairDistances:
    """Signed distances and witness points of every capsule-obstacle pair.

    Attributes:
        distance: Signed surface distance [m], shape (C, N).
        point_capsule: Witness point on the capsule surface ``P - r n`` [m], shape (C, N, 3).
        point_obstacle: Witness point on the obstacle surface [m], shape (C, N, 3).
        normal: Unit normal from the obstacle towards the capsule, shape (C, N, 3); ``d(distance)/dP = n``.
        t: Axis parameter of the capsule witness ``P = A + t (B - A)``, in [0, 1], shape (C, N).
        s: Axis parameter on the obstacle (capsule obstacles; 0 otherwise), shape (C, N).
    """

    distance: FloatArray
    point_capsule: FloatArray
    point_obstacle: FloatArray
    normal: FloatArray
    t: FloatArray
    s: FloatArray


@njit(cache=True)
def capsule_sphere_witness(ax, ay, az, bx, by, bz, cx, cy, cz, px, py, pz):  # pragma: no cover - jitted
    """Closest axis point of segment AB to the centre c: ``(t, delta, nx, ny, nz)`` (docs/algorithm.md §6.1).

    ``t`` is the axis parameter of ``P = A + t (B - A)``, ``delta = ||P - c||`` [m] and ``n`` the unit normal
    ``(P - c) / delta`` from the centre towards the axis; where ``delta < NORMAL_EPS`` (centre on the axis) the
    normal is :func:`~pliant.geometry.segment.fallback_normal` of the previous normal ``p`` (zero: none).
    """
    ux, uy, uz = bx - ax, by - ay, bz - az
    t = point_segment_t(ax, ay, az, bx, by, bz, cx, cy, cz)
    vx, vy, vz = ax + t * ux - cx, ay + t * uy - cy, az + t * uz - cz
    delta = math.sqrt(vx * vx + vy * vy + vz * vz)
    if delta < NORMAL_EPS:
        nx, ny, nz = fallback_normal(px, py, pz, ux, uy, uz, 0.0, 0.0, 0.0)
    else:
        nx, ny, nz = vx / delta, vy / delta, vz / delta
    return t, delta, nx, ny, nz


@njit(cache=True)
def capsule_plane_witness(ax, ay, az, bx, by, bz, ox, oy, oz, nx, ny, nz):  # pragma: no cover - jitted
    """Lowest axis point of segment AB above the plane through o with unit normal n: ``(t, h)``.

    ``h = min(s(A), s(B))`` with ``s(X) = nᵀ(X - o)`` [m] is the signed height of the witness ``A + t (B - A)``;
    ``t`` is the lower endpoint (0 or 1), or 0.5 when the heights tie to ``PLANE_TIE_EPS`` (docs/algorithm.md §6.1).
    """
    sa = nx * (ax - ox) + ny * (ay - oy) + nz * (az - oz)
    sb = nx * (bx - ox) + ny * (by - oy) + nz * (bz - oz)
    if abs(sa - sb) < PLANE_TIE_EPS:
        t = 0.5
    elif sa < sb:
        t = 0.0
    else:
        t = 1.0
    return t, min(sa, sb)


@njit(cache=True)
def capsule_capsule_witness(
    a1x, a1y, a1z, b1x, b1y, b1z, a2x, a2y, a2z, b2x, b2y, b2z, px, py, pz
):  # pragma: no cover - jitted
    """Closest points of the axes A1B1 and A2B2: ``(s, t, delta, nx, ny, nz)`` (docs/algorithm.md §6.1).

    ``s`` and ``t`` are the axis parameters on segment 1 and 2, ``delta = ||P1 - P2||`` [m] and ``n`` the unit
    normal from axis 2 towards axis 1; where ``delta < NORMAL_EPS`` (intersecting axes) the normal is
    :func:`~pliant.geometry.segment.fallback_normal` of the previous normal ``p`` (zero: none).
    """
    ux, uy, uz = b1x - a1x, b1y - a1y, b1z - a1z
    vx, vy, vz = b2x - a2x, b2y - a2y, b2z - a2z
    s, t = segment_segment_st(a1x, a1y, a1z, b1x, b1y, b1z, a2x, a2y, a2z, b2x, b2y, b2z)
    wx = a1x + s * ux - (a2x + t * vx)
    wy = a1y + s * uy - (a2y + t * vy)
    wz = a1z + s * uz - (a2z + t * vz)
    delta = math.sqrt(wx * wx + wy * wy + wz * wz)
    if delta < NORMAL_EPS:
        nx, ny, nz = fallback_normal(px, py, pz, ux, uy, uz, vx, vy, vz)
    else:
        nx, ny, nz = wx / delta, wy / delta, wz / delta
    return s, t, delta, nx, ny, nz


@njit(cache=True)
def _capsule_sphere_kernel(A, B, r, c, ro, prev, d, pa, pb, nrm, tt):  # pragma: no cover - jitted
    for i in range(A.shape[0]):
        ax, ay, az = A[i, 0], A[i, 1], A[i, 2]
        ux, uy, uz = B[i, 0] - ax, B[i, 1] - ay, B[i, 2] - az
        for j in range(c.shape[0]):
            t, delta, nx, ny, nz = capsule_sphere_witness(
                ax, ay, az, B[i, 0], B[i, 1], B[i, 2], c[j, 0], c[j, 1], c[j, 2],
                prev[i, j, 0], prev[i, j, 1], prev[i, j, 2],
            )  # fmt: skip
            px, py, pz = ax + t * ux, ay + t * uy, az + t * uz
            d[i, j] = delta - r[i] - ro[j]
            pa[i, j, 0], pa[i, j, 1], pa[i, j, 2] = px - r[i] * nx, py - r[i] * ny, pz - r[i] * nz
            pb[i, j, 0] = c[j, 0] + ro[j] * nx
            pb[i, j, 1] = c[j, 1] + ro[j] * ny
            pb[i, j, 2] = c[j, 2] + ro[j] * nz
            nrm[i, j, 0], nrm[i, j, 1], nrm[i, j, 2] = nx, ny, nz
            tt[i, j] = t


@njit(cache=True)
def _capsule_plane_kernel(A, B, r, p0, npl, d, pa, pb, nrm, tt):  # pragma: no cover - jitted
    for j in range(p0.shape[0]):
        k = 1.0 / math.sqrt(npl[j, 0] ** 2 + npl[j, 1] ** 2 + npl[j, 2] ** 2)
        nx, ny, nz = npl[j, 0] * k, npl[j, 1] * k, npl[j, 2] * k
        for i in range(A.shape[0]):
            t, h = capsule_plane_witness(
                A[i, 0], A[i, 1], A[i, 2], B[i, 0], B[i, 1], B[i, 2], p0[j, 0], p0[j, 1], p0[j, 2], nx, ny, nz
            )
            px = A[i, 0] + t * (B[i, 0] - A[i, 0])
            py = A[i, 1] + t * (B[i, 1] - A[i, 1])
            pz = A[i, 2] + t * (B[i, 2] - A[i, 2])
            d[i, j] = h - r[i]
            pa[i, j, 0], pa[i, j, 1], pa[i, j, 2] = px - r[i] * nx, py - r[i] * ny, pz - r[i] * nz
            pb[i, j, 0], pb[i, j, 1], pb[i, j, 2] = px - h * nx, py - h * ny, pz - h * nz
            nrm[i, j, 0], nrm[i, j, 1], nrm[i, j, 2] = nx, ny, nz
            tt[i, j] = t


@njit(cache=True)
def _capsule_capsule_kernel(A1, B1, r1, A2, B2, r2, prev, d, pa, pb, nrm, tt, ss):  # pragma: no cover
    for i in range(A1.shape[0]):
        ux, uy, uz = B1[i, 0] - A1[i, 0], B1[i, 1] - A1[i, 1], B1[i, 2] - A1[i, 2]
        for j in range(A2.shape[0]):
            vx, vy, vz = B2[j, 0] - A2[j, 0], B2[j, 1] - A2[j, 1], B2[j, 2] - A2[j, 2]
            s, t, delta, nx, ny, nz = capsule_capsule_witness(
                A1[i, 0], A1[i, 1], A1[i, 2], B1[i, 0], B1[i, 1], B1[i, 2],
                A2[j, 0], A2[j, 1], A2[j, 2], B2[j, 0], B2[j, 1], B2[j, 2],
                prev[i, j, 0], prev[i, j, 1], prev[i, j, 2],
            )  # fmt: skip
            p1x, p1y, p1z = A1[i, 0] + s * ux, A1[i, 1] + s * uy, A1[i, 2] + s * uz
            p2x, p2y, p2z = A2[j, 0] + t * vx, A2[j, 1] + t * vy, A2[j, 2] + t * vz
            d[i, j] = delta - r1[i] - r2[j]
            pa[i, j, 0], pa[i, j, 1], pa[i, j, 2] = p1x - r1[i] * nx, p1y - r1[i] * ny, p1z - r1[i] * nz
            pb[i, j, 0], pb[i, j, 1], pb[i, j, 2] = p2x + r2[j] * nx, p2y + r2[j] * ny, p2z + r2[j] * nz
            nrm[i, j, 0], nrm[i, j, 1], nrm[i, j, 2] = nx, ny, nz
            tt[i, j] = s
            ss[i, j] = t


def _capsules(A: ArrayLike, B: ArrayLike, radius: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    a = np.ascontiguousarray(as_array(A, (None, 3), "A"))
    b = np.ascontiguousarray(as_array(B, (a.shape[0], 3), "B"))
    r = np.ascontiguousarray(as_array(radius, (a.shape[0],), "radius"))
    return a, b, r


def _outputs(c: int, n: int) -> tuple[FloatArray, ...]:
    return np.empty((c, n)), np.empty((c, n, 3)), np.empty((c, n, 3)), np.empty((c, n, 3)), np.empty((c, n))


def _prev(prev_normals: ArrayLike | None, c: int, n: int) -> FloatArray:
    if prev_normals is None:
        return np.zeros((c, n, 3))
    return np.ascontiguousarray(as_array(prev_normals, (c, n, 3), "prev_normals"))


def capsule_sphere(
    A: ArrayLike,
    B: ArrayLike,
    radius: ArrayLike,
    centers: ArrayLike,
    sphere_radii: ArrayLike,
    prev_normals: ArrayLike | None = None,
) -> PairDistances:
    """Capsule-sphere signed distances, docs/algorithm.md §6.1 (``d = ||P - c|| - r - r_o``).

    Args:
        A: Capsule first endpoints [m], shape (C, 3).
        B: Capsule second endpoints [m], shape (C, 3).
        radius: Capsule radii [m], shape (C,).
        centers: Sphere centres [m], shape (N, 3).
        sphere_radii: Sphere radii [m], shape (N,).
        prev_normals: Last tick's normals, used only where the centre lies on the axis, shape (C, N, 3).

    Returns:
        All C x N pairs (``s`` is zero).
    """
    a, b, r = _capsules(A, B, radius)
    c = np.ascontiguousarray(as_array(centers, (None, 3), "centers"))
    ro = np.ascontiguousarray(as_array(sphere_radii, (c.shape[0],), "sphere_radii"))
    d, pa, pb, nrm, t = _outputs(a.shape[0], c.shape[0])
    _capsule_sphere_kernel(a, b, r, c, ro, _prev(prev_normals, a.shape[0], c.shape[0]), d, pa, pb, nrm, t)
    return PairDistances(d, pa, pb, nrm, t, np.zeros_like(t))


def capsule_plane(
    A: ArrayLike, B: ArrayLike, radius: ArrayLike, points: ArrayLike, normals: ArrayLike
) -> PairDistances:
    """Capsule-plane signed distances, docs/algorithm.md §6.1 (``d = min(s(A), s(B)) - r``, infinite planes).

    Args:
        A: Capsule first endpoints [m], shape (C, 3).
        B: Capsule second endpoints [m], shape (C, 3).
        radius: Capsule radii [m], shape (C,).
        points: A point on each plane [m], shape (P, 3).
        normals: Plane normals pointing into free space (normalised here), shape (P, 3).

    Returns:
        All C x P pairs; the witness is the lower endpoint (the midpoint when both are level).

    Raises:
        ShapeError: a normal has (near) zero length.
    """
    a, b, r = _capsules(A, B, radius)
    p0 = np.ascontiguousarray(as_array(points, (None, 3), "points"))
    npl = np.ascontiguousarray(as_array(normals, (p0.shape[0], 3), "normals"))
    if p0.shape[0] and np.min(np.linalg.norm(npl, axis=1)) <= 1e-9:
        raise ShapeError("normals: expected non-zero plane normals, got a (near) zero vector")
    d, pa, pb, nrm, t = _outputs(a.shape[0], p0.shape[0])
    _capsule_plane_kernel(a, b, r, p0, npl, d, pa, pb, nrm, t)
    return PairDistances(d, pa, pb, nrm, t, np.zeros_like(t))


def capsule_capsule(
    A1: ArrayLike,
    B1: ArrayLike,
    radius1: ArrayLike,
    A2: ArrayLike,
    B2: ArrayLike,
    radius2: ArrayLike,
    prev_normals: ArrayLike | None = None,
) -> PairDistances:
    """Capsule-capsule signed distances, docs/algorithm.md §6.1 (robot link vs human limb or vs another link).

    Args:
        A1: First capsules' first endpoints [m], shape (C, 3).
        B1: First capsules' second endpoints [m], shape (C, 3).
        radius1: First capsules' radii [m], shape (C,).
        A2: Obstacle capsules' first endpoints [m], shape (K, 3).
        B2: Obstacle capsules' second endpoints [m], shape (K, 3).
        radius2: Obstacle capsules' radii [m], shape (K,).
        prev_normals: Last tick's normals, used only where the axes intersect, shape (C, K, 3).

    Returns:
        All C x K pairs; ``t`` is the parameter on capsule 1, ``s`` the one on capsule 2.
    """
    a1, b1, r1 = _capsules(A1, B1, radius1)
    a2, b2, r2 = _capsules(A2, B2, radius2)
    d, pa, pb, nrm, t = _outputs(a1.shape[0], a2.shape[0])
    s = np.empty_like(t)
    prev = _prev(prev_normals, a1.shape[0], a2.shape[0])
    _capsule_capsule_kernel(a1, b1, r1, a2, b2, r2, prev, d, pa, pb, nrm, t, s)
    return PairDistances(d, pa, pb, nrm, t, s)


def capsule_sphere_distance_unchecked(
    A: FloatArray, B: FloatArray, radius: FloatArray, centers: FloatArray, sphere_radii: FloatArray
) -> FloatArray:
    """Signed distances (C, N) only, for trusted float64 inputs of consistent shapes (no validation).

    For per-tick recordings (true clearance in the simulator), where the validated
    :func:`capsule_sphere` would cost more than the kernel itself.
    """
    c, n = A.shape[0], centers.shape[0]
    d, pa, pb, nrm, t = _outputs(c, n)
    _capsule_sphere_kernel(A, B, radius, centers, sphere_radii, np.zeros((c, n, 3)), d, pa, pb, nrm, t)
    return d
