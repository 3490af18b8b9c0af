"""The coupled virtual DMP that the controller drives (paper Fig. 1, eqs. 1–4, 15–17).

One phase ``x`` and one time scaling ``τ`` are shared by the position DMP (eq. 1 with the ``e_p``
coupling, or eq. 15 when a moving goal is given per step) and the orientation DMP (eq. 2, form of
ref. [23]). Defaults follow docs/algorithm.md §3.3: ``c_e = β_z`` and ``k_v = τ0``; the paper-literal values are
available through :meth:`DMPParams.paper_literal`.

Per-tick contract (docs/algorithm.md §1.5): the controller computes its torque from :attr:`VirtualDMP.reference`,
then calls :meth:`VirtualDMP.step` with the current ``e_p``, ``ė_p`` and ``v_obs``; the returned
reference is the one for the next tick.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.dmp import _kernels as K
from pliant.dmp.basis import densify_target, kernel_centres, kernel_widths, lwr_weights, ridge_weights
from pliant.dmp.demonstration import Demonstration, differentiate
from pliant.dmp.orientation import error_rates_from_omega, orientation_errors, orientation_target
from pliant.dmp.params import DMPParams
from pliant.dmp.phase import time_scale
from pliant.dmp.position import position_target
from pliant.dmp.reference import Reference
from pliant.dmp.scaling import (
    DEGENERATE_DEMO,
    DEGENERATE_NEW,
    SCALING_CODES,
    scaling_matrix_nb,
    spatial_scaling,
    warn_status,
)
from pliant.errors import ConfigError, DemonstrationError, NonFiniteError, ShapeError
from pliant.geometry.quaternion import quat_error, quat_normalize

_ZERO3 = np.zeros(3)
#: A demonstration whose start and goal are closer than this [m] is closed: no spatial scaling is defined (#9).
CLOSED_DEMO_SPAN = 1e-6
_ZERO6 = np.zeros(6)


class VirtualDMP:
    """Position + orientation DMP with a shared phase and sigmoid time scaling.

    Build it with :meth:`learn`; it starts reset to the demonstration's start and goal.
    """

    def __init__(
        self,
        weights_p: FloatArray,
        weights_q: FloatArray,
        params: DMPParams,
        tau0: float,
        y0_d: FloatArray,
        g_d: FloatArray,
        q0_d: FloatArray,
        qg_d: FloatArray,
    ) -> None:
        n = params.n_kernels
        wp = as_array(weights_p, (n, 3), "weights_p")
        wq = as_array(weights_q, (n, 3), "weights_q")
        if not (math.isfinite(tau0) and tau0 > 0):
            raise ConfigError(f"tau0: expected a finite time > 0 [s], got {tau0!r}")
        self._params = params
        self._tau0 = float(tau0)
        self._y0_d = as_array(y0_d, (3,), "y0_d").copy()
        self._g_d = as_array(g_d, (3,), "g_d").copy()
        span = float(np.linalg.norm(self._g_d - self._y0_d))
        if params.scaling != "none" and span < CLOSED_DEMO_SPAN:
            # Catalogue #9: S(g - y0) of eq. 1 divides by the demonstrated span; a closed demonstration has none.
            raise DemonstrationError(
                f"demonstration: expected a start and goal at least {CLOSED_DEMO_SPAN:g} m apart for the "
                f"'{params.scaling}' spatial scaling (eq. 1 scales by g - y0 over g_d - y0_d), got a closed "
                f"demonstration with |g_d - y0_d| = {span:.3g} m at y0_d = {self._y0_d.tolist()}; split it into "
                "movements with distinct end points, or use DMPParams(scaling='none')"
            )
        self._q0_d = quat_normalize(as_array(q0_d, (4,), "q0_d"), tol=1e-6)
        self._qg_d = quat_normalize(as_array(qg_d, (4,), "qg_d"), tol=1e-6)
        self._eq0_d = quat_error(self._qg_d, self._q0_d)
        c = kernel_centres(n, params.alpha_x)
        self._mw = np.ascontiguousarray(np.column_stack((wp, wq, c, kernel_widths(c, params.sigma_h))))
        self._st = np.zeros(K.N_STATE)
        self._cfg = np.zeros(K.N_CFG)
        cfg = self._cfg
        cfg[K.AZ], cfg[K.BZ], cfg[K.AX] = params.alpha_z, params.beta_z, params.alpha_x
        cfg[K.CE], cfg[K.KV], cfg[K.TAU0] = params.c_e_value, params.k_v_value(self._tau0), self._tau0
        cfg[K.ASIG], cfg[K.CSIG] = params.a_sig, params.c_sig
        cfg[K.NORM] = float(params.sigmoid_normalized)
        cfg[K.EXACTQ] = float(params.obstacle_q == "exact")
        cfg[K.KIND] = SCALING_CODES[params.scaling]
        cfg[K.NWB : K.NWB + 3] = params.n_wb
        cfg[K.Y0D : K.Y0D + 3] = self._y0_d
        cfg[K.GD : K.GD + 3] = self._g_d
        self._warned = False
        self._ref: Reference | None = None
        self.reset(self._y0_d, self._q0_d)

    # ------------------------------------------------------------------------------------- learning
    @classmethod
    def learn(cls, demo: Demonstration, params: DMPParams | None = None, tau0: float | None = None) -> VirtualDMP:
        """Learn position and orientation weights from a demonstration (docs/algorithm.md §3.7).

        The target forcing of eqs. 16 and 18 is regressed on the kernels of eq. 17 by global ridge least squares
        (default) or the paper's locally weighted regression (``params.regression``); a target with fewer than
        :data:`~pliant.dmp.basis.SAMPLES_PER_KERNEL` samples per kernel is first resampled by a cubic spline.

        Args:
            demo: The demonstration; ``τ_d`` is its duration.
            params: DMP parameters (Table I defaults).
            tau0: Nominal execution time scaling τ0 [s]; the demo duration by default.

        Raises:
            DemonstrationError: if the orientation error to the final orientation reaches π, or the demonstration
                is closed (start and goal within :data:`CLOSED_DEMO_SPAN`) and ``params.scaling`` is not ``none``.
        """
        p = DMPParams() if params is None else params
        if not isinstance(demo, Demonstration):
            raise DemonstrationError(f"demo: expected a Demonstration, got {type(demo).__name__}")
        t = demo.t - demo.t[0]
        tau_d = demo.duration
        y = demo.position
        dy, ddy = demo.position_derivatives()
        f_p = position_target(y, dy, ddy, tau_d, p.alpha_z, p.beta_z)
        qg = demo.quaternion[-1]
        e = orientation_errors(demo.quaternion, qg)
        jumps = np.linalg.norm(np.diff(e, axis=0), axis=1)
        if np.any(jumps > 1.0):
            i = int(np.argmax(jumps > 1.0))
            raise DemonstrationError(
                f"quaternion: the rotation to the final orientation must stay below π; it wraps at sample {i + 1}"
            )
        if demo.angular_velocity is not None:
            de, dde = error_rates_from_omega(e, demo.angular_velocity, demo.angular_acceleration)
            if dde is None:
                dde = differentiate(de, demo.t, 1)
        else:
            de = differentiate(e, demo.t, 1)
            dde = differentiate(e, demo.t, 2)
        f_q = orientation_target(e, de, dde, tau_d, p.alpha_z, p.beta_z)
        c = kernel_centres(p.n_kernels, p.alpha_x)
        h = kernel_widths(c, p.sigma_h)
        t, f = densify_target(t, np.column_stack((f_p, f_q)), p.n_kernels)
        x = np.exp(-p.alpha_x * t / tau_d)
        w = ridge_weights(x, f, c, h, p.ridge_lambda) if p.regression == "ridge" else lwr_weights(x, f, c, h)
        return cls(w[:, :3], w[:, 3:], p, tau_d if tau0 is None else float(tau0), y[0], y[-1], demo.quaternion[0], qg)

    # ------------------------------------------------------------------------------------- execution
    def reset(
        self,
        p0: ArrayLike,
        Q0: ArrayLike,
        goal_p: ArrayLike | None = None,
        goal_Q: ArrayLike | None = None,
    ) -> Reference:
        """Restart at ``y(0) = p0``, ``e_Q(0) = 2 log(Q_g ⊗ Q̄0)``, ``x = 1``, ``z = z_Q = 0``.

        Args:
            p0: Start position (3,) [m], normally the robot's actual position.
            Q0: Start orientation (4,) wxyz.
            goal_p: Position goal (3,) [m]; the demonstrated one by default.
            goal_Q: Orientation goal (4,) wxyz; the demonstrated one by default.

        Returns:
            The initial reference (also :attr:`reference`).
        """
        y0 = as_array(p0, (3,), "p0")
        q0 = quat_normalize(as_array(Q0, (4,), "Q0"), tol=1e-2)
        g = self._g_d if goal_p is None else as_array(goal_p, (3,), "goal_p")
        qg = self._qg_d if goal_Q is None else quat_normalize(as_array(goal_Q, (4,), "goal_Q"), tol=1e-2)
        p = self._params
        s_p = spatial_scaling(self._y0_d, self._g_d, y0, g, p.scaling, p.n_wb, what="position")
        e_q0 = quat_error(qg, q0)
        s_q = np.empty((3, 3))
        status = scaling_matrix_nb(
            _ZERO3, self._eq0_d, _ZERO3, e_q0, SCALING_CODES[p.scaling], self._cfg[K.NWB : K.NWB + 3], s_q
        )
        # A constant-orientation demo reproduced as constant is the normal case: warn only if one side moves.
        deg = status & (DEGENERATE_DEMO | DEGENERATE_NEW)
        # A constant-orientation demo started a hair away from its goal orientation (e.g. the next movement of
        # a task, after the obstacle coupling turned the reference by a few mrad) is normal: S = I is right.
        small_turn = float(np.linalg.norm(e_q0)) < 1e-2 or float(np.linalg.norm(self._eq0_d)) < 1e-2
        if deg and deg != (DEGENERATE_DEMO | DEGENERATE_NEW) and not small_turn:
            warn_status(status, "orientation")
        cfg, st = self._cfg, self._st
        cfg[K.Y0 : K.Y0 + 3] = y0
        cfg[K.SP : K.SP + 9] = s_p.ravel()
        cfg[K.SQ : K.SQ + 9] = s_q.ravel()
        cfg[K.QG : K.QG + 4] = qg
        st[:] = 0.0
        st[K.X] = 1.0
        st[K.TAU] = time_scale(0.0, self._tau0, p.a_sig, p.c_sig, p.sigmoid_normalized)
        st[K.E : K.E + 3] = g - y0
        st[K.EQ : K.EQ + 3] = e_q0
        st[K.G : K.G + 3] = g
        K.dmp_evaluate(st, cfg, self._mw, _ZERO3, _ZERO6)
        self._warned = False
        self._ref = self._make_ref()
        return self._ref

    def step(
        self,
        dt: float,
        e_p: ArrayLike,
        de_p: ArrayLike,
        v_obs: ArrayLike,
        goal_p: ArrayLike | None = None,
        dgoal_p: ArrayLike | None = None,
        ddgoal_p: ArrayLike | None = None,
        e_tau: ArrayLike | None = None,
        de_tau: ArrayLike | None = None,
    ) -> Reference:
        """Advance one tick (semi-implicit Euler) and return the reference for the next tick.

        Args:
            dt: Control period [s].
            e_p: Position tracking error ``p − y`` (3,) [m] of the current tick: the coupling ``−c_e e_p`` of
                eq. 1, and τ (eq. 4) unless ``e_tau`` is given.
            de_p: Its rate ``ṗ − ẏ`` (3,) [m/s]; sets τ̇ (used for ÿ) unless ``de_tau`` is given.
            v_obs: Obstacle velocity ``J q̇_obs = [v_obs,P; v_obs,Q]`` (6,) [m/s, rad/s] (eq. 6).
            goal_p: Optional moving goal ``g`` for the new tick (3,) [m]: switches to eq. 15 semantics
                (``y = g − e_PG``) and recomputes S from it.
            dgoal_p: Optional ``ġ`` (3,) [m/s]; a backward difference of ``goal_p`` otherwise.
            ddgoal_p: Optional ``g̈`` (3,) [m/s²]; 0 otherwise.
            e_tau: Optional error (3,) [m] that sets τ (eq. 4) instead of ``e_p``: the part of the tracking error
                that the controller's own torques do not explain (docs/algorithm.md §3.9).
            de_tau: Optional rate of ``e_tau`` (3,) [m/s] for τ̇; ``de_p`` otherwise.

        Raises:
            ShapeError, NonFiniteError, ConfigError: on bad inputs (the state is left unchanged).
        """
        ep = np.ascontiguousarray(e_p, dtype=np.float64)
        dep = np.ascontiguousarray(de_p, dtype=np.float64)
        vo = np.ascontiguousarray(v_obs, dtype=np.float64)
        if ep.shape != (3,) or dep.shape != (3,) or vo.shape != (6,):
            raise ShapeError(
                f"e_p, de_p, v_obs: expected shapes (3,), (3,), (6,), got {ep.shape}, {dep.shape}, {vo.shape}"
            )
        et = ep if e_tau is None else self._vec3(e_tau, "e_tau")
        det = dep if de_tau is None else self._vec3(de_tau, "de_tau")
        flags = 0
        g = dg = ddg = _ZERO3
        if goal_p is not None:
            flags = K.HAS_GOAL
            g = self._vec3(goal_p, "goal_p")
            if dgoal_p is not None:
                flags |= K.HAS_DGOAL
                dg = self._vec3(dgoal_p, "dgoal_p")
            if ddgoal_p is not None:
                flags |= K.HAS_DDGOAL
                ddg = self._vec3(ddgoal_p, "ddgoal_p")
        code = K.dmp_step(self._st, self._cfg, self._mw, ep, dep, et, det, vo, g, dg, ddg, float(dt), flags)
        if code:
            self._handle(code, dt)
        self._ref = ref = self._make_ref()
        return ref

    def rollout(self, n_steps: int, dt: float) -> dict[str, FloatArray]:
        """Open-loop run (``e_p = v_obs = 0``) from the current state; arrays with n_steps + 1 rows."""
        names = ("y", "dy", "ddy", "Q_d", "w_d", "dw_d")
        out: dict[str, list[FloatArray | float]] = {n: [] for n in (*names, "time_scale", "x")}
        ref = self.reference
        for k in range(n_steps + 1):
            for n in names:
                out[n].append(getattr(ref, n))
            out["time_scale"].append(ref.time_scale)
            out["x"].append(ref.x)
            if k < n_steps:
                ref = self.step(dt, _ZERO3, _ZERO3, _ZERO6)
        res = {n: np.asarray(v, dtype=np.float64) for n, v in out.items()}
        res["t"] = np.arange(n_steps + 1, dtype=np.float64) * float(dt)
        return res

    # ------------------------------------------------------------------------------------- state
    @property
    def reference(self) -> Reference:
        """The current reference (the one the controller uses this tick)."""
        if self._ref is None:  # stepped by the fused control tick: built when asked for
            self._ref = self._make_ref()
        return self._ref

    def _after_external_step(self, code: int, dt: float) -> None:
        """The fused control tick stepped the state vector in place with :func:`~pliant.dmp._kernels.dmp_step`
        (its return ``code``): forget the old reference; warn or raise as :meth:`step` does.

        Raises:
            ShapeError, NonFiniteError, ConfigError: the kernel rejected its input (the state is unchanged).
        """
        self._ref = None
        if code:
            self._handle(code, dt)

    def set_acceleration_coupling(self, p: FloatArray) -> None:
        """An acceleration coupling ``p`` (3,) [m] added to the transformation system, ``τ ż = ... + p``, from the
        next :meth:`step` on (until set again; :meth:`reset` clears it): the slot of a classic DMP obstacle term
        (Hoffmann et al. 2009, :mod:`pliant.avoidance.steering`). The paper's own coupling is ``v_obs`` (eq. 1)."""
        self._st[K.ACC : K.ACC + 3] = p

    @property
    def done(self) -> bool:
        """True once the phase is below ``done_phase`` and y, Q_d are within tolerance of the goal."""
        st, p = self._st, self._params
        e, eq = st[K.E : K.E + 3], st[K.EQ : K.EQ + 3]
        return bool(st[K.X] < p.done_phase and math.sqrt(e @ e) < p.done_tol_p and math.sqrt(eq @ eq) < p.done_tol_o)

    @property
    def params(self) -> DMPParams:
        """The DMP parameters."""
        return self._params

    @property
    def tau0(self) -> float:
        """Nominal time scaling τ0 [s]."""
        return self._tau0

    @property
    def goal_p(self) -> FloatArray:
        """Current position goal (3,) [m]."""
        return self._st[K.G : K.G + 3].copy()

    @property
    def goal_Q(self) -> FloatArray:
        """Orientation goal (4,) wxyz."""
        return self._cfg[K.QG : K.QG + 4].copy()

    @property
    def scaling_p(self) -> FloatArray:
        """Position spatial scaling S_P (3, 3)."""
        return self._cfg[K.SP : K.SP + 9].reshape(3, 3).copy()

    @property
    def scaling_q(self) -> FloatArray:
        """Orientation spatial scaling S_Q (3, 3)."""
        return self._cfg[K.SQ : K.SQ + 9].reshape(3, 3).copy()

    @property
    def weights(self) -> tuple[FloatArray, FloatArray]:
        """Learned weights ``(W_P, W_Q)``, each (N, 3)."""
        return self._mw[:, :3].copy(), self._mw[:, 3:6].copy()

    @property
    def demo_endpoints(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Demonstrated ``(y0_d, g_d, Q0_d, Qg_d)``."""
        return self._y0_d.copy(), self._g_d.copy(), self._q0_d.copy(), self._qg_d.copy()

    # ------------------------------------------------------------------------------------- helpers
    def _make_ref(self) -> Reference:
        st = self._st
        b = st[K.REF : K.REF + 19].copy()
        b.flags.writeable = False
        return Reference(b[0:3], b[3:6], b[6:9], b[9:13], b[13:16], b[16:19], float(st[K.TAU]), float(st[K.X]))

    @staticmethod
    def _vec3(v: ArrayLike, name: str) -> FloatArray:
        a = np.ascontiguousarray(v, dtype=np.float64)
        if a.shape != (3,):
            raise ShapeError(f"{name}: expected shape (3,), got {a.shape}")
        return a

    def _handle(self, code: int, dt: float) -> None:
        if code == K.NOT_FINITE:
            raise NonFiniteError("step: expected finite e_p, de_p, e_tau, de_tau, v_obs and goals, got NaN or inf")
        if code == K.BAD_DT:
            raise ConfigError(f"dt: expected a finite time step > 0 [s], got {dt!r}")
        if code == K.BAD_SHAPE:
            raise ShapeError("step: an input has the wrong size")
        status = code >> K.SCALE_SHIFT
        if status and not self._warned:
            self._warned = True
            warn_status(status, "moving-goal position")
