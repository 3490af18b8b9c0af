"""The fused tick's arena: the constants, state and buffers of :func:`~pliant.control._fused.fused_tick_packed` as
views of one float64 array, described by one int64 table (docs/algorithm.md §1.6).

Private module. :func:`build_arena` copies the constants in, and *moves* the stages' state into the arena: the
impedance's hysteresis memory and gains, the nullspace basis and damping, the safety layer's torque and rate limits,
the soft limits' torques and the avoidance field's buffers become views of it, so the staged path (which keeps using
those attributes) and the fused call share one state, and a limit changed at run time holds on both.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pliant._types import FloatArray
from pliant.avoidance.signal import AvoidanceField
from pliant.control import _fused as F
from pliant.control._discount import work_size

if TYPE_CHECKING:
    from pliant.control.controller import Controller


def _scalars(ctrl: Controller, field: AvoidanceField, use_avoidance: bool) -> FloatArray:
    """The ``SC_*`` scalars: the stages' flags and gains, then the avoidance kernel's parameters."""
    prm, nul, imp = ctrl.params, ctrl.nullspace, ctrl.impedance
    kp = field._params_args  # KernelParams as a plain tuple (its 11 scalars, 2 arrays, 3 scalars)
    sc = np.full(F.N_SCALAR_PARAMS, np.nan)  # NaN until set: a slot the list below misses fails the build
    sc[F.SC_TURNED] = ctrl.robot._flange_rotation is not None
    sc[F.SC_USE_AVOID] = use_avoidance
    sc[F.SC_BAND], sc[F.SC_USE_NULL], sc[F.SC_DN] = imp._band, prm.use_nullspace, nul.damping
    sc[F.SC_UNIT], sc[F.SC_MARGIN] = nul.unit_basis, ctrl._jl_margin
    sc[F.SC_JL_K], sc[F.SC_JL_D] = prm.joint_limit_stiffness, prm.joint_limit_damping
    sc[F.SC_DISCOUNT], sc[F.SC_USE_ONSET] = prm.discount_own_torques, ctrl._dq_onset is not None
    sc[F.SC_RATE], sc[F.SC_MAX_STEP] = prm.velocity_limit_rate, ctrl.safety.max_step
    sc[F.SC_RHO : F.SC_SOFT + 1] = kp[:10]  # rho, d_min, kappa, lambda_c, influence, box_influence, beta, law, ...
    sc[F.SC_MAX_TASK_SPEED] = kp[10]
    sc[F.SC_VEL_AWARE], sc[F.SC_VEL_GAIN], sc[F.SC_VEL_LAMBDA] = kp[13], kp[14], kp[15]
    unset = np.flatnonzero(np.isnan(sc))
    if unset.size:  # the SC_* indices of _fused.py and this list are kept in step by hand
        raise RuntimeError(f"fused tick: scalar slots {unset.tolist()} of {F.N_SCALAR_PARAMS} (SC_*) were not set")
    return sc


def build_arena(
    ctrl: Controller, field: AvoidanceField, use_avoidance: bool, out_size: int
) -> tuple[FloatArray, np.ndarray, dict[int, np.ndarray]]:
    """(arena, table, views by entry) for ``ctrl``; rebinds the stages' state arrays to views of the arena.

    ``field`` must be set up for the robot's capsules (``kernel_tuples`` called once).
    """
    robot = ctrl.robot
    n, c = robot.dof, robot.capsule_radius.shape[0]
    rot = robot._flange_rotation
    lo, hi = robot.position_limits
    onset = ctrl._dq_onset
    w = field._work
    kp = field._params_args
    floats: dict[int, np.ndarray] = {
        F.E_PLACE_R: robot._place_R, F.E_PLACE_P: robot._place_p, F.E_FLANGE: robot._flange,
        F.E_CAP_A: robot._cap_a, F.E_CAP_B: robot._cap_b, F.E_FLANGE_ROT: np.eye(3) if rot is None else rot,
        F.E_RADIUS: robot.capsule_radius, F.E_WEIGHT: robot.capsule_weight, F.E_VBOUND: kp[11],
        F.E_K: ctrl.impedance._K, F.E_D: ctrl.impedance._D, F.E_LOWER: lo, F.E_UPPER: hi,
        F.E_ONSET: np.zeros(n) if onset is None else onset, F.E_TAU_MAX: ctrl.safety.tau_max, F.E_ZERO3: np.zeros(3),
        F.E_ORIGINS: np.zeros((n + 1, 3)), F.E_R_RAW: np.zeros((3, 3)), F.E_J: np.zeros((6, n)),
        F.E_A: np.zeros((c, 3)), F.E_B: np.zeros((c, 3)), F.E_J_A: np.zeros((c, 3, n)), F.E_J_B: np.zeros((c, 3, n)),
        F.E_R_LINKS: np.zeros((n, 3, 3)), F.E_R: np.zeros((3, 3)), F.E_EO_PREV: ctrl.impedance._eo_prev,
        F.E_E_V: ctrl.impedance._e_v, F.E_WRENCH: ctrl.impedance._wrench, F.E_Z: ctrl.nullspace._Z,
        F.E_DQ_NULL: np.zeros(n), F.E_TAU_JL: ctrl._tau_jl, F.E_TAU_V: ctrl._tau_v, F.E_ACC: w.acc,
        F.E_COLUMN_WEIGHT: w.column_weight, F.E_DM_DQ: w.dm_dq, F.E_DQ_OBS: w.dq_obs, F.E_V_OBS: w.v_obs,
        F.E_CAPSULE_MIN: w.capsule_min, F.E_BOUNDS: w.bounds, F.E_OUT: np.zeros(out_size),
        F.E_SCALARS: _scalars(ctrl, field, use_avoidance), F.E_HELD: np.zeros(work_size(n) + 3),
        F.E_MINORS: np.zeros((6, 6)),
    }  # fmt: skip
    ints = {F.E_CAP_LINK: robot._cap_link, F.E_PAIRS: kp[12]}
    head = 4 * F.N_ENTRIES
    table = np.zeros(head + sum(a.size for a in ints.values()), dtype=np.int64)
    arena = np.zeros(sum(a.size for a in floats.values()))
    views: dict[int, np.ndarray] = {}
    at_f, at_i = 0, head
    for k in range(F.N_ENTRIES):
        src = ints[k] if k in ints else floats[k]
        dims = [*src.shape, 1, 1, 1][:3]
        start = at_i if k in ints else at_f
        table[4 * k : 4 * k + 4] = (start, *dims)
        target = table if k in ints else arena
        view = target[start : start + src.size].reshape(src.shape)
        view[...] = src
        views[k] = view
        if k in ints:
            at_i += src.size
        else:
            at_f += src.size
    # the stages' state lives in the arena from now on (the staged path works on the same numbers)
    imp, nul, safety = ctrl.impedance, ctrl.nullspace, ctrl.safety
    imp._eo_prev, imp._e_v, imp._wrench = views[F.E_EO_PREV], views[F.E_E_V], views[F.E_WRENCH]
    imp._K, imp._D = views[F.E_K], views[F.E_D]
    nul._Z = views[F.E_Z]
    # the settable limits and gains too: a change through the stages' attributes reaches the fused call
    sc = views[F.E_SCALARS]
    nul._scalars = sc[F.SC_DN : F.SC_UNIT + 1]  # damping, unit basis (adjacent slots)
    safety._tau_max, safety._max_step = views[F.E_TAU_MAX], sc[F.SC_MAX_STEP : F.SC_MAX_STEP + 1]
    ctrl._tau_jl, ctrl._tau_v = views[F.E_TAU_JL], views[F.E_TAU_V]
    field._work = w._replace(
        acc=views[F.E_ACC], column_weight=views[F.E_COLUMN_WEIGHT], dm_dq=views[F.E_DM_DQ], dq_obs=views[F.E_DQ_OBS],
        v_obs=views[F.E_V_OBS], capsule_min=views[F.E_CAPSULE_MIN], bounds=views[F.E_BOUNDS],
    )  # fmt: skip
    field._work_args = tuple(field._work)
    return arena, table, views
