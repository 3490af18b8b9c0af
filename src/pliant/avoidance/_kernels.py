"""The fused per-tick kernel: distances + metric + gradient + law in one numba call (docs/algorithm.md §6).

One pass over every (capsule, obstacle) pair computes the signed distance, its witness point and unit
normal, and accumulates ``S' = Σ (w_i/W_j)(1/d̃_ij - 1/ρ)`` and ``G = Σ (w_i/W_j) (∂d̃_ij/∂d') s_j
(∂d_ij/∂q) / d̃_ij²``; then ``m = ρ / (1 + ρ S'/N)`` and ``q̇_c = m² G / N`` (eqs. 11-13, docs/algorithm.md
§6.3-6.4), and :func:`~pliant.avoidance.law.apply_law` gives q̇_obs (eq. 14) and ``v_obs = J q̇_obs`` (eq. 6).
The same coefficients chain each pair's ``∂d_ij/∂t = -nᵀ v_Q`` (the obstacle witness point's velocity) into the
metric's explicit time rate ``∂m/∂t`` (the velocity-aware barrier, docs/algorithm.md §6.9).

The kernel takes four named structures (:mod:`pliant.avoidance._structures`: ``CapsuleSet``, ``ObstacleRows``,
``KernelParams``, ``Workspace``); the last two are allocated once by ``AvoidanceField`` and reused every tick, so
a tick allocates nothing. They cross into numba as *plain* tuples in field order (``tuple(structure)``): numba types a
plain tuple of arrays in C, a ``NamedTuple`` instance in Python (~7 µs per call for these four, more than the
whole kernel with a few obstacles). Inside the kernel they are rebuilt as the named tuples (free).

Obstacle rows are validated here with the rules of ``Obstacles.sanitized`` (a row with a non-finite value
or a negative radius, a plane with a (near) zero normal or a non-positive/infinite influence, a box with a
negative half extent or a rotation that is not proper, is skipped and counted, docs/algorithm.md §6.8),
because ``sanitized()`` costs ~70 µs per call, several times this kernel.

Columns of the pair table: spheres, planes, obstacle capsules, oriented boxes, then one column per
self-collision obstacle (robot capsule ``b`` against the capsules paired with it, docs/algorithm.md §6.7), in
raw row order.
"""

from __future__ import annotations

import math

from numba import njit

from pliant.avoidance._box_rows import _box_pair, _box_row_ok
from pliant.avoidance._sphere_pass import MIN_SPHERES, accumulate_weights, pack_spheres, sphere_pass
from pliant.avoidance._structures import (
    BOX_VELOCITY,
    CapsuleSet,
    KernelParams,
    ObstacleRows,
    Workspace,
)
from pliant.avoidance.law import apply_law
from pliant.avoidance.metric import pair_term
from pliant.geometry.distances import capsule_plane_witness
from pliant.geometry.segment import NORMAL_EPS, fallback_normal, point_segment_t, segment_segment_st

#: LLVM fast-math flags without 'nnan'/'ninf', which would let it delete the isfinite row checks.
_FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
#: Kinds of obstacle row inside the kernel (self-collision pairs are capsules).
_SPHERE, _PLANE, _CAPSULE, _BOX = 0, 1, 2, 3


@njit(cache=True)
def _add_grad(out, JA, JB, c, t, nx, ny, nz, coef):  # pragma: no cover - jitted
    """out += coef * nᵀ J_P with J_P = (1 - t) J_A[c] + t J_B[c] (docs/algorithm.md §6.1)."""
    u = 1.0 - t
    for k in range(out.shape[0]):
        ga = nx * JA[c, 0, k] + ny * JA[c, 1, k] + nz * JA[c, 2, k]
        gb = nx * JB[c, 0, k] + ny * JB[c, 1, k] + nz * JB[c, 2, k]
        out[k] += coef * (u * ga + t * gb)


@njit(cache=True)
def _finite3(a, j):  # pragma: no cover - jitted
    return math.isfinite(a[j, 0]) and math.isfinite(a[j, 1]) and math.isfinite(a[j, 2])


