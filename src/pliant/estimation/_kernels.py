"""numba kernels of the obstacle estimator (docs/algorithm.md §9): per-point constant-velocity Kalman filter.

Numerics only; the documented API is :mod:`pliant.estimation.estimator`. Every kernel writes into arrays it is
given and allocates nothing.

State rows (one per tracked point), columns of ``state``:

    0-2  position x [m]          3-5  velocity v [m/s]
    6    P_pp [m^2]              7    P_pv [m^2/s]           8    P_vv [m^2/s^2]
    9    t_k: time of the estimate [s]                       10   consecutive gate failures [-]

The workspace ``ws`` (one float64 buffer: each kernel argument costs ~0.1 us of dispatch per call, a view made
inside a kernel ~0.03 us) holds, for n spheres, k capsules and m boxes (P = n + 2k + m points, R = n + k + m rows,
S = n + k + 3m sizes), in this order: ``state`` (P, STATE_COLS), the predicted positions and velocities (2, P, 3),
``row_sigma`` (R), ``sizes`` (S), the inflated sizes (S) and the time each row was last seen (R) [s]; :func:`layout`
cuts it into views. ``rows`` (P + S, int64): the row of each point, then the row of each size.

With isotropic measurement and process noise the three per-axis 2x2 covariances start equal and stay equal
(the same F, Q, H and R act on each axis), so one (P_pp, P_pv, P_vv) per point is the whole covariance.
"""

from __future__ import annotations

import math

from numba import njit

from pliant._numba_views import view2d, view3d

#: Number of columns of a state row.
STATE_COLS = 11


@njit(cache=True)
def workspace_size(p, r, s):
    """Length of the workspace of ``p`` points, ``r`` rows and ``s`` sizes."""
    return p * (STATE_COLS + 6) + 2 * r + 2 * s


@njit(cache=True)
def layout(ws, p, r, s):
    """(state, pv, row_sigma, sizes, inflated, seen): views of the workspace ``ws`` of ``p`` points, ``r`` rows,
    ``s`` sizes (see the module docstring)."""
    a = p * STATE_COLS
    b = a + 6 * p
    c = b + r + s
    state = view2d(ws, p, STATE_COLS)
    pv = view3d(ws[a:], 2, p, 3)
    return state, pv, ws[b : b + r], ws[b + r : c], ws[c : c + s], ws[c + s : c + s + r]


@njit(cache=True)
def init_point(state, p, z0, z1, z2, t, r2, v02):
    """Start point ``p`` at the measurement z taken at ``t``: velocity 0, P = diag(r^2, v0^2)."""
    state[p, 0] = z0
    state[p, 1] = z1
    state[p, 2] = z2
    state[p, 3] = 0.0
    state[p, 4] = 0.0
    state[p, 5] = 0.0
    state[p, 6] = r2
    state[p, 7] = 0.0
    state[p, 8] = v02
    state[p, 9] = t
    state[p, 10] = 0.0


@njit(cache=True, inline="always")
def _innovation(state, p, z0, z1, z2, stamp, q, r2):  # pragma: no cover - jitted
    """Point ``p``'s estimate predicted to ``stamp`` and its innovation: (d, a, b, c, x0, x1, x2, n0, n1, n2, s) with
    the covariance F P F^T + Q = [[a, b], [b, c]] and s = a + r^2 (inlined: no call in the update loops)."""
    d = stamp - state[p, 9]
    ppp, ppv, pvv = state[p, 6], state[p, 7], state[p, 8]
    a = ppp + 2.0 * d * ppv + d * d * pvv + q * d * d * d / 3.0
    b = ppv + d * pvv + q * d * d / 2.0
    c = pvv + q * d
    x0 = state[p, 0] + d * state[p, 3]
    x1 = state[p, 1] + d * state[p, 4]
    x2 = state[p, 2] + d * state[p, 5]
    return d, a, b, c, x0, x1, x2, z0 - x0, z1 - x1, z2 - x2, a + r2


@njit(cache=True, inline="always")
def _correct(state, p, a, b, c, x0, x1, x2, n0, n1, n2, s, stamp):  # pragma: no cover - jitted
    """The Kalman correction of point ``p`` with the terms of :func:`_innovation` (an inlier)."""
    k0, k1 = a / s, b / s
    state[p, 0] = x0 + k0 * n0
    state[p, 1] = x1 + k0 * n1
    state[p, 2] = x2 + k0 * n2
    state[p, 3] += k1 * n0
    state[p, 4] += k1 * n1
    state[p, 5] += k1 * n2
    state[p, 6] = a - k0 * a  # (I - K H) P: P_pp (1 - k0), P_pv (1 - k0), P_vv - k1 P_pv
    state[p, 7] = b - k0 * b
    state[p, 8] = c - k1 * b
    state[p, 9] = stamp
    state[p, 10] = 0.0


