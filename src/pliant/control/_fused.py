"""numba kernel of the whole arithmetic of one control tick: the stage kernels composed in one compiled call.

Private module; the documented API is :class:`pliant.control.fused.FusedTick`. The kernel calls the same named
kernels as the staged :meth:`~pliant.control.controller.Controller.step` (kinematics, avoidance, impedance,
nullspace, soft joint limits, velocity barrier, torque shaping, DMP step) in the same order on the same numbers,
so the two paths agree to the last bits (tests hold them together); what it saves is ~10 dispatches and the
Python objects between them (docs/algorithm.md §1.6).

Argument groups cross as plain tuples in a fixed order (see ``FusedTick`` for who builds them); the outputs go to
one preallocated float64 buffer whose layout is given by the offsets below (n joints, C capsules).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pliant._numba_views import view2d, view3d
from pliant.avoidance._kernels import avoidance_kernel
from pliant.control._discount import discounted_error
from pliant.control._kernels import (
    joint_limit_torque,
    joint_velocity_barrier,
    nullspace_torque,
    shape_torque,
    task_torque,
)
from pliant.dmp import _kernels as D
from pliant.robot._kernels import chain_kinematics, rotation_to_quaternion

# ---- the bits the kernel returns ------------------------------------------------------------------------
CLIPPED, RATE_LIMITED, TORQUE_NONFINITE = 1, 2, 4  # shape_torque's bits
AVOID_NONFINITE = 8  # the avoidance signal was not finite: dropped (q_dot_obs = 0), the DMP not stepped
JL_ACTIVE = 16  # a soft joint-limit torque acts this tick
STEPPED = 32  # the DMP was stepped (while JL_ACTIVE, with the own-torque discount of §3.9)
DMP_SHIFT = 8  # dmp_step's return code, shifted

# ---- the scalar outputs (the first slots of the buffer) --------------------------------------------------
S_M, S_DMIN, S_BI, S_BJ, S_PRINTED, S_SAT, S_CONTACT, S_DROPPED, S_DMDT, S_COLUMN = range(10)
N_SCALARS = 10
REF_WIDTH = 19  # y, dy, ddy, Q_d, w_d, dw_d: the reference tracked this tick


def layout(n: int) -> dict[str, tuple[int, int]]:
    """(start, stop) of each vector output in the buffer for n joints."""
    sizes = (
        ("tau_cmd", n), ("tau_task", n), ("tau_null", n), ("e", 6), ("p", 3), ("Q", 4), ("de_p", 3),
        ("ref", REF_WIDTH), ("tau_sum", n), ("g", n),
    )  # fmt: skip
    out, at = {}, N_SCALARS
    for name, size in sizes:
        out[name] = (at, at + size)
        at += size
    return out


@njit(cache=True)
def fused_tick(q, dq, M, g, chain, kin, avoid, obstacles, impedance, null, limits, safety, dmp, out):
    """Fill ``out`` with one tick's torques and terms and step the DMP in place; returns the bits above.

    Args (plain tuples):
        q, dq: Measured joint positions [rad] and velocities [rad/s], finite, (n,).
        M, g: Joint-space inertia [kg m²] (n, n) and gravity torque [Nm] (n,) of this configuration (Pinocchio's
            own buffers: read, and ``g`` copied to ``out``, before anything else can change them).
        chain: (place_R, place_p, flange, cap_link, cap_a, cap_b, flange_rotation, turned): the constants of
            :func:`chain_kinematics` and the flange frame's rotation in the last link (used when ``turned``).
        kin: (origins, R, J, A, B, J_A, J_B, R_links, Q_raw) kinematics buffers, overwritten.
        avoid: (use, capsule radius, capsule weight, params, workspace) of the avoidance kernel.
        obstacles: The avoidance kernel's obstacle rows this tick.
        impedance: (K, D, band, eo_prev, e_v, F).
        null: (use, d_n, unit_basis, Z, dq_null, minors) — ``dq_null`` receives q_dot_obs (eq. 7), ``minors``
            (6, 6) is the null vector's scratch.
        limits: (margin, lower, upper, stiffness, damping, tau_jl, discount, onset, use_onset, rate, tau_v,
            held): ``held`` the own-torque discount's work buffer, its last 3 slots the e_tau of the last tick
            that took the discount.
        safety: (tau_max, last, has_last, max_step).
        dmp: (step, st, cfg, mw, goal, dgoal, ddgoal, dt, goal_flags): ``step`` False when the DMP is paused or the
            controller faulted.
        out: The output buffer (:func:`layout`).
    """
    n = q.shape[0]
    lay_tc, lay_tt, lay_tn = N_SCALARS, N_SCALARS + n, N_SCALARS + 2 * n
    at = N_SCALARS + 3 * n
    lay_e, lay_p, lay_q, lay_dep, lay_ref = at, at + 6, at + 9, at + 13, at + 16
    lay_sum = lay_ref + REF_WIDTH
    lay_g = lay_sum + n
    tau_cmd = out[lay_tc : lay_tc + n]
    tau_task = out[lay_tt : lay_tt + n]
    tau_null = out[lay_tn : lay_tn + n]
    e = out[lay_e : lay_e + 6]
    p = out[lay_p : lay_p + 3]
    Q = out[lay_q : lay_q + 4]
    de_p = out[lay_dep : lay_dep + 3]
    ref = out[lay_ref : lay_ref + REF_WIDTH]
    tau_sum = out[lay_sum : lay_sum + n]
    for k in range(n):  # the tick's gravity torque, kept with its outputs (``g`` may be Pinocchio's own buffer)
        out[lay_g + k] = g[k]
    place_R, place_p, flange, cap_link, cap_a, cap_b, flange_rotation, turned = chain
    origins, R_raw, J, A, B, J_A, J_B, R_links, R = kin
    # 1. Kinematics (RobotModel.update).
    chain_kinematics(q, place_R, place_p, flange, cap_link, cap_a, cap_b, origins, R_raw, J, A, B, J_A, J_B, R_links)
    if turned:
        for r in range(3):
            for c in range(3):
                R[r, c] = R_raw[r, 0] * flange_rotation[0, c] + R_raw[r, 1] * flange_rotation[1, c]
                R[r, c] += R_raw[r, 2] * flange_rotation[2, c]
    else:
        R[:, :] = R_raw
    rotation_to_quaternion(R, Q)
    for r in range(3):
        p[r] = origins[n, r]
    st = dmp[1]
    for k in range(REF_WIDTH):
        ref[k] = st[D.REF + k]
    # 2. The DMP coupling's errors: e_p = p - y (eq. 1), its rate from the flange twist.
    for r in range(3):
        v = 0.0
        for k in range(n):
            v += J[r, k] * dq[k]
        de_p[r] = v - ref[3 + r]
    # 3. Avoidance (eqs. 6, 11-14).
    bits = 0
    use_avoid, radius, weight, aparams, work = avoid
    dq_null = null[4]
    v_obs = work[5]
    if use_avoid:
        stats = avoidance_kernel((A, B, J_A, J_B, radius, weight, J), obstacles, aparams, work)
        out[S_M], out[S_DMIN], out[S_BI], out[S_BJ] = stats[0], stats[1], stats[2], stats[3]
        out[S_PRINTED], out[S_SAT], out[S_CONTACT], out[S_DROPPED] = stats[4], stats[5], stats[6], stats[7]
        out[S_DMDT] = stats[10]
        dq_obs = work[4]
        finite = True
        for k in range(n):
            finite = finite and math.isfinite(dq_obs[k])
        for r in range(6):
            finite = finite and math.isfinite(v_obs[r])
        if finite:
            for k in range(n):
                dq_null[k] = dq_obs[k]
        else:  # never reached with bounded rows; if geometry fails, drop the observation, not the robot
            bits |= AVOID_NONFINITE
            dq_null[:] = 0.0
            v_obs[:] = 0.0
    else:
        dq_null[:] = 0.0
        v_obs[:] = 0.0
    # 4. Impedance (eq. 5) + nullspace (eqs. 7-10) + soft joint limits (§5.5) + velocity barrier (§7.8).
    K, Dm, band, eo_prev, e_v, F = impedance
    task_torque(Q, J, dq, ref[3:6], ref[9:13], ref[13:16], p, ref[0:3], K, Dm, band, eo_prev, e, e_v, F, tau_task)
    use_null, d_n, unit_basis, Z, _, minors = null
    column = -1
    if use_null:
        column = nullspace_torque(J, M, dq, dq_null, d_n, unit_basis, Z, tau_null, minors)
    else:
        tau_null[:] = 0.0
    out[S_COLUMN] = column
    margin, lower, upper, stiffness, damping, tau_jl, discount, onset, use_onset, rate, tau_v, held = limits
    if margin > 0.0:
        if joint_limit_torque(q, dq, lower, upper, margin, stiffness, damping, tau_jl):
            bits |= JL_ACTIVE
            for k in range(n):
                tau_null[k] = tau_null[k] + tau_jl[k]
    if use_onset and joint_velocity_barrier(dq, onset, M, rate, tau_v):
        for k in range(n):
            tau_null[k] = tau_null[k] + tau_v[k]
    # 5. Safety shaping (§7.2): finite check, saturation, rate limit (a non-finite torque: Python holds).
    for k in range(n):
        tau_sum[k] = (g[k] + tau_task[k]) + tau_null[k]
    tau_max, last, has_last, max_step = safety
    shaped = shape_torque(tau_sum, tau_max, last, has_last, max_step, tau_cmd)
    bits |= shaped
    if shaped & TORQUE_NONFINITE:
        return bits
    # 6. DMP step (eqs. 1-4, 15) with this tick's goal, unless paused or faulted; while a soft joint limit acts, the
    #    time scaling sees e_p less what the limit's torque explains (the own-torque discount, §3.9).
    step, _, cfg, mw, goal, dgoal, ddgoal, dt, goal_flags = dmp
    if not step or bits & AVOID_NONFINITE:
        return bits
    e_tau = e[0:3]
    if discount and bits & JL_ACTIVE:
        w = held.shape[0] - 3
        e_tau = held[w:]
        discounted_error(q, J, M, tau_jl, lower, upper, margin, K, e[0:3], held[:w], e_tau)
    code = D.dmp_step(st, cfg, mw, e[0:3], de_p, e_tau, de_p, v_obs, goal, dgoal, ddgoal, dt, goal_flags)
    return bits | STEPPED | (code << DMP_SHIFT)


# ---- the arena: one float64 array for the constants, state and buffers of the kernel, one int64 table --------------
# A numba call unboxes every array it is given (~50 ns each): ~100 arrays and scalars in tuples cost 5.6 µs, more
# than the arithmetic at 20 obstacles. ``fused_tick_packed`` takes the arrays that live across ticks as views of one
# ``arena`` (described by ``table``: per entry its start and three dimensions) and only what changes per tick as
# arguments, and builds the tuples of :func:`fused_tick` inside (free).
(
    E_PLACE_R, E_PLACE_P, E_FLANGE, E_CAP_A, E_CAP_B, E_FLANGE_ROT, E_RADIUS, E_WEIGHT, E_VBOUND, E_K, E_D, E_LOWER,
    E_UPPER, E_ONSET, E_TAU_MAX, E_ZERO3, E_ORIGINS, E_R_RAW, E_J, E_A, E_B, E_J_A, E_J_B, E_R_LINKS, E_R, E_EO_PREV,
    E_E_V, E_WRENCH, E_Z, E_DQ_NULL, E_TAU_JL, E_TAU_V, E_ACC, E_COLUMN_WEIGHT, E_DM_DQ, E_DQ_OBS, E_V_OBS,
    E_CAPSULE_MIN, E_BOUNDS, E_OUT, E_SCALARS, E_CAP_LINK, E_PAIRS, E_HELD, E_MINORS,
) = range(45)  # fmt: skip
N_ENTRIES = 45
INT_ENTRIES = (E_CAP_LINK, E_PAIRS)  # stored in the table's tail, not the float arena
# scalars: flags and gains of the stages, then the avoidance kernel's KernelParams scalars in their order
(
    SC_TURNED, SC_USE_AVOID, SC_BAND, SC_USE_NULL, SC_DN, SC_UNIT, SC_MARGIN, SC_JL_K, SC_JL_D, SC_DISCOUNT,
    SC_USE_ONSET, SC_RATE, SC_MAX_STEP, SC_RHO, SC_DMIN, SC_KAPPA, SC_LAMBDA_C, SC_INFLUENCE, SC_BOX_INFLUENCE,
    SC_BETA, SC_LAW, SC_SLOTS, SC_SOFT, SC_MAX_TASK_SPEED, SC_VEL_AWARE, SC_VEL_GAIN, SC_VEL_LAMBDA,
) = range(27)  # fmt: skip
N_SCALAR_PARAMS = 27


@njit(cache=True, inline="always")
def _v1(arena, table, k):
    s = table[4 * k]
    return arena[s : s + table[4 * k + 1]]


@njit(cache=True, inline="always")
def _v2(arena, table, k):
    s, a, b = table[4 * k], table[4 * k + 1], table[4 * k + 2]
    return view2d(arena[s:], a, b)


@njit(cache=True, inline="always")
def _v3(arena, table, k):
    s, a, b, c = table[4 * k], table[4 * k + 1], table[4 * k + 2], table[4 * k + 3]
    return view3d(arena[s:], a, b, c)


@njit(cache=True)
def fused_tick_packed(q, dq, M, g, arena, table, prev, scratch, obstacles, st, cfg, mw, goal, dgoal, last, has_last,
                      step, dt, goal_flags):  # fmt: skip
    """:func:`fused_tick` with its constants, state and buffers as views of ``arena`` (see ``E_*``; ``table`` holds
    each entry's start and dimensions, the int entries in its tail); ``prev`` is the avoidance's normal memory and
    ``scratch`` its sphere pass's scratch (both sized per observation),
    ``last`` the rate limit's last command (``has_last``), the rest as in :func:`fused_tick`."""
    sc = _v1(arena, table, E_SCALARS)
    chain = (
        _v3(arena, table, E_PLACE_R), _v2(arena, table, E_PLACE_P), _v1(arena, table, E_FLANGE),
        _v1(table, table, E_CAP_LINK), _v2(arena, table, E_CAP_A), _v2(arena, table, E_CAP_B),
        _v2(arena, table, E_FLANGE_ROT), sc[SC_TURNED] != 0.0,
    )  # fmt: skip
    kin = (
        _v2(arena, table, E_ORIGINS), _v2(arena, table, E_R_RAW), _v2(arena, table, E_J), _v2(arena, table, E_A),
        _v2(arena, table, E_B), _v3(arena, table, E_J_A), _v3(arena, table, E_J_B), _v3(arena, table, E_R_LINKS),
        _v2(arena, table, E_R),
    )  # fmt: skip
    params = (
        sc[SC_RHO], sc[SC_DMIN], sc[SC_KAPPA], sc[SC_LAMBDA_C], sc[SC_INFLUENCE], sc[SC_BOX_INFLUENCE], sc[SC_BETA],
        int(sc[SC_LAW]), sc[SC_SLOTS], sc[SC_SOFT] != 0.0, sc[SC_MAX_TASK_SPEED], _v1(arena, table, E_VBOUND),
        _v2(table, table, E_PAIRS), sc[SC_VEL_AWARE] != 0.0, sc[SC_VEL_GAIN], sc[SC_VEL_LAMBDA],
    )  # fmt: skip
    empty = arena[0:0]
    work = (
        prev, _v2(arena, table, E_ACC), _v1(arena, table, E_COLUMN_WEIGHT), _v1(arena, table, E_DM_DQ),
        _v1(arena, table, E_DQ_OBS), _v1(arena, table, E_V_OBS), _v1(arena, table, E_CAPSULE_MIN),
        view2d(empty, 0, 0), view3d(empty, 0, 0, 0), _v2(arena, table, E_BOUNDS), scratch,
    )  # fmt: skip
    avoid = (sc[SC_USE_AVOID] != 0.0, _v1(arena, table, E_RADIUS), _v1(arena, table, E_WEIGHT), params, work)
    impedance = (
        _v1(arena, table, E_K), _v1(arena, table, E_D), sc[SC_BAND], _v1(arena, table, E_EO_PREV),
        _v1(arena, table, E_E_V), _v1(arena, table, E_WRENCH),
    )  # fmt: skip
    null = (
        sc[SC_USE_NULL] != 0.0, sc[SC_DN], sc[SC_UNIT] != 0.0, _v1(arena, table, E_Z), _v1(arena, table, E_DQ_NULL),
        _v2(arena, table, E_MINORS),
    )  # fmt: skip
    limits = (
        sc[SC_MARGIN], _v1(arena, table, E_LOWER), _v1(arena, table, E_UPPER), sc[SC_JL_K], sc[SC_JL_D],
        _v1(arena, table, E_TAU_JL), sc[SC_DISCOUNT] != 0.0, _v1(arena, table, E_ONSET), sc[SC_USE_ONSET] != 0.0,
        sc[SC_RATE], _v1(arena, table, E_TAU_V), _v1(arena, table, E_HELD),
    )  # fmt: skip
    tau_max = _v1(arena, table, E_TAU_MAX)
    safety = (tau_max, last if has_last else tau_max, has_last, sc[SC_MAX_STEP])
    dmp = (step, st, cfg, mw, goal, dgoal, _v1(arena, table, E_ZERO3), dt, goal_flags)
    out = _v1(arena, table, E_OUT)
    return fused_tick(q, dq, M, g, chain, kin, avoid, obstacles, impedance, null, limits, safety, dmp, out)


@njit(cache=True)
def copy_into(src, dst):
    """``dst[:] = src`` for 1-D float64 arrays (the rate limit's memory, without a NumPy call)."""
    for k in range(src.shape[0]):
        dst[k] = src[k]
    return np.float64(0.0)
