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
from pliant.geometry.quaternion import jr_dot_nb, jr_inv_nb, jr_nb, mv3_nb, quat_exp_nb, quat_mul_nb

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
    acc = np.zeros(6)
    for i in range(mw.shape[0]):
        d = x - mw[i, 6]
        psi = math.exp(-mw[i, 7] * d * d)
        s += psi
        for j in range(6):
            acc[j] += psi * mw[i, j]
    f = x / (s + 1e-12)
    for j in range(6):
        st[FP + j] = f * acc[j]


@njit(cache=True)
def _rates(st: np.ndarray, cfg: np.ndarray, e_p: np.ndarray, v_obs: np.ndarray) -> np.ndarray:
    """``[ż, ė, ż_Q, ė_Q]`` (12,) at the current state, with τ = st[TAU]."""
    tau = st[TAU]
    az, bz, ce, kv = cfg[AZ], cfg[BZ], cfg[CE], cfg[KV]
    out = np.empty(12)
    for i in range(3):
        sf = 0.0
        sq = 0.0
        for j in range(3):
            sf += cfg[SP + 3 * i + j] * st[FP + j]
            sq += cfg[SQ + 3 * i + j] * st[FQ + j]
        out[i] = (az * (bz * st[E + i] - st[Z + i] - ce * e_p[i]) + sf + st[ACC + i]) / tau
        out[3 + i] = -(st[Z + i] + kv * v_obs[i]) / tau
        out[6 + i] = (-az * (bz * st[EQ + i] + st[ZQ + i]) + sq) / tau
    vq = v_obs[3:6].copy()
    if cfg[EXACTQ] != 0.0:
        vq = mv3_nb(jr_inv_nb(st[EQ : EQ + 3].copy()), vq)
    for i in range(3):
        out[9 + i] = (st[ZQ + i] - kv * vq[i]) / tau
    return out


@njit(cache=True)
def dmp_evaluate(st: np.ndarray, cfg: np.ndarray, mw: np.ndarray, e_p: np.ndarray, v_obs: np.ndarray) -> None:
    """Refresh the cached forcing and the reference block ``st[REF:]`` at the current state."""
    _forcing(st, mw)
    r = _rates(st, cfg, e_p, v_obs)
    tau, taud = st[TAU], st[TAUD]
    e_q = st[EQ : EQ + 3].copy()
    de_q = r[9:12].copy()
    for i in range(3):
        dde = -(r[i] + taud * r[3 + i]) / tau
        st[REF + i] = st[G + i] - st[E + i]
        st[REF + 3 + i] = st[DG + i] - r[3 + i]
        st[REF + 6 + i] = st[DDG + i] - dde
    dde_q = (r[6:9] - taud * de_q) / tau
    q_d = quat_mul_nb(quat_exp_nb(-0.5 * e_q), cfg[QG : QG + 4])
    j = jr_nb(e_q)
    w_d = -mv3_nb(j, de_q)
    jd = jr_dot_nb(e_q, de_q)
    if cfg[EXACTQ] != 0.0:
        # ω_d = (−J_r z_Q + k_v v_obs,Q)/τ exactly, so differentiate that form (v̇_obs neglected).
        z_q = st[ZQ : ZQ + 3].copy()
        dw_d = -(mv3_nb(jd, z_q) + mv3_nb(j, r[6:9].copy()) + taud * w_d) / tau
    else:
        dw_d = -mv3_nb(j, dde_q) - mv3_nb(jd, de_q)
    st[REF + 9 : REF + 13] = q_d
    st[REF + 13 : REF + 16] = w_d
    st[REF + 16 : REF + 19] = dw_d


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
    vq = v_obs[3:6].copy()
    if cfg[EXACTQ] != 0.0:
        vq = mv3_nb(jr_inv_nb(st[EQ : EQ + 3].copy()), vq)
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