@njit(cache=True)
def _update_point(state, p, z0, z1, z2, stamp, q, r2, v02, gate, reinit, counts):
    """Kalman update of point ``p`` with the finite measurement z taken at ``stamp`` (see :func:`update_points`)."""
    d, a, b, c, x0, x1, x2, n0, n1, n2, s = _innovation(state, p, z0, z1, z2, stamp, q, r2)
    if not d >= 0.0:
        return
    if (n0 * n0 + n1 * n1 + n2 * n2) / s > gate:
        counts[0] += 1
        state[p, 10] += 1.0
        if state[p, 10] >= reinit:
            init_point(state, p, z0, z1, z2, stamp, r2, v02)
            counts[1] += 1
        return
    _correct(state, p, a, b, c, x0, x1, x2, n0, n1, n2, s, stamp)


@njit(cache=True)
def _update_block(state, p0, meas, stamp, q, r2, v02, gate, reinit, counts):
    """:func:`_update_point` of points ``p0, p0 + 1, ...`` with the finite rows of ``meas``, every point's estimate
    older than ``stamp``, in two passes: the inliers without a call or an early return in the loop (3-4x faster
    than one call per point), then :func:`_update_point` itself for the rest, on their untouched state (an
    updated point carries ``stamp``). The same arithmetic per point as :func:`_update_point`: bit for bit."""
    rest = 0
    for i in range(meas.shape[0]):
        p = p0 + i
        d, a, b, c, x0, x1, x2, n0, n1, n2, s = _innovation(state, p, meas[i, 0], meas[i, 1], meas[i, 2], stamp, q, r2)
        if d >= 0.0 and not (n0 * n0 + n1 * n1 + n2 * n2) / s > gate:
            _correct(state, p, a, b, c, x0, x1, x2, n0, n1, n2, s, stamp)
        else:
            rest += 1
    if rest:  # outliers (and points not older than the frame): the per-point update, counts and re-initialisation
        for i in range(meas.shape[0]):
            p = p0 + i
            if state[p, 9] != stamp:
                _update_point(state, p, meas[i, 0], meas[i, 1], meas[i, 2], stamp, q, r2, v02, gate, reinit, counts)


@njit(cache=True)
def update_points(state, meas, stamp, q, r2, v02, gate, reinit, counts):
    """Kalman update of every point whose row of ``meas`` (P, 3) is finite with the measurement taken at ``stamp``.

    Per point: predict its estimate from t_k to ``stamp`` (F = [[1, d], [0, 1]], Q = q [[d^3/3, d^2/2],
    [d^2/2, d]]), then gate the innovation nu = z - x: d^2 = |nu|^2 / (P_pp + r^2) above ``gate`` is an outlier
    (``counts[0] += 1``; the estimate is left as it was); after ``reinit`` consecutive outliers the point restarts
    at z (``counts[1] += 1``). A non-finite row, or a stamp before t_k, is not a measurement of that point.
    """
    for p in range(state.shape[0]):
        z0, z1, z2 = meas[p, 0], meas[p, 1], meas[p, 2]
        if not (math.isfinite(z0) and math.isfinite(z1) and math.isfinite(z2)):
            continue
        _update_point(state, p, z0, z1, z2, stamp, q, r2, v02, gate, reinit, counts)


@njit(cache=True)
def _finite3(a, i):
    return math.isfinite(a[i, 0]) and math.isfinite(a[i, 1]) and math.isfinite(a[i, 2])


@njit(cache=True)
def _proper_rotation(rot, i, tol):
    """Row ``i`` of ``rot`` (M, 3, 3) is a finite proper rotation: max |R^T R - I| <= tol and det R > 0."""
    for r in range(3):
        for c in range(3):
            if not math.isfinite(rot[i, r, c]):
                return False
    for r in range(3):
        for c in range(3):
            g = rot[i, 0, r] * rot[i, 0, c] + rot[i, 1, r] * rot[i, 1, c] + rot[i, 2, r] * rot[i, 2, c]
            if abs(g - (1.0 if r == c else 0.0)) > tol:
                return False
    m = rot[i]
    det = (
        m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1])
        - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
        + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0])
    )
    return det > 0.0


@njit(cache=True)
def _ids_match(ids, known, start, rows, by_row):
    """The frame's ids of one kind are the tracks ``known[start : start + rows]`` in order (``by_row``: no ids,
    the tracks are rows 0, 1, ..., which the caller checked)."""
    if by_row:
        return True
    if ids.shape[0] != rows:
        return False
    for i in range(rows):
        if ids[i] != known[start + i]:
            return False
    return True


