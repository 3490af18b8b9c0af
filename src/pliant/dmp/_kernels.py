"""numba kernel of the coupled virtual DMP: one in-place update of a preallocated state per tick.

Private module. The maths is the one of :mod:`pliant.dmp.position` and :mod:`pliant.dmp.orientation`
(tests compare them); the layout below is shared with :mod:`pliant.dmp.virtual`.

Per tick (docs/algorithm.md §3.2, §3.8, §3.9): τ and τ̇ from the current ``e_p`` (or the part of it that is not
the controller's own doing); semi-implicit Euler of (z, e, z_Q, e_Q)
with the forcing cached at the current phase; exact phase update ``x ← x exp(−α_x dt/τ)``; optional new goal
(eq. 15, S recomputed); then the reference (y, ẏ, ÿ, Q_d, ω_d, ω̇_d) evaluated at the new state with the
same τ, τ̇, ``e_p`` and ``v_obs``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pliant.dmp.phase import time_scale, time_scale_rate
from pliant.dmp.scaling import SCALE_NONE, scaling_matrix_nb
from pliant.geometry._tuples import jr_dot_t, jr_inv_t, jr_t, mv3_t, quat_exp_t, quat_mul_t

# ---- state vector ``st`` ----------------------------------------------------------------------------
X, TAU, TAUD = 0, 1, 2
E, Z, EQ, ZQ = 3, 6, 9, 12  # e = g − y, z (eq. 1), e_Q, z_Q
G, DG, DDG = 15, 18, 21  # goal and its derivatives
FP, FQ = 24, 27  # unscaled forcing at the current phase (cached)
REF = 30  # y(3) dy(3) ddy(3) Q_d(4) w_d(3) dw_d(3)
ACC = REF + 19  # an external acceleration coupling p (3,) [m] added to τ ż (a classic DMP obstacle term)
N_STATE = ACC + 3

# ---- configuration vector ``cfg`` -------------------------------------------------------------------
AZ, BZ, AX, CE, KV, TAU0, ASIG, CSIG, NORM, EXACTQ, KIND = range(11)
NWB, Y0, Y0D, GD = 11, 14, 17, 20
SP, SQ, QG = 23, 32, 41
N_CFG = 45

# ---- return codes -----------------------------------------------------------------------------------
OK, BAD_SHAPE, NOT_FINITE, BAD_DT = 0, 1, 2, 3
SCALE_SHIFT = 4  # scaling status bits are returned shifted by this amount

HAS_GOAL, HAS_DGOAL, HAS_DDGOAL = 1, 2, 4


@njit(cache=True)
def _forcing(st: np.ndarray, mw: np.ndarray) -> None:
    """Eq. 17 for all 6 dimensions at ``st[X]``, unscaled, into ``st[FP:FP+6]``."""
    x = st[X]
    s = 0.0
    a0 = a1 = a2 = a3 = a4 = a5 = 0.0  # scalars, not an array: no allocation per tick
    for i in range(mw.shape[0]):
        d = x - mw[i, 6]
        psi = math.exp(-mw[i, 7] * d * d)
        s += psi
        a0 += psi * mw[i, 0]
        a1 += psi * mw[i, 1]
        a2 += psi * mw[i, 2]
        a3 += psi * mw[i, 3]
        a4 += psi * mw[i, 4]
        a5 += psi * mw[i, 5]
    f = x / (s + 1e-12)
    st[FP], st[FP + 1], st[FP + 2] = f * a0, f * a1, f * a2
    st[FP + 3], st[FP + 4], st[FP + 5] = f * a3, f * a4, f * a5


@njit(cache=True, inline="always")
def _dot3(a: np.ndarray, i: int, b: np.ndarray, j: int) -> float:
    """``a[i:i+3] · b[j:j+3]``, summed from 0.0 left to right (as the loops it replaces)."""
    acc = 0.0
    for k in range(3):
        acc += a[i + k] * b[j + k]
    return acc


@njit(cache=True, inline="always")
def _vq(st: np.ndarray, cfg: np.ndarray, v_obs: np.ndarray) -> tuple[float, float, float]:
    """The orientation share of ``v_obs``, mapped by ``J_r(e_Q)⁻¹`` in the exact-orientation mode."""
    if cfg[EXACTQ] != 0.0:
        return mv3_t(jr_inv_t(st[EQ], st[EQ + 1], st[EQ + 2]), v_obs[3], v_obs[4], v_obs[5])
    return (v_obs[3], v_obs[4], v_obs[5])


@njit(cache=True)
def _rates(st: np.ndarray, cfg: np.ndarray, e_p: np.ndarray, v_obs: np.ndarray) -> tuple[float, ...]:
    """``[ż, ė, ż_Q, ė_Q]`` (a 12-tuple) at the current state, with τ = st[TAU]."""
    tau = st[TAU]
    az, bz, ce, kv = cfg[AZ], cfg[BZ], cfg[CE], cfg[KV]
    sf0, sf1, sf2 = _dot3(cfg, SP, st, FP), _dot3(cfg, SP + 3, st, FP), _dot3(cfg, SP + 6, st, FP)
    sq0, sq1, sq2 = _dot3(cfg, SQ, st, FQ), _dot3(cfg, SQ + 3, st, FQ), _dot3(cfg, SQ + 6, st, FQ)
    vq = _vq(st, cfg, v_obs)
    return (
        (az * (bz * st[E] - st[Z] - ce * e_p[0]) + sf0 + st[ACC]) / tau,
        (az * (bz * st[E + 1] - st[Z + 1] - ce * e_p[1]) + sf1 + st[ACC + 1]) / tau,
        (az * (bz * st[E + 2] - st[Z + 2] - ce * e_p[2]) + sf2 + st[ACC + 2]) / tau,
        -(st[Z] + kv * v_obs[0]) / tau,
        -(st[Z + 1] + kv * v_obs[1]) / tau,
        -(st[Z + 2] + kv * v_obs[2]) / tau,
        (-az * (bz * st[EQ] + st[ZQ]) + sq0) / tau,
        (-az * (bz * st[EQ + 1] + st[ZQ + 1]) + sq1) / tau,
        (-az * (bz * st[EQ + 2] + st[ZQ + 2]) + sq2) / tau,
        (st[ZQ] - kv * vq[0]) / tau,
        (st[ZQ + 1] - kv * vq[1]) / tau,
        (st[ZQ + 2] - kv * vq[2]) / tau,
    )


@njit(cache=True)
def dmp_evaluate(st: np.ndarray, cfg: np.ndarray, mw: np.ndarray, e_p: np.ndarray, v_obs: np.ndarray) -> None:
    """Refresh the cached forcing and the reference block ``st[REF:]`` at the current state (allocation-free)."""
    _forcing(st, mw)
    r = _rates(st, cfg, e_p, v_obs)
    tau, taud = st[TAU], st[TAUD]
    e0, e1, e2 = st[EQ], st[EQ + 1], st[EQ + 2]
    d0, d1, d2 = r[9], r[10], r[11]  # ė_Q
    for i in range(3):
        dde = -(r[i] + taud * r[3 + i]) / tau
        st[REF + i] = st[G + i] - st[E + i]
        st[REF + 3 + i] = st[DG + i] - r[3 + i]
        st[REF + 6 + i] = st[DDG + i] - dde
    q_d = quat_mul_t(quat_exp_t(-0.5 * e0, -0.5 * e1, -0.5 * e2), (cfg[QG], cfg[QG + 1], cfg[QG + 2], cfg[QG + 3]))
    j = jr_t(e0, e1, e2)
    jw = mv3_t(j, d0, d1, d2)
    w0, w1, w2 = -jw[0], -jw[1], -jw[2]
    jd = jr_dot_t(e0, e1, e2, d0, d1, d2)
    if cfg[EXACTQ] != 0.0:
        # ω_d = (−J_r z_Q + k_v v_obs,Q)/τ exactly, so differentiate that form (v̇_obs neglected).
        a = mv3_t(jd, st[ZQ], st[ZQ + 1], st[ZQ + 2])
        b = mv3_t(j, r[6], r[7], r[8])
        dw = (-(a[0] + b[0] + taud * w0) / tau, -(a[1] + b[1] + taud * w1) / tau, -(a[2] + b[2] + taud * w2) / tau)
    else:
        dde_q0, dde_q1, dde_q2 = (r[6] - taud * d0) / tau, (r[7] - taud * d1) / tau, (r[8] - taud * d2) / tau
        a = mv3_t(j, dde_q0, dde_q1, dde_q2)
        b = mv3_t(jd, d0, d1, d2)
        dw = (-a[0] - b[0], -a[1] - b[1], -a[2] - b[2])
    st[REF + 9], st[REF + 10], st[REF + 11], st[REF + 12] = q_d
    st[REF + 13], st[REF + 14], st[REF + 15] = w0, w1, w2
    st[REF + 16], st[REF + 17], st[REF + 18] = dw


@njit(cache=True)
def dmp_step(
    st: np.ndarray,
    cfg: np.ndarray,
    mw: np.ndarray,
    e_p: np.ndarray,
    de_p: np.ndarray,
    e_tau: np.ndarray,
    de_tau: np.ndarray,
    v_obs: np.ndarray,
    goal: np.ndarray,
    dgoal: np.ndarray,
    ddgoal: np.ndarray,
    dt: float,
    flags: int,
) -> int:
    """Advance the DMP by ``dt`` [s] in place; returns a code (0 = ok, scaling bits << SCALE_SHIFT).

    ``e_p`` drives the coupling of eq. 1; ``e_tau`` and its rate ``de_tau`` set τ and τ̇ (eq. 4): the same
    error, or the part of it that the controller's own torques do not explain (docs/algorithm.md §3.9).
    """
    if e_p.size != 3 or de_p.size != 3 or e_tau.size != 3 or de_tau.size != 3 or v_obs.size != 6:
        return BAD_SHAPE
    if goal.size != 3 or dgoal.size != 3 or ddgoal.size != 3:
        return BAD_SHAPE
    if not (dt > 0.0 and math.isfinite(dt)):
        return BAD_DT
    for i in range(3):
        if not (math.isfinite(e_p[i]) and math.isfinite(de_p[i]) and math.isfinite(goal[i])):
            return NOT_FINITE
        if not (math.isfinite(e_tau[i]) and math.isfinite(de_tau[i])):
            return NOT_FINITE
        if not (math.isfinite(dgoal[i]) and math.isfinite(ddgoal[i])):
            return NOT_FINITE
    for i in range(6):
        if not math.isfinite(v_obs[i]):
            return NOT_FINITE
    norm = cfg[NORM] != 0.0
    e_norm = math.sqrt(e_tau[0] * e_tau[0] + e_tau[1] * e_tau[1] + e_tau[2] * e_tau[2])
    tau = time_scale(e_norm, cfg[TAU0], cfg[ASIG], cfg[CSIG], norm)
    st[TAU] = tau
    st[TAUD] = time_scale_rate(e_tau, de_tau, cfg[TAU0], cfg[ASIG], cfg[CSIG], norm)
    # Semi-implicit Euler: velocities first, positions with the new velocities.
    r = _rates(st, cfg, e_p, v_obs)
    vq = _vq(st, cfg, v_obs)
    kv = cfg[KV]
    for i in range(3):
        st[Z + i] += dt * r[i]
        st[E + i] -= dt * (st[Z + i] + kv * v_obs[i]) / tau
        st[ZQ + i] += dt * r[6 + i]
        st[EQ + i] += dt * (st[ZQ + i] - kv * vq[i]) / tau
    st[X] *= math.exp(-cfg[AX] * dt / tau)
    status = 0
    if flags & HAS_GOAL:
        for i in range(3):
            st[DG + i] = dgoal[i] if flags & HAS_DGOAL else (goal[i] - st[G + i]) / dt
            st[DDG + i] = ddgoal[i] if flags & HAS_DDGOAL else 0.0
            st[G + i] = goal[i]
        kind = int(cfg[KIND])
        if kind != SCALE_NONE:
            sp = np.empty((3, 3))
            status = scaling_matrix_nb(
                cfg[Y0D : Y0D + 3],
                cfg[GD : GD + 3],
                cfg[Y0 : Y0 + 3],
                st[G : G + 3].copy(),
                kind,
                cfg[NWB : NWB + 3],
                sp,
            )
            for i in range(3):
                for j in range(3):
                    cfg[SP + 3 * i + j] = sp[i, j]
    else:
        for i in range(3):
            st[DG + i] = 0.0
            st[DDG + i] = 0.0
    dmp_evaluate(st, cfg, mw, e_p, v_obs)
    return status << SCALE_SHIFT
