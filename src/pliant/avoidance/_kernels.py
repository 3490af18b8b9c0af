"""The fused per-tick kernel: distances + metric + gradient + law in one numba call (spec Secs. 2-3).

One pass over every (capsule, obstacle) pair computes the signed distance, its witness point and unit
normal, and accumulates ``S' = Σ (w_i/W_j)(1/d̃_ij - 1/ρ)`` and ``G = Σ (w_i/W_j) (∂d̃_ij/∂d') s_j
(∂d_ij/∂q) / d̃_ij²``; then ``m = ρ / (1 + ρ S'/N)`` and ``q̇_c = m² G / N`` (eqs. 11-13, spec Sec. 2.3),
and :func:`~pliant.avoidance.law.apply_law` gives q̇_obs (eq. 14) and ``v_obs = J q̇_obs`` (eq. 6).

Obstacle rows are validated here with the rules of ``Obstacles.sanitized`` (a row with a non-finite value
or a negative radius, a plane with a (near) zero normal or a non-positive/infinite influence, is skipped
and counted), because ``sanitized()`` costs ~70 µs per call, several times this whole kernel.

Columns of the pair table: spheres, planes, obstacle capsules, then one column per self-collision
obstacle (robot capsule ``b`` against the capsules paired with it, spec Sec. 2.5), in raw row order.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pliant.avoidance.law import apply_law
from pliant.avoidance.metric import pair_term
from pliant.geometry.distances import PLANE_TIE_EPS
from pliant.geometry.segment import NORMAL_EPS, fallback_normal, point_segment_t, segment_segment_st

#: LLVM fast-math flags without 'nnan'/'ninf', which would let it delete the isfinite row checks.
_FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
#: Indices of the scalars after the vectors in the kernel's output buffer.
S_M, S_DMIN, S_BEST_I, S_BEST_J, S_PRINTED, S_SAT, S_CONTACT, S_DROPPED, S_NVALID, S_NEFF = range(10)
N_SCALARS = 10
#: Layout of the float parameter vector.
P_RHO, P_DMIN, P_KAPPA, P_LAMBDA, P_INFL, P_BETA, P_LAW, P_SLOTS, P_SOFT, P_VMAX_TASK = range(10)


@njit(cache=True)
def _add_grad(out, JA, JB, i, t, nx, ny, nz, coef):  # pragma: no cover - jitted
    """out += coef * nᵀ J_P with J_P = (1 - t) J_A[i] + t J_B[i] (spec Sec. 3)."""
    u = 1.0 - t
    for k in range(out.shape[0]):
        ga = nx * JA[i, 0, k] + ny * JA[i, 1, k] + nz * JA[i, 2, k]
        gb = nx * JB[i, 0, k] + ny * JB[i, 1, k] + nz * JB[i, 2, k]
        out[k] += coef * (u * ga + t * gb)


@njit(cache=True)
def _acc(acc, i, t, nx, ny, nz, coef):  # pragma: no cover - jitted
    """Accumulate coef * n into the J_A (row 2i) and J_B (row 2i+1) weights of capsule i."""
    u = coef * (1.0 - t)
    v = coef * t
    acc[2 * i, 0] += u * nx
    acc[2 * i, 1] += u * ny
    acc[2 * i, 2] += u * nz
    acc[2 * i + 1, 0] += v * nx
    acc[2 * i + 1, 1] += v * ny
    acc[2 * i + 1, 2] += v * nz


@njit(cache=True)
def _finite3(a, j):  # pragma: no cover - jitted
    return math.isfinite(a[j, 0]) and math.isfinite(a[j, 1]) and math.isfinite(a[j, 2])


@njit(cache=True, fastmath=_FASTMATH)
def avoidance_kernel(
    A, B, JA, JB, rad, w, J, sc, sr, sv, pp, pn, pinf, ca, cb, cr, spairs, fp, vmax, prev_n, out, d_tab, g_tab
):  # pragma: no cover - jitted
    """Fill ``out`` (see :mod:`pliant.avoidance.signal`); ``d_tab``/``g_tab`` too when they are not empty.

    ``spairs`` rows are ``(a, b, column)`` (0-based capsules, self-obstacle column); ``fp`` holds the
    parameters (``P_*``); ``prev_n`` (C, columns, 3) keeps the normals of pairs inside the influence zone for the
    coincident-point fallback (a pair can only reach delta ~ 0 through that zone).
    """
    C = A.shape[0]
    n = JA.shape[2]
    rho, dmin, beta = fp[P_RHO], fp[P_DMIN], fp[P_BETA]
    soft = fp[P_SOFT] > 0.0
    ns, npl, nk, nsp = sc.shape[0], pp.shape[0], ca.shape[0], spairs.shape[0]
    store = d_tab.shape[0] > 0
    o_dq, o_v, o_cm, o_s = n, 2 * n, 2 * n + 6, 2 * n + 6 + C
    G = out[0:n]
    for k in range(o_s):
        out[k] = 0.0
    for i in range(C):
        out[o_cm + i] = math.inf
    if store:
        d_tab[:, :] = math.inf
        g_tab[:, :, :] = 0.0
    acc = np.zeros((2 * C, 3))  # Σ coef (1-t) n and Σ coef t n per capsule: G = Σ J_Aᵀ a + J_Bᵀ b
    W = 0.0
    for i in range(C):
        W += w[i]
    S = 0.0
    nvalid = 0
    dropped = 0
    best, bi, bj = math.inf, -1, -1

    # -- spheres -------------------------------------------------------------------------------
    scale = rho / fp[P_INFL]
    for j in range(ns):
        ok = _finite3(sc, j) and _finite3(sv, j) and math.isfinite(sr[j]) and sr[j] >= 0.0
        if not ok:
            dropped += 1
            continue
        nvalid += 1
        cx, cy, cz, ro = sc[j, 0], sc[j, 1], sc[j, 2], sr[j]
        for i in range(C):
            ax, ay, az = A[i, 0], A[i, 1], A[i, 2]
            ux, uy, uz = B[i, 0] - ax, B[i, 1] - ay, B[i, 2] - az
            t = point_segment_t(ax, ay, az, B[i, 0], B[i, 1], B[i, 2], cx, cy, cz)
            vx, vy, vz = ax + t * ux - cx, ay + t * uy - cy, az + t * uz - cz
            delta = math.sqrt(vx * vx + vy * vy + vz * vz)
            if delta < NORMAL_EPS:
                nx, ny, nz = fallback_normal(
                    prev_n[i, j, 0], prev_n[i, j, 1], prev_n[i, j, 2], ux, uy, uz, 0.0, 0.0, 0.0
                )
            else:
                nx, ny, nz = vx / delta, vy / delta, vz / delta
            d = delta - rad[i] - ro
            if d < best:
                best, bi, bj = d, i, j
            if d < out[o_cm + i]:
                out[o_cm + i] = d
            wf = w[i] / W
            inv, gc = pair_term(d * scale, rho, dmin, soft, beta)
            S += wf * inv
            if gc != 0.0:
                _acc(acc, i, t, nx, ny, nz, wf * gc * scale)
                prev_n[i, j, 0], prev_n[i, j, 1], prev_n[i, j, 2] = nx, ny, nz
            if store:
                d_tab[i, j] = d
                _add_grad(g_tab[i, j], JA, JB, i, t, nx, ny, nz, 1.0)

    # -- planes --------------------------------------------------------------------------------
    for jp in range(npl):
        j = ns + jp
        nn = math.sqrt(pn[jp, 0] ** 2 + pn[jp, 1] ** 2 + pn[jp, 2] ** 2)
        infl = pinf[jp]
        ok = _finite3(pp, jp) and math.isfinite(nn) and nn > 1e-9 and not math.isinf(infl) and not infl <= 0.0
        if not ok:
            dropped += 1
            continue
        nvalid += 1
        if math.isnan(infl):
            infl = fp[P_INFL]
        pscale = rho / infl
        nx, ny, nz = pn[jp, 0] / nn, pn[jp, 1] / nn, pn[jp, 2] / nn
        for i in range(C):
            sa = nx * (A[i, 0] - pp[jp, 0]) + ny * (A[i, 1] - pp[jp, 1]) + nz * (A[i, 2] - pp[jp, 2])
            sb = nx * (B[i, 0] - pp[jp, 0]) + ny * (B[i, 1] - pp[jp, 1]) + nz * (B[i, 2] - pp[jp, 2])
            if abs(sa - sb) < PLANE_TIE_EPS:
                t = 0.5
            elif sa < sb:
                t = 0.0
            else:
                t = 1.0
            d = min(sa, sb) - rad[i]
            if d < best:
                best, bi, bj = d, i, j
            if d < out[o_cm + i]:
                out[o_cm + i] = d
            wf = w[i] / W
            inv, gc = pair_term(d * pscale, rho, dmin, soft, beta)
            S += wf * inv
            if gc != 0.0:
                _acc(acc, i, t, nx, ny, nz, wf * gc * pscale)
            if store:
                d_tab[i, j] = d
                _add_grad(g_tab[i, j], JA, JB, i, t, nx, ny, nz, 1.0)

    # -- obstacle capsules (J_P2 = 0) and self-collision pairs -----------------------------------
    n_self = 0
    for p in range(nsp):
        if spairs[p, 2] + 1 > n_self:
            n_self = spairs[p, 2] + 1
    wcol = np.zeros(n_self)
    for p in range(nsp):
        wcol[spairs[p, 2]] += w[spairs[p, 0]]
    for jk in range(nk + nsp):
        if jk < nk:
            j = ns + npl + jk
            ok = _finite3(ca, jk) and _finite3(cb, jk) and math.isfinite(cr[jk]) and cr[jk] >= 0.0
            if not ok:
                dropped += 1
                continue
            nvalid += 1
            a2x, a2y, a2z, b2x, b2y, b2z = ca[jk, 0], ca[jk, 1], ca[jk, 2], cb[jk, 0], cb[jk, 1], cb[jk, 2]
            r2 = cr[jk]
            i0, i1, ib, wsum = 0, C, -1, W
        else:
            p = jk - nk
            ia, ib = spairs[p, 0], spairs[p, 1]
            j = ns + npl + nk + spairs[p, 2]
            a2x, a2y, a2z, b2x, b2y, b2z = A[ib, 0], A[ib, 1], A[ib, 2], B[ib, 0], B[ib, 1], B[ib, 2]
            r2 = rad[ib]
            i0, i1, wsum = ia, ia + 1, wcol[spairs[p, 2]]
        vx, vy, vz = b2x - a2x, b2y - a2y, b2z - a2z
        for i in range(i0, i1):
            ux, uy, uz = B[i, 0] - A[i, 0], B[i, 1] - A[i, 1], B[i, 2] - A[i, 2]
            s, t = segment_segment_st(
                A[i, 0], A[i, 1], A[i, 2], B[i, 0], B[i, 1], B[i, 2], a2x, a2y, a2z, b2x, b2y, b2z
            )
            wx = A[i, 0] + s * ux - (a2x + t * vx)
            wy = A[i, 1] + s * uy - (a2y + t * vy)
            wz = A[i, 2] + s * uz - (a2z + t * vz)
            delta = math.sqrt(wx * wx + wy * wy + wz * wz)
            if delta < NORMAL_EPS:
                nx, ny, nz = fallback_normal(prev_n[i, j, 0], prev_n[i, j, 1], prev_n[i, j, 2], ux, uy, uz, vx, vy, vz)
            else:
                nx, ny, nz = wx / delta, wy / delta, wz / delta
            d = delta - rad[i] - r2
            if d < best:
                best, bi, bj = d, i, j
            if d < out[o_cm + i]:
                out[o_cm + i] = d
            if ib >= 0 and d < out[o_cm + ib]:
                out[o_cm + ib] = d
            wf = w[i] / wsum
            inv, gc = pair_term(d * scale, rho, dmin, soft, beta)
            S += wf * inv
            if gc != 0.0:
                prev_n[i, j, 0], prev_n[i, j, 1], prev_n[i, j, 2] = nx, ny, nz
                _acc(acc, i, s, nx, ny, nz, wf * gc * scale)
                if ib >= 0:
                    _acc(acc, ib, t, nx, ny, nz, -wf * gc * scale)
            if store:
                d_tab[i, j] = d
                _add_grad(g_tab[i, j], JA, JB, i, s, nx, ny, nz, 1.0)
                if ib >= 0:
                    _add_grad(g_tab[i, j], JA, JB, ib, t, nx, ny, nz, -1.0)
    nvalid += n_self

    # -- metric, gradient, law, v_obs ------------------------------------------------------------
    for i in range(C):
        for k in range(n):
            g = 0.0
            for r in range(3):
                g += JA[i, r, k] * acc[2 * i, r] + JB[i, r, k] * acc[2 * i + 1, r]
            G[k] += g
    neff = max(fp[P_SLOTS], float(nvalid))
    if neff > 0.0:
        m = rho / (1.0 + rho * S / neff)
        f = m * m / neff
        for k in range(n):
            G[k] *= f
    else:
        m = rho
    printed, sat = apply_law(G, m, rho, fp[P_KAPPA], int(fp[P_LAW]), fp[P_LAMBDA], vmax, out[o_dq:o_v])
    for r in range(6):
        vr = 0.0
        for k in range(n):
            vr += J[r, k] * out[o_dq + k]
        out[o_v + r] = vr
    # Bound the reference speed the DMP gets (the nullspace keeps the full q_dot_obs): scale the twist.
    vp = math.sqrt(out[o_v] ** 2 + out[o_v + 1] ** 2 + out[o_v + 2] ** 2)
    if vp > fp[P_VMAX_TASK]:
        f = fp[P_VMAX_TASK] / vp
        for r in range(6):
            out[o_v + r] *= f
        sat = True
    out[o_s + S_M] = m
    out[o_s + S_DMIN] = best
    out[o_s + S_BEST_I] = bi
    out[o_s + S_BEST_J] = bj
    out[o_s + S_PRINTED] = printed
    out[o_s + S_SAT] = 1.0 if sat else 0.0
    out[o_s + S_CONTACT] = 1.0 if best <= 0.0 else 0.0
    out[o_s + S_DROPPED] = dropped
    out[o_s + S_NVALID] = nvalid
    out[o_s + S_NEFF] = neff