_SAME_TRACKS_SIG = (
    "int64(float64[::1], float64, float64[::1], int64[::1], int64[::1], int64, int64, int64, "
    "float64[:, ::1], float64[::1], float64[:, ::1], float64[:, ::1], float64[::1], "
    "float64[:, ::1], float64[:, ::1], float64[:, :, ::1], "
    "int64[::1], int64[::1], int64[::1], int64, float64[:, :, ::1])"
)


@njit(_SAME_TRACKS_SIG, cache=True)
def update_same_tracks(
    ws, stamp, prm, counts, known, n, k, m, sc, sr, ca, cb, cr, bc, bh, br, ids_s, ids_c, ids_b, by_row, rot
):
    """The whole update of a frame that measures exactly the current tracks, in their order, every row good.

    The frame: sphere centres ``sc`` (n, 3) and radii ``sr`` (n,), capsule endpoints ``ca``, ``cb`` (k, 3) and radii
    ``cr`` (k,), box centres ``bc`` (m, 3), half extents ``bh`` (m, 3) and rotations ``br`` (m, 3, 3), ids per kind
    (bit j of ``by_row``: kind j has none and its tracks are rows 0, 1, ...). ``ws``: the workspace of the tracks
    (n spheres, k capsules, m boxes), ``rot`` (m, 3, 3) their rotations, ``known`` (n + k + m) their ids;
    ``prm``: (q, r^2, v0^2, gate, reinit, rotation tolerance). Returns 0 when the frame is not that (a row count or
    an id differs, a row is bad: non-finite point or size, negative size, improper rotation) and changes nothing
    (the caller takes the general path); else 1 after the same Kalman update as :func:`update_points` with every
    point measured, the sizes and rotations taken and every track seen at ``stamp``.
    """
    if sc.shape[0] != n or sr.shape[0] != n or sc.shape[1] != 3:
        return 0
    if ca.shape[0] != k or cb.shape[0] != k or cr.shape[0] != k or ca.shape[1] != 3 or cb.shape[1] != 3:
        return 0
    if bc.shape[0] != m or bh.shape[0] != m or br.shape[0] != m or bc.shape[1] != 3 or bh.shape[1] != 3:
        return 0
    if br.shape[1] != 3 or br.shape[2] != 3 or rot.shape[0] != m:
        return 0
    if known.shape[0] != n + k + m or ws.shape[0] != workspace_size(n + 2 * k + m, n + k + m, n + k + 3 * m):
        return 0
    if not (
        _ids_match(ids_s, known, 0, n, by_row & 1)
        and _ids_match(ids_c, known, n, k, by_row & 2)
        and _ids_match(ids_b, known, n + k, m, by_row & 4)
    ):
        return 0
    tol = prm[5]
    for p in range(n + 2 * k + m):  # _update_block tells updated points by their stamp: every one must be older
        if not ws[p * STATE_COLS + 9] < stamp:
            return 0
    for i in range(n):
        if not (_finite3(sc, i) and math.isfinite(sr[i]) and sr[i] >= 0.0):
            return 0
    for i in range(k):
        if not (_finite3(ca, i) and _finite3(cb, i) and math.isfinite(cr[i]) and cr[i] >= 0.0):
            return 0
    for i in range(m):
        if not _finite3(bc, i):
            return 0
        for c in range(3):
            if not (math.isfinite(bh[i, c]) and bh[i, c] >= 0.0):
                return 0
        if not _proper_rotation(br, i, tol):
            return 0
    # the frame is the common case: take it (sizes, rotations, seen), then the Kalman update in point order
    state, _pv, _sigma, sizes, _inflated, seen = layout(ws, n + 2 * k + m, n + k + m, n + k + 3 * m)
    q, r2, v02, gate, reinit = prm[0], prm[1], prm[2], prm[3], prm[4]
    for i in range(n):
        sizes[i] = sr[i]
    for i in range(k):
        sizes[n + i] = cr[i]
    for i in range(m):
        for c in range(3):
            sizes[n + k + 3 * i + c] = bh[i, c]
            for r in range(3):
                rot[i, c, r] = br[i, c, r]
    for i in range(n + k + m):
        seen[i] = stamp
    _update_block(state, 0, sc, stamp, q, r2, v02, gate, reinit, counts)
    _update_block(state, n, ca, stamp, q, r2, v02, gate, reinit, counts)
    _update_block(state, n + k, cb, stamp, q, r2, v02, gate, reinit, counts)
    _update_block(state, n + 2 * k, bc, stamp, q, r2, v02, gate, reinit, counts)
    return 1


