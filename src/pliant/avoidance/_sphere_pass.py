"""The sphere rows of the avoidance kernel as data-parallel loops (many spheres: issue 15's 1000-sphere cell).

The scalar pass of :func:`~pliant.avoidance._kernels.avoidance_kernel` takes one (obstacle, capsule) pair at a time:
a division for the axis parameter, a square root, the normal's divisions and the barrier term, with a branch per
pair (skip or not) that the processor cannot predict when half the pairs are in the influence zone: ~20 ns per
pair. Here the same arithmetic runs in loops the compiler turns into SIMD code (~5 ns per pair on AVX2):

1. :func:`pack_spheres` copies the sphere rows into a structure of arrays (one row per coordinate) and counts the
   invalid ones (``Obstacles.sanitized``'s rules, as the scalar pass);
2. per robot capsule, one branch-free loop over the spheres computes the witness (axis parameter t, distance d,
   unit normal n) and sums S' and the gradient weights with selects instead of branches (eqs. 11-13);
3. scalar loops only where needed: the closest pair (the scalar pass's tie rule), and the rare pairs whose witness
   points coincide (their normal comes from the normal memory: :func:`~pliant.geometry.segment.fallback_normal`).

The normal memory of sphere pairs lives in the scratch array here (by sphere row and capsule, as the scalar pass's
``prev_normals``, which this pass leaves alone), in two copies that take turns: a tick writes every pair's normal
into one (stores under a condition would keep the loop scalar) and reads the coincident pairs' last normal from the
other. So the memory holds each pair's last normal also outside the influence zone (the scalar pass keeps the last
one inside it). A tick that falls back to the scalar pass reads the scalar pass's own memory, which this pass does
not keep up to date. An invalid row keeps its index (it is moved far away and its memory carried over), so every
sphere keeps its memory.

The sums are taken in another order than the scalar pass's, so the results agree with it to round-off (~1e-15
relative; tests/avoidance/test_sphere_pass.py), not bit for bit, except where round-off decides a discrete choice: a
pair at the influence distance to ~1e-16 m is in the zone in one pass and out in the other (the hard saturation's
gradient jumps there), and two spheres within ~1e-16 m of the same distance may swap as the closest pair. The kernel
therefore uses this pass only from :data:`MIN_SPHERES` spheres on, which no shipped scenario reaches, and only with
the hard saturation and without the pair table. A finite value beyond :data:`MAX_COORDINATE` (where the scalar
geometry rescales to avoid overflow) sends the tick to the scalar pass.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pliant._types import FloatArray
from pliant.geometry.segment import LENGTH_EPS, NORMAL_EPS, fallback_normal

#: LLVM fast-math flags without 'nnan'/'ninf' (the row checks test isfinite).
_FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
#: From this many sphere rows on the kernel uses this pass (fewer: the scalar pass; docs/decisions.md says why 20).
MIN_SPHERES = 20
#: Largest |coordinate| [m] (and radius, speed) the pass takes; beyond it the scalar pass with its rescaling runs.
MAX_COORDINATE = 1e6
#: Rows of the scratch array before the per-capsule rows: x, y, z, r, vx, vy, vz, then a row whose first value
#: says which of the two normal memories this tick writes (0 or 1; the other one holds last tick's normals).
_HEAD = 8
#: Rows per capsule: d, t, coincident (1.0: the witness points coincide), then two normal memories (nx, ny, nz).
_PER_CAPSULE = 9
#: Where an invalid row is put, with radius -1 (its terms are zero there, and it is never the closest of a valid
#: row) [m].
_FAR = 1e9


def scratch_rows(capsules: int) -> int:
    """Rows of the scratch array (``Workspace.sphere_scratch``, shape (rows, spheres)) for ``capsules`` capsules."""
    return _HEAD + _PER_CAPSULE * capsules


def new_scratch(capsules: int, spheres: int) -> FloatArray:
    """A scratch array for this pass, or an empty one below :data:`MIN_SPHERES` spheres (the pass is not used)."""
    return np.zeros((scratch_rows(capsules), spheres if spheres >= MIN_SPHERES else 0))


@njit(cache=True)
def accumulate_weights(acc, c, t, nx, ny, nz, coef):  # pragma: no cover - jitted
    """Accumulate coef * n into the J_A (row 2c) and J_B (row 2c+1) weights of capsule c, at axis parameter t (both
    passes' per-pair step of the gradient, docs/algorithm.md §6.4)."""
    u = coef * (1.0 - t)
    v = coef * t
    acc[2 * c, 0] += u * nx
    acc[2 * c, 1] += u * ny
    acc[2 * c, 2] += u * nz
    acc[2 * c + 1, 0] += v * nx
    acc[2 * c + 1, 1] += v * ny
    acc[2 * c + 1, 2] += v * nz


@njit(cache=True, fastmath=False)  # explicit: a callee without flags inherits the kernel's, which fold isfinite
def _value_code(v):  # pragma: no cover - jitted
    """0: a finite value within :data:`MAX_COORDINATE`; 1: not finite; 2: finite beyond it."""
    if not math.isfinite(v):
        return 1
    return 2 if abs(v) > MAX_COORDINATE else 0


@njit(cache=True, fastmath=False)  # (see _value_code: compiled inside the kernel it would inherit its fast-math)
def pack_spheres(sc, sr, sv, scr):  # pragma: no cover - jitted
    """Copy the sphere rows into ``scr``'s head rows, an invalid row (a non-finite value or a negative radius:
    ``Obstacles.sanitized``'s rules) as a point :data:`_FAR` away with radius -1 (the mark :func:`sphere_pass`
    keeps its memory by); returns (valid rows, invalid rows), or (-1, 0) when a finite value exceeds
    :data:`MAX_COORDINATE` (the caller runs the scalar pass instead). Rows keep their index, so the normal memory
    stays with its sphere."""
    nv, dropped = 0, 0
    for j in range(sc.shape[0]):
        x, y, z, r = sc[j, 0], sc[j, 1], sc[j, 2], sr[j]
        vx, vy, vz = sv[j, 0], sv[j, 1], sv[j, 2]
        code = 0
        for v in (x, y, z, r, vx, vy, vz):
            code = max(code, _value_code(v))
        if code == 1 or r < 0.0:
            dropped += 1
            x, y, z, r, vx, vy, vz = _FAR, _FAR, _FAR, -1.0, 0.0, 0.0, 0.0
        elif code == 2:
            return -1, 0
        else:
            nv += 1
        scr[0, j], scr[1, j], scr[2, j], scr[3, j], scr[4, j], scr[5, j], scr[6, j] = x, y, z, r, vx, vy, vz
    return nv, dropped


@njit(cache=True, fastmath=_FASTMATH, error_model="numpy")  # numpy: no zero-division branch, so it vectorises
def _capsule_block(scr, i, mem, ax, ay, az, ux, uy, uz, ri, pscale, rho, d_min, coef0):  # pragma: no cover - jitted
    """Step 2 for capsule i (axis A + t u, radius ri): writes d, t, the coincident flag and the unit normal (zero
    where the witness points coincide) of every sphere into its rows (the normals into memory ``mem``); returns
    (Σ (1/d̃ - 1/ρ), Σ coef (1-t) n, Σ coef t n, Σ coef nᵀv, coincident pairs) with ``coef = coef0 (∂d̃/∂d')/d̃²``,
    zero outside the zone (every store unconditional and no minimum here: either keeps the loop scalar)."""
    ll = ux * ux + uy * uy + uz * uz
    inv_ll = 1.0 / ll if ll > LENGTH_EPS else 0.0
    inv_rho = 1.0 / rho
    base = _HEAD + _PER_CAPSULE * i
    X, Y, Z, R = scr[0], scr[1], scr[2], scr[3]
    VX, VY, VZ = scr[4], scr[5], scr[6]
    D, T, F = scr[base], scr[base + 1], scr[base + 2]
    at = base + 3 + 3 * mem
    NX, NY, NZ = scr[at], scr[at + 1], scr[at + 2]
    s = a0x = a0y = a0z = a1x = a1y = a1z = tv = 0.0
    coincident = 0.0
    for k in range(X.shape[0]):
        cx, cy, cz = X[k] - ax, Y[k] - ay, Z[k] - az
        t = (cx * ux + cy * uy + cz * uz) * inv_ll
        t = min(max(t, 0.0), 1.0)
        wx, wy, wz = t * ux - cx, t * uy - cy, t * uz - cz
        delta = math.sqrt(wx * wx + wy * wy + wz * wz)
        d = delta - ri - R[k]
        dp = d * pscale
        inside = dp < rho
        apart = delta >= NORMAL_EPS
        rdt = 1.0 / max(dp, d_min)
        rd = 1.0 / delta if apart else 0.0
        nx, ny, nz = wx * rd, wy * rd, wz * rd
        s += rdt - inv_rho if inside else 0.0
        coef = coef0 * rdt * rdt if inside else 0.0
        cu, ct = coef * (1.0 - t), coef * t
        a0x += cu * nx
        a0y += cu * ny
        a0z += cu * nz
        a1x += ct * nx
        a1y += ct * ny
        a1z += ct * nz
        tv += coef * (nx * VX[k] + ny * VY[k] + nz * VZ[k])
        flag = 0.0 if apart else 1.0
        coincident += flag
        D[k], T[k], F[k], NX[k], NY[k], NZ[k] = d, t, flag, nx, ny, nz
    return s, a0x, a0y, a0z, a1x, a1y, a1z, tv, coincident


@njit(cache=True, fastmath=True)
def _min(x):  # pragma: no cover - jitted
    """min(x) of finite values (all fast-math flags: a vectorised reduction)."""
    m = math.inf
    for k in range(x.shape[0]):
        m = min(m, x[k])
    return m


@njit(cache=True)
def _coincident(scr, i, mem, ux, uy, uz, rho, d_min, pscale, coef0, acc):  # pragma: no cover - jitted
    """Step 3 for capsule i: the pairs whose witness points coincide. In the zone their normal comes from
    :func:`fallback_normal` (last tick's normal, else a perpendicular) and their terms are added; every one carries
    its normal into this tick's memory. Returns their Σ coef nᵀv."""
    base = _HEAD + _PER_CAPSULE * i
    now, last = base + 3 + 3 * mem, base + 3 + 3 * (1 - mem)
    tv = 0.0
    for k in range(scr.shape[1]):
        if scr[base + 2, k] == 0.0:
            continue
        nx, ny, nz = scr[last, k], scr[last + 1, k], scr[last + 2, k]
        dp = scr[base, k] * pscale
        if dp < rho:
            nx, ny, nz = fallback_normal(nx, ny, nz, ux, uy, uz, 0.0, 0.0, 0.0)
            dt = max(dp, d_min)
            coef = coef0 / (dt * dt)
            accumulate_weights(acc, i, scr[base + 1, k], nx, ny, nz, coef)
            tv += coef * (nx * scr[4, k] + ny * scr[5, k] + nz * scr[6, k])
        scr[now, k], scr[now + 1, k], scr[now + 2, k] = nx, ny, nz
    return tv


@njit(cache=True)
def _carry_memory(scr, i, mem):  # pragma: no cover - jitted
    """This tick's normal memory of capsule i takes last tick's for the rows marked invalid (radius -1)."""
    base = _HEAD + _PER_CAPSULE * i
    now, last = base + 3 + 3 * mem, base + 3 + 3 * (1 - mem)
    for k in range(scr.shape[1]):
        if scr[3, k] < 0.0:
            scr[now, k], scr[now + 1, k], scr[now + 2, k] = scr[last, k], scr[last + 1, k], scr[last + 2, k]


@njit(cache=True)
def sphere_pass(A, B, rad, w, W, scr, invalid, rho, d_min, pscale, acc, cap_min):  # pragma: no cover - jitted
    """All (capsule, sphere) pairs of the packed spheres (:func:`pack_spheres`, at least one valid), hard saturation.

    ``invalid``: the rows :func:`pack_spheres` marked invalid (their normal memory is carried over, as the scalar
    pass keeps a dropped row's). Adds each pair's gradient weights to ``acc`` (rows 2i, 2i+1, as the scalar pass),
    lowers ``cap_min`` and returns
    ``(S', T, best d, capsule, sphere row)``: the scalar pass's sums S and T over these pairs and the closest pair
    (the scalar pass's tie rule: the lowest sphere row, then the lowest capsule).
    """
    C = A.shape[0]
    mem = 1 - int(scr[7, 0])  # this tick's memory (the other one holds last tick's normals)
    scr[7, 0] = mem
    S = Tsum = 0.0
    best = math.inf
    for i in range(C):
        ax, ay, az = A[i, 0], A[i, 1], A[i, 2]
        ux, uy, uz = B[i, 0] - ax, B[i, 1] - ay, B[i, 2] - az
        wf = w[i] / W
        coef0 = wf * pscale
        s, a0x, a0y, a0z, a1x, a1y, a1z, tv, coincident = _capsule_block(
            scr, i, mem, ax, ay, az, ux, uy, uz, rad[i], pscale, rho, d_min, coef0
        )
        S += wf * s
        acc[2 * i, 0] += a0x
        acc[2 * i, 1] += a0y
        acc[2 * i, 2] += a0z
        acc[2 * i + 1, 0] += a1x
        acc[2 * i + 1, 1] += a1y
        acc[2 * i + 1, 2] += a1z
        if coincident > 0.0:
            tv += _coincident(scr, i, mem, ux, uy, uz, rho, d_min, pscale, coef0, acc)
        Tsum -= tv
        if invalid:  # step 2 wrote the parked rows' normals: they keep last tick's
            _carry_memory(scr, i, mem)
        dmin = _min(scr[_HEAD + _PER_CAPSULE * i])
        if dmin < cap_min[i]:
            cap_min[i] = dmin
        best = min(best, dmin)
    # the closest pair: the first sphere row at the minimum, then the first capsule there
    bi, bj = -1, scr.shape[1]
    for i in range(C):
        if cap_min[i] != best:  # (spheres are the first rows: cap_min is this pass's minimum)
            continue
        D = scr[_HEAD + _PER_CAPSULE * i]
        for k in range(bj):
            if D[k] == best:
                bi, bj = i, k
                break
    return S, Tsum, best, bi, bj
