"""numba kernel of the own-torque discount: the error that sets the DMP's time scaling (docs/algorithm.md §3.9).

Private module. :func:`discounted_error` is the compiled form of :mod:`pliant.dmp.held`'s ``explained_torque``,
``own_error`` and ``time_scaling_error`` (the readable reference; tests hold the two together to 1e-12 m away
from singular configurations). Both the fused tick and the staged path call it, so the two paths stay
bit-identical, and the tick no longer leaves the compiled call when a soft joint limit acts (8 % of S1's ticks;
such a tick cost ~4× a plain one before).

The two solves are Cholesky factorisations, not held.py's LU: ``M`` and ``J M⁻¹ Jᵀ + ε I`` are symmetric positive
definite, and a factorisation that fails (a non-finite or indefinite matrix) keeps ``e_p`` whole, as a failed
solve does there (the conservative side: nothing is explained). No allocation: the work buffer is the caller's.
numba checks a cached kernel against its own file only: after editing this file in an editable install, the fused
kernel that inlines it runs the old code until ``pliant warmup --rebuild``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pliant._types import FloatArray
from pliant.dmp.held import LAMBDA_INV_EPS


def work_size(n: int) -> int:
    """Float64 slots of :func:`discounted_error`'s work buffer for n joints: L_M (n, n), X = M⁻¹ Jᵀ (n, 6),
    L_Λ (6, 6), the force (6,) and the explained torque (n,)."""
    return n * n + 6 * n + 36 + 6 + n


@njit(cache=True, inline="always")
def _cholesky(A, L, at, m):
    """Lower Cholesky factor of the symmetric (m, m) ``A`` into ``L[at : at + m*m]`` (row-major); False when ``A`` is
    not positive definite (or not finite)."""
    for j in range(m):
        s = A[j, j]
        for k in range(j):
            s -= L[at + j * m + k] * L[at + j * m + k]
        if not s > 0.0:  # also NaN
            return False
        d = math.sqrt(s)
        L[at + j * m + j] = d
        for i in range(j + 1, m):
            v = A[i, j]
            for k in range(j):
                v -= L[at + i * m + k] * L[at + j * m + k]
            L[at + i * m + j] = v / d
    return True


@njit(cache=True, inline="always")
def _solve_in_place(L, at, m, x, x0, stride):
    """``x ← A⁻¹ x`` with ``A = L Lᵀ`` (``L`` from :func:`_cholesky`); ``x``'s entries ``x[x0 + k * stride]``."""
    for i in range(m):  # L y = x
        v = x[x0 + i * stride]
        for k in range(i):
            v -= L[at + i * m + k] * x[x0 + k * stride]
        x[x0 + i * stride] = v / L[at + i * m + i]
    for i in range(m - 1, -1, -1):  # Lᵀ z = y
        v = x[x0 + i * stride]
        for k in range(i + 1, m):
            v -= L[at + k * m + i] * x[x0 + k * stride]
        x[x0 + i * stride] = v / L[at + i * m + i]