@njit(cache=True)
def _predict(ws, rows, t, q, coast, n_p):
    """Each point's position and velocity predicted to ``t`` and the position std per obstacle row, in the
    workspace ``ws`` of ``n_p`` points (S = len(rows) - n_p, R from the length of ``ws``). Returns the offsets
    (row_sigma, sizes, inflated) in ``ws`` and S.

    tau = max(t - t_k, 0); the position is extrapolated over min(tau, coast) and the velocity reported as 0 past
    ``coast``; the variance P_pp + 2 tau P_pv + tau^2 P_vv + q tau^3 / 3 keeps growing with tau.
    ``row_sigma[r]`` is the largest std [m] of the points of row r. Flat indices, no views: the control tick's.
    """
    n_s = rows.shape[0] - n_p
    pos = n_p * STATE_COLS
    vel = pos + 3 * n_p
    sig = vel + 3 * n_p
    n_r = (ws.shape[0] - sig - 2 * n_s) // 2
    for r in range(n_r):
        ws[sig + r] = 0.0
    for p in range(n_p):
        o = p * STATE_COLS
        tau = t - ws[o + 9]
        if not tau > 0.0:  # also NaN: no extrapolation
            tau = 0.0
        h = tau if tau < coast else coast
        keep = 1.0 if tau <= coast else 0.0
        for i in range(3):
            v = ws[o + 3 + i]
            ws[pos + 3 * p + i] = ws[o + i] + h * v
            ws[vel + 3 * p + i] = keep * v
        var = ws[o + 6] + 2.0 * tau * ws[o + 7] + tau * tau * ws[o + 8] + q * tau * tau * tau / 3.0
        sigma = math.sqrt(var) if var > 0.0 else 0.0
        r = sig + rows[p]
        if sigma > ws[r]:
            ws[r] = sigma
    return sig, sig + n_r, sig + n_r + n_s, n_s


@njit(cache=True)
def predict_points(ws, rows, t, q, coast, n_p):
    """:func:`_predict` (positions, velocities and ``row_sigma`` predicted to ``t`` in ``ws``) without its offsets."""
    _predict(ws, rows, t, q, coast, n_p)


@njit(cache=True)
def _grow(g, bound):
    """``min(g, bound)``, and ``bound`` for a NaN ``g``."""
    return g if g <= bound else bound


@njit(cache=True)
def inflate_sizes(base, size_row, row_sigma, k, bound, out):
    """``out[i] = base[i] + min(k row_sigma[size_row[i]], bound)``: radii and box half extents grown by the
    uncertainty [m] (docs/algorithm.md §9.4). A NaN sigma grows by ``bound``."""
    for i in range(base.shape[0]):
        out[i] = base[i] + _grow(k * row_sigma[size_row[i]], bound)


#: The one signature of :func:`predict_inflate` (compiled at import; :data:`PREDICT_INFLATE` is its entry).
PREDICT_INFLATE_SIG = "void(float64[::1], int64[::1], float64, float64, float64, float64, float64, int64)"


@njit(PREDICT_INFLATE_SIG, cache=True)
def predict_inflate(ws, rows, t, q, coast, k, bound, n_p):
    """:func:`_predict`, then the inflated sizes ``sizes[i] + min(k row_sigma[size_row[i]], bound)`` written
    into the workspace (:func:`inflate_sizes`' numbers): the control tick's prediction and inflation in one call."""
    sig, size, out, n_s = _predict(ws, rows, t, q, coast, n_p)
    for i in range(n_s):
        ws[out + i] = ws[size + i] + _grow(k * ws[sig + rows[n_p + i]], bound)


@njit(cache=True)
def valid_rows(a, b, size, rot, tol, out):
    """Which rows of one shape kind are measurements: points ``a``, ``b`` (N, 3) finite, every size (N, w) finite
    and >= 0, and, when ``rot`` has N rows, a finite proper rotation (max |R^T R - I| <= tol, det R > 0; the rule of
    ``pliant.geometry.obstacles.proper_rotations``). Writes ``out`` (N,) bool; returns the number of bad rows."""
    n = a.shape[0]
    bad = 0
    check_rot = rot.shape[0] == n
    for i in range(n):
        ok = _finite3(a, i) and _finite3(b, i)
        for c in range(size.shape[1]):
            s = size[i, c]
            if not (math.isfinite(s) and s >= 0.0):
                ok = False
        if ok and check_rot:
            ok = _proper_rotation(rot, i, tol)
        out[i] = ok
        if not ok:
            bad += 1
    return bad


#: The compiled :func:`predict_inflate` without numba's type dispatch (~0.5 us of its ~1.2 us per call, the control
#: tick's). It does not check its arguments' types: pass only the estimator's own workspace and row maps (float64
#: and int64, C-contiguous: ``ObstacleEstimator._build`` makes them so) and numbers.
PREDICT_INFLATE = predict_inflate.get_overload(PREDICT_INFLATE_SIG)