@njit(cache=True, fastmath=_FASTMATH)
def avoidance_kernel(capsules, obstacles, params, workspace):  # pragma: no cover - jitted
    """Fill the workspace's outputs and return the :class:`KernelStats` fields as a plain tuple.

    Args:
        capsules: A :class:`CapsuleSet` as a plain tuple.
        obstacles: An :class:`ObstacleRows` as a plain tuple.
        params: A :class:`KernelParams` as a plain tuple.
        workspace: A :class:`Workspace` as a plain tuple (a non-empty ``distance`` also fills the pair table).
    """
    caps = CapsuleSet(*capsules)
    obs = ObstacleRows(*obstacles)
    prm = KernelParams(*params)
    work = Workspace(*workspace)
    A, B, rad, w = caps.A, caps.B, caps.radius, caps.weight
    C, n = A.shape[0], caps.J_A.shape[2]
    rho = prm.rho
    sc, sr, sv = obs.sphere_centers, obs.sphere_radii, obs.sphere_velocities
    pp, pn, pinf = obs.plane_points, obs.plane_normals, obs.plane_influence
    ca, cb, cr = obs.capsule_A, obs.capsule_B, obs.capsule_radii
    cva, cvb = obs.capsule_velocities_A, obs.capsule_velocities_B
    boxes = obs.box_rows
    spairs, wcol, prev, acc = prm.self_pairs, work.column_weight, work.prev_normals, work.acc
    ns, npl, nk, nsp = sc.shape[0], pp.shape[0], ca.shape[0], spairs.shape[0]
    nbx = boxes.shape[0]
    no = ns + npl + nk + nbx  # obstacle rows before the self-collision pairs
    G, cap_min, d_tab, g_tab = work.dm_dq, work.capsule_min, work.distance, work.gradient
    store = d_tab.shape[0] > 0
    for k in range(n):
        G[k] = 0.0
    for i in range(C):
        cap_min[i] = math.inf
        for r in range(3):
            acc[2 * i, r] = 0.0
            acc[2 * i + 1, r] = 0.0
    if store:
        d_tab[:, :] = math.inf
        g_tab[:, :, :] = 0.0
    W = 0.0
    for i in range(C):
        W += w[i]
    # The cheap pass (two-pass avoidance): a sphere whose distance to capsule i is at least max(influence, the
    # capsule's minimum so far) adds nothing (hard saturation: d' >= ρ gives (0, 0)) and moves no minimum, so its
    # exact witness is skipped; the outputs are those of the full pass, bit for bit. Two lower bounds of the
    # centre's distance to the axis segment, without a division or a root: to the segment's midpoint less its half
    # length, and to the axis line. Off with the soft saturation (every pair contributes) and the pair table.
    bounds = work.bounds
    cull = not prm.soft and not store
    for i in range(C):
        ux, uy, uz = B[i, 0] - A[i, 0], B[i, 1] - A[i, 1], B[i, 2] - A[i, 2]
        bounds[i, 0], bounds[i, 1], bounds[i, 2] = A[i, 0] + 0.5 * ux, A[i, 1] + 0.5 * uy, A[i, 2] + 0.5 * uz
        bounds[i, 4] = ux * ux + uy * uy + uz * uz
        bounds[i, 3] = 0.5 * math.sqrt(bounds[i, 4])
    S = 0.0
    T = 0.0  # Σ coef ∂d_ij/∂t: ∂m/∂t = m² T / N, chained like q̇_c (docs/algorithm.md §6.9)
    nvalid = 0
    dropped = 0
    best, bi, bj = math.inf, -1, -1

    # One pass over the obstacle rows: spheres, planes, obstacle capsules (J_P2 = 0), boxes, then the self-collision
    # pairs (a robot capsule b as the obstacle of capsule a; its witness moves with q). A row fixes its column j,
    # the capsules [i0, i1) it pairs with, W_j and the scale ρ/influence; each pair then runs the one block below.
    for c in range(wcol.shape[0]):
        wcol[c] = 0.0
    for p in range(nsp):
        wcol[spairs[p, 2]] += w[spairs[p, 0]]
    scale = rho / prm.influence
    # Many spheres: their pairs in data-parallel loops (``_sphere_pass``: the same terms, summed in another order);
    # the row loop below then starts after them. Not with the soft saturation or the pair table (as the cull).
    row0 = 0
    scr = work.sphere_scratch
    if cull and ns >= MIN_SPHERES and scr.shape[1] >= ns:
        nv, dropped_s = pack_spheres(sc, sr, sv, scr)
        if nv > 0:  # (-1: a coordinate too large for it, the scalar pass rescales; 0: nothing valid)
            S, T, best, bi, bj = sphere_pass(A, B, rad, w, W, scr, dropped_s, rho, prm.d_min, scale, acc, cap_min)
            dropped += dropped_s
            nvalid += nv
            row0 = ns
    for row in range(row0, no + nsp):
        kind, i0, i1, ib, wsum, pscale, jb = _CAPSULE, 0, C, -1, W, scale, 0
        ox = oy = oz = bx = by = bz = ro = pnx = pny = pnz = 0.0
        # velocity of the obstacle's witness point [m/s]: a sphere's or box centre's, a capsule's endpoints
        # (interpolated at t_b below); planes and the robot's own capsules have none (their rate is via q)
        vax = vay = vaz = vbx = vby = vbz = 0.0
        if row < ns:
            kind, j = _SPHERE, row
            ok = _finite3(sc, j) and _finite3(sv, j) and math.isfinite(sr[j]) and sr[j] >= 0.0
            ox, oy, oz, ro = sc[j, 0], sc[j, 1], sc[j, 2], sr[j]
            vax, vay, vaz = sv[j, 0], sv[j, 1], sv[j, 2]
        elif row < ns + npl:
            kind, jp, j = _PLANE, row - ns, row
            nn = math.sqrt(pn[jp, 0] ** 2 + pn[jp, 1] ** 2 + pn[jp, 2] ** 2)
            infl = pinf[jp]
            ok = _finite3(pp, jp) and math.isfinite(nn) and nn > 1e-9 and not math.isinf(infl) and not infl <= 0.0
            if ok:
                pscale = rho / (prm.influence if math.isnan(infl) else infl)
                ox, oy, oz = pp[jp, 0], pp[jp, 1], pp[jp, 2]
                pnx, pny, pnz = pn[jp, 0] / nn, pn[jp, 1] / nn, pn[jp, 2] / nn
        elif row < ns + npl + nk:
            jk, j = row - ns - npl, row
            ok = _finite3(ca, jk) and _finite3(cb, jk) and math.isfinite(cr[jk]) and cr[jk] >= 0.0
            ok = ok and _finite3(cva, jk) and _finite3(cvb, jk)
            ox, oy, oz, bx, by, bz = ca[jk, 0], ca[jk, 1], ca[jk, 2], cb[jk, 0], cb[jk, 1], cb[jk, 2]
            ro = cr[jk]
            vax, vay, vaz, vbx, vby, vbz = cva[jk, 0], cva[jk, 1], cva[jk, 2], cvb[jk, 0], cvb[jk, 1], cvb[jk, 2]
        elif row < no:
            kind, jb, j = _BOX, row - ns - npl - nk, row
            ok = _box_row_ok(boxes, jb)
            pscale = rho / prm.box_influence
            vax, vay, vaz = boxes[jb, BOX_VELOCITY], boxes[jb, BOX_VELOCITY + 1], boxes[jb, BOX_VELOCITY + 2]
        else:
            p = row - no
            ok, j = True, no + spairs[p, 2]
            i0, ib, wsum = spairs[p, 0], spairs[p, 1], wcol[spairs[p, 2]]
            i1 = i0 + 1
            ox, oy, oz, bx, by, bz, ro = A[ib, 0], A[ib, 1], A[ib, 2], B[ib, 0], B[ib, 1], B[ib, 2], rad[ib]
        if not ok:
            dropped += 1
            continue
        for i in range(i0, i1):
            if cull and kind == _SPHERE:
                far = cap_min[i] if cap_min[i] > prm.influence else prm.influence
                lim = far + rad[i] + ro + 1e-9  # (+ a margin far above the round-off of the bounds)
                mx, my, mz = ox - bounds[i, 0], oy - bounds[i, 1], oz - bounds[i, 2]
                reach = lim + bounds[i, 3]
                if mx * mx + my * my + mz * mz >= reach * reach:
                    continue
                ux, uy, uz = B[i, 0] - A[i, 0], B[i, 1] - A[i, 1], B[i, 2] - A[i, 2]
                cx, cy, cz = ox - A[i, 0], oy - A[i, 1], oz - A[i, 2]
                kx, ky, kz = cy * uz - cz * uy, cz * ux - cx * uz, cx * uy - cy * ux  # |k| = line distance |u|
                uu = bounds[i, 4]
                if uu > 1e-12 and kx * kx + ky * ky + kz * kz >= lim * lim * uu:
                    continue
            # -- the pair's witness: axis parameter t on capsule i (t_b on capsule ib), distance d, normal n
            # (sphere and capsule witnesses are written out here, not taken from geometry.distances, so that the
            # previous normal is read only when the witness points coincide: 35 µs at 1000 spheres)
            t_b = 0.0
            wvx, wvy, wvz = vax, vay, vaz  # the obstacle witness point's velocity [m/s]
            ax, ay, az = A[i, 0], A[i, 1], A[i, 2]
            ux, uy, uz = B[i, 0] - ax, B[i, 1] - ay, B[i, 2] - az
            if kind == _PLANE:
                t, h = capsule_plane_witness(ax, ay, az, B[i, 0], B[i, 1], B[i, 2], ox, oy, oz, pnx, pny, pnz)
                d, nx, ny, nz = h - rad[i], pnx, pny, pnz
            elif kind == _BOX:
                t, h, nx, ny, nz = _box_pair(A, B, i, boxes, jb)
                d = h - rad[i]
            else:
                if kind == _SPHERE:
                    t = point_segment_t(ax, ay, az, B[i, 0], B[i, 1], B[i, 2], ox, oy, oz)
                    vx, vy, vz = 0.0, 0.0, 0.0
                    wx, wy, wz = ax + t * ux - ox, ay + t * uy - oy, az + t * uz - oz
                else:
                    t, t_b = segment_segment_st(ax, ay, az, B[i, 0], B[i, 1], B[i, 2], ox, oy, oz, bx, by, bz)
                    vx, vy, vz = bx - ox, by - oy, bz - oz
                    u_b = 1.0 - t_b
                    wvx, wvy, wvz = u_b * vax + t_b * vbx, u_b * vay + t_b * vby, u_b * vaz + t_b * vbz
                    wx = ax + t * ux - (ox + t_b * vx)
                    wy = ay + t * uy - (oy + t_b * vy)
                    wz = az + t * uz - (oz + t_b * vz)
                delta = math.sqrt(wx * wx + wy * wy + wz * wz)
                if delta < NORMAL_EPS:
                    nx, ny, nz = fallback_normal(prev[j, i, 0], prev[j, i, 1], prev[j, i, 2], ux, uy, uz, vx, vy, vz)
                else:
                    nx, ny, nz = wx / delta, wy / delta, wz / delta
                d = delta - rad[i] - ro
            # -- the one per-pair block: minima, S' and the gradient weights (eqs. 11-13), normal memory, table
            if d < best:
                best, bi, bj = d, i, j
            if d < cap_min[i]:
                cap_min[i] = d
            if ib >= 0 and d < cap_min[ib]:
                cap_min[ib] = d
            wf = w[i] / wsum
            inv, gc = pair_term(d * pscale, rho, prm.d_min, prm.soft, prm.beta)
            S += wf * inv
            if gc != 0.0:
                coef = wf * gc * pscale
                accumulate_weights(acc, i, t, nx, ny, nz, coef)
                # ∂d/∂t = -nᵀ v_Q (envelope theorem; n points from the obstacle to the capsule)
                T -= coef * (nx * wvx + ny * wvy + nz * wvz)
                if ib >= 0:  # capsule ib's witness moves with q too: it enters with the opposite sign
                    accumulate_weights(acc, ib, t_b, nx, ny, nz, -coef)
                prev[j, i, 0], prev[j, i, 1], prev[j, i, 2] = nx, ny, nz
            if store:
                d_tab[i, j] = d
                _add_grad(g_tab[i, j], caps.J_A, caps.J_B, i, t, nx, ny, nz, 1.0)
                if ib >= 0:
                    _add_grad(g_tab[i, j], caps.J_A, caps.J_B, ib, t_b, nx, ny, nz, -1.0)
        if row < no:
            nvalid += 1
    nvalid += wcol.shape[0]  # one slot per self-collision column

    # -- metric, gradient, law, v_obs ------------------------------------------------------------
    for i in range(C):
        for k in range(n):
            g = 0.0
            for r in range(3):
                g += caps.J_A[i, r, k] * acc[2 * i, r] + caps.J_B[i, r, k] * acc[2 * i + 1, r]
            G[k] += g
    neff = max(prm.slots, float(nvalid))
    dm_dt = 0.0
    if neff > 0.0:
        m = rho / (1.0 + rho * S / neff)
        f = m * m / neff
        for k in range(n):
            G[k] *= f
        dm_dt = f * T
    else:
        m = rho
    dq, v = work.dq_obs, work.v_obs
    printed, sat = apply_law(
        G, m, rho, prm.kappa, prm.law, prm.lambda_c, prm.velocity_bound, dq,
        dm_dt, prm.velocity_aware, prm.velocity_gain, prm.velocity_lambda,
    )  # fmt: skip
    for r in range(6):
        vr = 0.0
        for k in range(n):
            vr += caps.J[r, k] * dq[k]
        v[r] = vr
    # Bound the reference speed the DMP gets (the nullspace keeps the full q_dot_obs): scale the twist.
    vp = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    if vp > prm.max_task_speed:
        f = prm.max_task_speed / vp
        for r in range(6):
            v[r] *= f
        sat = True
    return m, best, bi, bj, printed, sat, best <= 0.0, dropped, nvalid, neff, dm_dt