@njit(cache=True)
def discounted_error(q, J, M, tau_jl, lower, upper, margin, kp, e_p, work, e_tau):
    """``e_tau`` (3,) [m]: ``e_p`` less the part the soft joint-limit torque explains (held.py, §3.9).

    Args:
        q: Joint positions (n,) [rad].
        J: Flange Jacobian (6, n), rows [v; ω].
        M: Joint-space inertia (n, n) [kg m²], both triangles.
        tau_jl: Soft joint-limit torque (n,) [Nm].
        lower, upper: Position limits (n,) [rad]; ``margin`` the soft band's width [rad], > 0.
        kp: Translational stiffness K_p (at least 3 entries; the first 3 used) [N/m]; any ≤ 0 explains nothing.
        e_p: Tracking error ``p − y`` (3,) [m].
        work: Scratch of :func:`work_size` (n) float64 slots.
        e_tau: Output (3,) [m]; may not alias ``e_p``.

    Returns:
        True when a share of ``e_p`` was removed, False when ``e_tau`` is ``e_p`` (nothing explained).
    """
    n = q.shape[0]
    for r in range(3):
        e_tau[r] = e_p[r]
    if not (kp[0] > 0.0 and kp[1] > 0.0 and kp[2] > 0.0):  # no spring to balance anything with
        return False
    if not margin > 0.0:  # no soft band (the callers never ask then)
        return False
    at_x, at_l6 = n * n, n * n + 6 * n
    at_f, at_tau = at_l6 + 36, at_l6 + 42
    for k in range(n):  # explained_torque: all of it in the band's outer half, fading to none at the limit
        depth = max(max(lower[k] + margin - q[k], q[k] - (upper[k] - margin)), 0.0)
        share = min(max(2.0 * (1.0 - depth / margin), 0.0), 1.0)
        work[at_tau + k] = share * tau_jl[k]
    if not _cholesky(M, work, 0, n):
        return False
    for c in range(6):  # X = M⁻¹ Jᵀ, column c in work[at_x + k*6 + c]
        for k in range(n):
            work[at_x + k * 6 + c] = J[c, k]
        _solve_in_place(work, 0, n, work, at_x + c, 6)
    for i in range(6):
        f = 0.0
        for k in range(n):
            f += work[at_x + k * 6 + i] * work[at_tau + k]  # (J M⁻¹ τ_own)_i = Σ_k X[k, i] τ_k
        work[at_f + i] = f
    if not _cholesky_lambda(J, work, at_x, at_l6, n):  # Λ⁻¹ = J M⁻¹ Jᵀ + ε I, factored
        return False
    _solve_in_place(work, at_l6, 6, work, at_f, 1)
    s2 = 0.0
    for r in range(3):  # e_own = K_p⁻¹ F_P, kept in the force slots
        work[at_f + r] = work[at_f + r] / kp[r]
        s2 += work[at_f + r] * work[at_f + r]
    norm = math.sqrt(s2)
    if not norm > 1e-12:  # zero (no own torque), or non-finite: keep e_p
        return False
    along = 0.0
    for r in range(3):
        along += e_p[r] * (work[at_f + r] / norm)
    along = min(max(along, 0.0), norm)
    for r in range(3):
        e_tau[r] = e_p[r] - along * (work[at_f + r] / norm)
    return along > 0.0


@njit(cache=True, inline="always")
def _cholesky_lambda(J, work, at_x, at_l6, n):
    """Cholesky factor of ``J X + ε I`` (X = M⁻¹ Jᵀ in ``work[at_x:]``) into ``work[at_l6 : at_l6 + 36]``."""
    for j in range(6):
        for i in range(j, 6):  # the lower triangle: (J X)_{ij} = Σ_k J[i, k] X[k, j]
            v = 0.0
            for k in range(n):
                v += J[i, k] * work[at_x + k * 6 + j]
            if i == j:
                v += LAMBDA_INV_EPS
            for k in range(j):
                v -= work[at_l6 + i * 6 + k] * work[at_l6 + j * 6 + k]
            if i == j:
                if not v > 0.0:
                    return False
                work[at_l6 + j * 6 + j] = math.sqrt(v)
            else:
                work[at_l6 + i * 6 + j] = v / work[at_l6 + j * 6 + j]
    return True


def load_discount_kernel(lower: FloatArray, upper: FloatArray, kp: FloatArray) -> None:
    """Call :func:`discounted_error` once on a dummy state with the caller's own position limits and stiffness, so
    that numba loads (or compiles) now the signature the caller's ticks will use: a staged controller would
    otherwise do it at its first tick in a soft band, inside the loop (~1 s on a cold cache; a real-time loop would
    lose its cycles). The limits and gains are passed as they are, because numba types a read-only array apart from
    a writable one."""
    n = lower.shape[0]
    z = np.zeros(n)
    discounted_error(z, np.zeros((6, n)), np.eye(n), z, lower, upper, 0.1, kp, np.zeros(3), np.zeros(work_size(n)),
                     np.zeros(3))  # fmt: skip
