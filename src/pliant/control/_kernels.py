"""numba kernels of the control law: impedance (eq. 5), dynamically consistent nullspace (eqs. 7-10), safety checks.

Numerics only; the validated, documented API is in ``impedance.py`` and ``nullspace.py``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pliant.geometry._tuples import quat_error_t, quat_to_rotmat_t


@njit(cache=True)
def task_torque(Q, J, dq, dy, Q_d, w_d, p, y, K, D, band, eo_prev, e, e_v, F, tau):
    """Cartesian impedance wrench F = -K e - D e_v and tau = J^T F (paper eq. 5 without inertia shaping).

    e = [p - y; 2 log(Q conj(Q_d))], e_v = [J_v dq - dy; J_w dq - R_e w_d] with R_e = R R_d^T
    (docs/algorithm.md §4.1). ``eo_prev`` holds the previous tick's orientation error (and receives this one's):
    within ``band`` [rad] of a half turn the orientation error stays on the branch it came from (|e_o| up to
    pi + band) instead of flipping to the other shortest path (docs/algorithm.md §4.4).
    """
    n = J.shape[1]
    # tuples, not arrays: no allocation per tick (R, R_d row-major)
    R = quat_to_rotmat_t(Q[0], Q[1], Q[2], Q[3])
    Rd = quat_to_rotmat_t(Q_d[0], Q_d[1], Q_d[2], Q_d[3])
    eo = quat_error_t(Q, Q_d)  # e_o = 2 log(Q conj(Q_d)), shortest path: Q and -Q give the same e_o
    th = np.sqrt(eo[0] * eo[0] + eo[1] * eo[1] + eo[2] * eo[2])
    th_prev = np.sqrt(eo_prev[0] * eo_prev[0] + eo_prev[1] * eo_prev[1] + eo_prev[2] * eo_prev[2])
    near_half_turn = band > 0.0 and th > np.pi - band and th_prev > np.pi - band
    if near_half_turn and eo[0] * eo_prev[0] + eo[1] * eo_prev[1] + eo[2] * eo_prev[2] < 0.0:
        # The rotation crossed the half turn since the last tick: the same rotation as (th - 2 pi) about the
        # same axis, which continues the previous error (hysteresis; depends on the rotation, not on Q's sign).
        f = (th - 2.0 * np.pi) / th
        eo = (f * eo[0], f * eo[1], f * eo[2])
    # omega_R = R R_d^T w_d
    tmp = (
        Rd[0] * w_d[0] + Rd[3] * w_d[1] + Rd[6] * w_d[2],
        Rd[1] * w_d[0] + Rd[4] * w_d[1] + Rd[7] * w_d[2],
        Rd[2] * w_d[0] + Rd[5] * w_d[1] + Rd[8] * w_d[2],
    )
    for r in range(3):
        e[r] = p[r] - y[r]
        e[3 + r] = eo[r]
        eo_prev[r] = eo[r]
    for r in range(6):
        acc = 0.0
        for k in range(n):
            acc += J[r, k] * dq[k]
        if r < 3:
            e_v[r] = acc - dy[r]
        else:
            i = r - 3
            e_v[r] = acc - (R[3 * i] * tmp[0] + R[3 * i + 1] * tmp[1] + R[3 * i + 2] * tmp[2])
    for r in range(6):
        F[r] = -K[r] * e[r] - D[r] * e_v[r]
    for k in range(n):
        acc = 0.0
        for r in range(6):
            acc += J[r, k] * F[r]
        tau[k] = acc


@njit(cache=True)
def _det6_without(J, skip, A):
    """Determinant of J (6 x 7) with column ``skip`` removed, by Gaussian elimination with partial pivoting in
    ``A`` (6, 6), overwritten."""
    for r in range(6):
        c2 = 0
        for c in range(7):
            if c != skip:
                A[r, c2] = J[r, c]
                c2 += 1
    det = 1.0
    for c in range(6):
        piv = c
        for r in range(c + 1, 6):
            if abs(A[r, c]) > abs(A[piv, c]):
                piv = r
        if A[piv, c] == 0.0:
            return 0.0
        if piv != c:
            for k in range(6):
                A[c, k], A[piv, k] = A[piv, k], A[c, k]
            det = -det
        det *= A[c, c]
        for r in range(c + 1, 6):
            f = A[r, c] / A[c, c]
            for k in range(c, 6):
                A[r, k] -= f * A[c, k]
    return det


@njit(cache=True)
def null_vector(J, z, A):
    """Unit null vector of a 6 x 7 Jacobian into ``z`` (7,); ``A`` (6, 6) is the minors' elimination scratch.

    By Cramer's rule z_k is proportional to (-1)^k det(J without column k) (docs/algorithm.md §5.3); these 7 small
    determinants cost ~1 us against ~6 us for an SVD. Near a rank drop all minors vanish and the null
    space becomes 2-D, so the SVD (exact there) takes over.
    """
    n = J.shape[1]
    nrm = 0.0
    scale = 0.0
    for r in range(6):
        for c in range(n):
            scale = max(scale, abs(J[r, c]))
    for k in range(n):  # A: one elimination buffer for the 7 minors (the caller's: no allocation)
        d = _det6_without(J, k, A)
        z[k] = d if k % 2 == 0 else -d
        nrm += z[k] * z[k]
    nrm = np.sqrt(nrm)
    if nrm > 1e-6 * max(scale, 1e-12) ** 6:
        for k in range(n):
            z[k] /= nrm
        return
    _, _, vt = np.linalg.svd(J)
    for k in range(n):
        z[k] = vt[n - 1, k]


@njit(cache=True)
def shape_torque(tau, tau_max, last, has_last, max_step, out):
    """Per-joint clip to +-tau_max, then rate limit to last +- max_step.

    Returns bits: 1 clipped, 2 rate limited, 4 non-finite input.
    """
    n = tau.shape[0]
    bits = 0
    for k in range(n):
        v = tau[k]
        if not np.isfinite(v):
            return 4
    for k in range(n):
        v = tau[k]
        if v > tau_max[k]:
            v = tau_max[k]
            bits |= 1
        elif v < -tau_max[k]:
            v = -tau_max[k]
            bits |= 1
        if has_last:
            hi = last[k] + max_step
            lo = last[k] - max_step
            if v > hi:
                v = hi
                bits |= 2
            elif v < lo:
                v = lo
                bits |= 2
        out[k] = v
    return bits


@njit(cache=True)
def nullspace_torque(J, M, dq, dq_obs, d_n, unit_basis, Z, tau, A):
    """tau_n = -N^T D_N N (dq - dq_obs), N = (Z M Z^T)^-1 Z M (paper eqs. 7-10), r = 1.

    Z = z^T / z_k* with k* = argmax |z_k| (the paper's [-J_r^T J_m^-T, I] with J_r the best-conditioned
    column, docs/algorithm.md §5.3), or the unit null vector when ``unit_basis``. Returns k* (0-based).

    ``Z`` (n,) receives the basis row and ``tau`` (n,) the torque; both are also its scratch, and ``A`` (6, 6) that
    of the null vector's minors (no allocation), so none may be one of the inputs or another.
    """
    n = J.shape[1]
    null_vector(J, Z, A)  # the unit null vector, scaled in place below (Z and tau double as the buffers)
    kstar = 0
    for k in range(1, n):
        if abs(Z[k]) > abs(Z[kstar]):
            kstar = k
    scale = 1.0 if unit_basis else 1.0 / Z[kstar]
    for k in range(n):
        Z[k] = Z[k] * scale
    # MZ = M Z^T (held in tau) ; lam = Z M Z^T (1 x 1) ; N = (M Z^T)^T / lam since M is symmetric
    lam = 0.0
    for r in range(n):
        acc = 0.0
        for c in range(n):
            acc += M[r, c] * Z[c]
        tau[r] = acc
        lam += Z[r] * acc
    v = 0.0
    for k in range(n):
        v += tau[k] * (dq[k] - dq_obs[k])
    v /= lam  # N (dq - dq_obs)
    for k in range(n):
        tau[k] = -tau[k] / lam * d_n * v
    return kstar


@njit(cache=True)
def joint_limit_torque(q, dq, lower, upper, margin, stiffness, damping, tau):
    """Soft joint limits: a spring-damper that acts only inside ``margin`` of a position limit. Returns #active."""
    active = 0
    for k in range(q.shape[0]):
        tau[k] = 0.0
        lo = lower[k] + margin
        hi = upper[k] - margin
        if q[k] > hi:
            tau[k] = -stiffness * (q[k] - hi) - (damping * dq[k] if dq[k] > 0.0 else 0.0)
            active += 1
        elif q[k] < lo:
            tau[k] = stiffness * (lo - q[k]) - (damping * dq[k] if dq[k] < 0.0 else 0.0)
            active += 1
    return active


