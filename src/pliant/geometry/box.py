"""Batched signed distances between capsules and oriented boxes (docs/algorithm.md §6.1; a table, a fixture, a chassis).

The signed distance field of a box is convex, so along a capsule's axis ``f(t) = sdf_box(A + t (B - A))`` is a
convex function of ``t ∈ [0, 1]``: a golden-section search finds its minimum to round-off (no case analysis of
faces, edges and corners), and the capsule distance is ``min f − r``. Inside the box ``sdf`` is minus the depth
below the nearest face, so a penetrating capsule gets minus its deepest axis point's depth, minus ``r``.

Degenerate cases give finite, deterministic answers: a segment parallel to a face has a flat minimum (equal
values shrink the bracket from both sides, so the witness is the middle of the flat stretch); a zero-length
segment is a point; an axis point exactly at the box centre takes the nearest face (the smallest half extent,
the lower axis on ties), on its + side.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from pliant._validate import as_array
from pliant.errors import ShapeError
from pliant.geometry.distances import PairDistances, _capsules, _outputs

#: Golden-section iterations: the bracket shrinks by 0.618 each, 80 iterations reach below 1e-16 of the axis.
_GOLDEN_ITERATIONS = 80
_INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0


@njit(cache=True)
def _box_sdf(px, py, pz, hx, hy, hz):  # pragma: no cover - jitted
    """Signed distance of a box-frame point to the box ``|x| <= h`` (negative inside)."""
    qx, qy, qz = abs(px) - hx, abs(py) - hy, abs(pz) - hz
    ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
    return math.sqrt(ox * ox + oy * oy + oz * oz) + min(max(qx, max(qy, qz)), 0.0)


@njit(cache=True, inline="always")
def _axis_sdf_s(t, ax, ay, az, ux, uy, uz, hx, hy, hz):  # pragma: no cover - jitted
    return _box_sdf(ax + t * ux, ay + t * uy, az + t * uz, hx, hy, hz)


@njit(cache=True)
def _golden_bracket(lo, hi, ax, ay, az, ux, uy, uz, hx, hy, hz):  # pragma: no cover - jitted
    """argmin and min of the convex axis sdf on [lo, hi] by golden section (``_GOLDEN_ITERATIONS`` steps)."""
    x1, x2 = hi - _INV_PHI * (hi - lo), lo + _INV_PHI * (hi - lo)
    f1 = _axis_sdf_s(x1, ax, ay, az, ux, uy, uz, hx, hy, hz)
    f2 = _axis_sdf_s(x2, ax, ay, az, ux, uy, uz, hx, hy, hz)
    for _ in range(_GOLDEN_ITERATIONS):
        if f1 == f2:  # a flat stretch (parallel to a face): the minimum lies between, so keep the middle
            lo, hi = x1, x2
            x1, x2 = hi - _INV_PHI * (hi - lo), lo + _INV_PHI * (hi - lo)
            f1 = _axis_sdf_s(x1, ax, ay, az, ux, uy, uz, hx, hy, hz)
            f2 = _axis_sdf_s(x2, ax, ay, az, ux, uy, uz, hx, hy, hz)
        elif f1 < f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - _INV_PHI * (hi - lo)
            f1 = _axis_sdf_s(x1, ax, ay, az, ux, uy, uz, hx, hy, hz)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + _INV_PHI * (hi - lo)
            f2 = _axis_sdf_s(x2, ax, ay, az, ux, uy, uz, hx, hy, hz)
    return (x1, f1) if f1 <= f2 else (x2, f2)


@njit(cache=True)
def _min_on_axis(a, u, h):  # pragma: no cover - jitted
    """argmin over [0, 1] of the convex sdf along the axis (golden section, then the ends)."""
    ax, ay, az, ux, uy, uz, hx, hy, hz = a[0], a[1], a[2], u[0], u[1], u[2], h[0], h[1], h[2]
    best_t, best_f = _golden_bracket(0.0, 1.0, ax, ay, az, ux, uy, uz, hx, hy, hz)
    for t_end in (0.0, 1.0):  # the search never evaluates the ends exactly
        f_end = _axis_sdf_s(t_end, ax, ay, az, ux, uy, uz, hx, hy, hz)
        if f_end < best_f:
            best_t, best_f = t_end, f_end
    return best_t, best_f


@njit(cache=True)
def _capsule_box_kernel(A, B, r, centers, rot, half, d, pa, pb, nrm, tt):  # pragma: no cover - jitted
    a = np.empty(3)
    u = np.empty(3)
    p = np.empty(3)
    c = np.empty(3)
    n_loc = np.empty(3)
    for j in range(centers.shape[0]):
        h = half[j]
        R = rot[j]
        for i in range(A.shape[0]):
            for k in range(3):  # box frame: x_local = R^T (x - center)
                a[k] = 0.0
                u[k] = 0.0
                for m in range(3):
                    a[k] += R[m, k] * (A[i, m] - centers[j, m])
                    u[k] += R[m, k] * (B[i, m] - A[i, m])
            t, f = _min_on_axis(a, u, h)
            for k in range(3):
                p[k] = a[k] + t * u[k]
            if f > 0.0:  # outside: the clamped point is the closest on the surface
                for k in range(3):
                    c[k] = min(max(p[k], -h[k]), h[k])
                    n_loc[k] = (p[k] - c[k]) / f
            else:  # inside or on the surface: the nearest face
                best_k, best_q = 0, -math.inf
                for k in range(3):
                    q = abs(p[k]) - h[k]
                    if q > best_q:
                        best_k, best_q = k, q
                sign = 1.0 if p[best_k] >= 0.0 else -1.0
                for k in range(3):
                    c[k] = p[k]
                    n_loc[k] = 0.0
                c[best_k] = sign * h[best_k]
                n_loc[best_k] = sign
            d[i, j] = f - r[i]
            tt[i, j] = t
            for k in range(3):
                nw = R[k, 0] * n_loc[0] + R[k, 1] * n_loc[1] + R[k, 2] * n_loc[2]
                cw = centers[j, k] + R[k, 0] * c[0] + R[k, 1] * c[1] + R[k, 2] * c[2]
                nrm[i, j, k] = nw
                pb[i, j, k] = cw
                pa[i, j, k] = A[i, k] + t * (B[i, k] - A[i, k]) - r[i] * nw


@njit(cache=True)
def segment_box_witness(ax, ay, az, ux, uy, uz, hx, hy, hz):  # pragma: no cover - jitted
    """Minimum of the box sdf along the axis ``a + t u``, t ∈ [0, 1], all in the box frame.

    The sdf along the axis is convex: a golden section over [0, 1] (flat stretches keep their middle), then the
    ends, as :func:`capsule_box` does; f is exact to round-off, t to ~1e-8 where f is flat (docs/decisions.md:
    why not the closed form over the sdf's breakpoints).

    Returns:
        ``(t, f, nx, ny, nz)``: the axis parameter, the signed distance ``f`` of the axis point (negative inside),
        and the unit normal of the box surface there, box frame (outside: from the closest surface point
        towards the axis point, the sdf's gradient; inside: the nearest face's normal, lower axis on ties).
    """
    best_t, best_f = _golden_bracket(0.0, 1.0, ax, ay, az, ux, uy, uz, hx, hy, hz)
    for t_end in (1.0, 0.0):  # the search never evaluates the ends exactly
        f_end = _axis_sdf_s(t_end, ax, ay, az, ux, uy, uz, hx, hy, hz)
        if f_end <= best_f:  # ties go to an end, t = 0 last: a point capsule (u = 0) gets t = 0
            best_t, best_f = t_end, f_end
    px, py, pz = ax + best_t * ux, ay + best_t * uy, az + best_t * uz
    if best_f > 0.0:
        inv = 1.0 / best_f
        nx = (px - min(max(px, -hx), hx)) * inv
        ny = (py - min(max(py, -hy), hy)) * inv
        nz = (pz - min(max(pz, -hz), hz)) * inv
        return best_t, best_f, nx, ny, nz
    qx, qy, qz = abs(px) - hx, abs(py) - hy, abs(pz) - hz
    if qx >= qy and qx >= qz:
        return best_t, best_f, (1.0 if px >= 0.0 else -1.0), 0.0, 0.0
    if qy >= qz:
        return best_t, best_f, 0.0, (1.0 if py >= 0.0 else -1.0), 0.0
    return best_t, best_f, 0.0, 0.0, (1.0 if pz >= 0.0 else -1.0)


def capsule_box(
    A: ArrayLike,
    B: ArrayLike,
    radius: ArrayLike,
    centers: ArrayLike,
    rotations: ArrayLike,
    half_extents: ArrayLike,
) -> PairDistances:
    """Capsule–oriented-box signed distances: ``d = min_t sdf_box(A + t (B − A)) − r``.

    Args:
        A: Capsule first endpoints [m], shape (C, 3).
        B: Capsule second endpoints [m], shape (C, 3).
        radius: Capsule radii [m], shape (C,).
        centers: Box centres [m], shape (N, 3).
        rotations: Box orientations, world-from-box rotation matrices, shape (N, 3, 3).
        half_extents: Half side lengths along the box axes [m], shape (N, 3), all >= 0.

    Returns:
        All C x N pairs: the witness on the box surface, the normal from the box towards the capsule
        (``d(distance)/dP = n`` away from the flat and kinked cases), ``t`` on the capsule axis (``s`` is zero).

    Raises:
        ShapeError: wrong shapes, a rotation that is not orthonormal with det +1 (to 1e-6), or negative extents.
        NonFiniteError: NaN or inf anywhere.
    """
    a, b, r = _capsules(A, B, radius)
    c = np.ascontiguousarray(as_array(centers, (None, 3), "centers"))
    n = c.shape[0]
    rot = np.ascontiguousarray(as_array(rotations, (n, 3, 3), "rotations"))
    half = np.ascontiguousarray(as_array(half_extents, (n, 3), "half_extents"))
    if n and np.any(half < 0.0):
        raise ShapeError(f"half_extents: expected values >= 0 [m], got {half[np.any(half < 0.0, axis=1)][0]}")
    if n:
        gram_err = np.abs(np.einsum("nki,nkj->nij", rot, rot) - np.eye(3)).max()
        if gram_err > 1e-6 or np.any(np.linalg.det(rot) < 0.0):
            raise ShapeError(f"rotations: expected proper rotation matrices (R^T R = I, det +1), error {gram_err:.2e}")
    d, pa, pb, nrm, t = _outputs(a.shape[0], n)
    _capsule_box_kernel(a, b, r, c, rot, half, d, pa, pb, nrm, t)
    return PairDistances(d, pa, pb, nrm, t, np.zeros_like(t))