@njit(cache=True)
def _beyond(a, bound):
    """True when a finite entry of ``a`` (any shape) exceeds ``bound`` in magnitude (NaN/inf rows are not judged)."""
    for v in a.flat:
        x = abs(v)
        if x > bound and x < np.inf:
            return True
    return False


@njit(cache=True)
def _above(a, bound):
    """True when a finite entry of the 1-D ``a`` exceeds ``bound`` (negative radii are the kernel's to drop)."""
    for v in a:
        if v > bound and v < np.inf:
            return True
    return False


@njit(cache=True)
def observation_check(sc, sr, sv, pp, pn, pinf, ca, cb, cr, bound):
    """Plausibility of one obstacle observation (docs/algorithm.md §7.3).

    Returns 0: consistent row counts and every finite value within ``+-bound``; 1: row counts or widths that do
    not match; 2: a finite coordinate, radius, influence or speed beyond ``bound`` (not a measurement of a
    workcell: a corrupt message); radii and influences are judged by value, coordinates and speeds by magnitude.
    Non-finite entries and negative radii are left to the avoidance kernel, which drops their rows.
    """
    if sc.ndim != 2 or sv.ndim != 2 or pp.ndim != 2 or pn.ndim != 2 or ca.ndim != 2 or cb.ndim != 2:
        return 1
    if sr.ndim != 1 or pinf.ndim != 1 or cr.ndim != 1:
        return 1
    ns, npl, nk = sc.shape[0], pp.shape[0], ca.shape[0]
    if sc.shape[1] != 3 or sv.shape[1] != 3 or pp.shape[1] != 3 or pn.shape[1] != 3:
        return 1
    if ca.shape[1] != 3 or cb.shape[1] != 3:
        return 1
    if sr.shape[0] != ns or sv.shape[0] != ns or pn.shape[0] != npl or pinf.shape[0] != npl:
        return 1
    if cb.shape[0] != nk or cr.shape[0] != nk:
        return 1
    # One call per array (not a loop over a tuple: a tuple needs arrays of one type, and read-only or
    # non-contiguous arrays are types of their own).
    beyond = _beyond(sc, bound) or _above(sr, bound) or _beyond(sv, bound) or _beyond(pp, bound)
    beyond = beyond or _beyond(pn, bound) or _above(pinf, bound) or _beyond(ca, bound) or _beyond(cb, bound)
    return 2 if beyond or _above(cr, bound) else 0


@njit(cache=True)
def state_check(q, dq, lower, upper, margin, dq_max):
    """0: plausible; 1: a NaN/inf in q or dq; 2: q beyond its limits +- margin or |dq| > dq_max."""
    code = 0
    for k in range(q.shape[0]):
        if not (np.isfinite(q[k]) and np.isfinite(dq[k])):
            return 1
        if not (lower[k] - margin <= q[k] <= upper[k] + margin) or abs(dq[k]) > dq_max[k]:
            code = 2
    return code


@njit(cache=True)
def all_finite2(a, b):
    """True when every entry of the 1-D arrays ``a`` and ``b`` is finite."""
    for k in range(a.shape[0]):
        if not np.isfinite(a[k]):
            return False
    for k in range(b.shape[0]):
        if not np.isfinite(b[k]):
            return False
    return True


@njit(cache=True)
def joint_velocity_barrier(dq, onset, M, rate, tau):
    """Joint-velocity barrier (catalogue #11): past ``onset`` [rad/s] per joint a damping torque
    ``-rate M_kk (|dq_k| - onset_k) sign(dq_k)`` [Nm] brakes the joint with time constant 1/rate. Returns #active."""
    active = 0
    for k in range(dq.shape[0]):
        tau[k] = 0.0
        excess = abs(dq[k]) - onset[k]
        if excess > 0.0:
            tau[k] = -rate * M[k, k] * excess * (1.0 if dq[k] > 0.0 else -1.0)
            active += 1
    return active
