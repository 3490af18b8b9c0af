"""The safety layer between controller and robot: a non-safety-rated watchdog (docs/algorithm.md §7).

Policies:
- Every input and output is checked. A non-finite robot state, or one far outside the joint limits (position
  beyond a margin, velocity above a multiple of the limit), latches a fault at once; a lost packet or a
  repeated/backward time stamp counts as a missed cycle, and ``max_missed_cycles`` in a row latch a fault
  (libfranka stops after ~20 missed cycles). :meth:`SafetyLayer.check_state` returns its verdict as a value.
- An obstacle observation that is not an :class:`Obstacles`, has a time stamp that is not a finite real number,
  row counts that do not match, or a finite value beyond ``obstacle_bound`` is rejected as a whole
  (:meth:`SafetyLayer.check_obstacles`); the controller keeps the previous observation, which then ages.
- While faulted the robot holds: gravity compensation plus joint damping, at the current configuration while the
  measured state is sound and at the last good configuration otherwise (:meth:`SafetyLayer.hold`). Only
  :meth:`SafetyLayer.reset` clears the latch (no automatic resume, as lbr-stack does after FRI faults).
- Torque is clipped per joint to the effort limits (times ``torque_limit_fraction``), then rate limited to
  ``torque_rate_limit * dt`` per cycle against the last command sent, on every path (hold included); only the
  first command after :meth:`SafetyLayer.reset` is not rate limited. Clipping per joint (not scaling the vector)
  keeps every joint that is inside its limit exact; the returned flags record when either limit acted.
- Obstacles are grown for what the controller does not know. With ``obstacle_inflation = "uncertainty"`` (the
  default) the controller's estimator predicts them to the tick's time and each radius and box half extent grows by
  ``min(k sigma, inflation_bound)`` (:meth:`SafetyLayer.filter_estimated`, docs/algorithm.md §9.4); with ``"age"``
  (or without an estimator) stale obstacles are held with radii grown by ``obstacle_speed_bound * age``
  (:meth:`SafetyLayer.filter_obstacles`). Either way, past ``stale_timeout`` without a new frame the DMP is paused.

Each check returns its flags as a value (a tick's flags are the OR of what its stages returned); the layer's own
state is the fault latch, the missed-cycle count, the last accepted time stamp and the last command. The obstacle
checks and the inflation are its base class :class:`~pliant.control.obstacle_gate.ObstacleGate`.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any, NamedTuple

import numpy as np

from pliant._types import FloatArray
from pliant.body.flags import SafetyFlag
from pliant.control._kernels import shape_torque, state_check
from pliant.control.obstacle_gate import ObstacleGate, ObstacleView
from pliant.control.params import SafetyParams
from pliant.control.state import RobotState
from pliant.geometry.obstacles import Obstacles

__all__ = ["ObstacleView", "SafetyLayer", "ShapedTorque", "StateVerdict"]

#: The flag values as plain ints: IntFlag arithmetic costs ~1 us per operation, several times per tick.
_F = SimpleNamespace(**{name: int(member) for name, member in SafetyFlag.__members__.items()})
#: Builds a record from a tuple, as ``NamedTuple._make`` does, without the generated ``__new__`` (~2x faster;
#: the hot paths make one record per tick).
_new = tuple.__new__
_F64 = np.dtype(np.float64)
_set = object.__setattr__


class StateVerdict(NamedTuple):
    """What :meth:`SafetyLayer.check_state` decided about one measured state.

    Attributes:
        state: The state the controller may use this cycle (float64 arrays), or ``None``: hold.
        measured: The converted measurement when it is sound (finite and plausible), even while faulted or with a
            stale time stamp: the hold compensates gravity at this configuration and damps this velocity.
            ``None`` when lost, unreadable, non-finite or implausible.
        t: Time stamp to report [s]: the measurement's when finite, else the last accepted one (NaN if none).
        flags: :class:`SafetyFlag` bits of the check (``FAULT`` while latched).
    """

    state: RobotState | None
    measured: RobotState | None
    t: float
    flags: int


class ShapedTorque(NamedTuple):
    """A command after saturation and rate limit (:meth:`SafetyLayer.limit`).

    Attributes:
        tau: The command [Nm], shape (n,): a read-only view of the layer's last command.
        flags: ``TORQUE_CLIPPED``, ``RATE_LIMITED``, and ``TORQUE_NONFINITE | FAULT`` when the input was not finite.
    """

    tau: FloatArray
    flags: int


def _kernel_layout(a: FloatArray) -> bool:
    # ``carray``: C-contiguous, aligned and writeable in one flags read (~0.1 us; two reads cost twice that)
    return bool(a.flags.carray)


class SafetyLayer(ObstacleGate):
    """Checks inputs, shapes the torque, and latches faults (docs/algorithm.md §7).

    Args:
        params: Limits and policies.
        effort_limit: Joint torque limits [Nm], shape (n,).
        dt: Control period [s] (for the rate limit).
        position_limits: (lower, upper) joint limits [rad]; with ``velocity_limit``, a measured state outside
            them by more than the configured margins is implausible and latches a fault.
        velocity_limit: Joint velocity limits [rad/s].
    """

    def __init__(
        self,
        params: SafetyParams,
        effort_limit: FloatArray,
        dt: float,
        position_limits: tuple[FloatArray, FloatArray] | None = None,
        velocity_limit: FloatArray | None = None,
    ) -> None:
        self.params = params
        self._tau_max = np.asarray(effort_limit, dtype=float) * params.torque_limit_fraction
        n = self._tau_max.shape[0]
        inf = np.full(n, np.inf)
        lo, hi = position_limits if position_limits is not None else (-inf, inf)
        self._q_lo, self._q_hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        vmax = np.asarray(velocity_limit, dtype=float) if velocity_limit is not None else inf
        self._dq_max = vmax * params.state_velocity_factor
        self.dt = float(dt)
        self._max_step = np.array([params.torque_rate_limit * self.dt])
        self._bound = float(params.obstacle_bound)
        self._outage_after = float(params.outage_after)
        # the "uncertainty" rule's output: an Obstacles sharing the estimate's arrays, with radii in _grown (views)
        self._grown_version = -1
        self._grown = np.zeros(0)
        self._grown_obstacles = Obstacles()
        self._k, self._grow_max = float(params.inflation_sigmas), float(params.inflation_bound)
        self.reset()

    @property
    def tau_max(self) -> FloatArray:
        """The saturation limit per joint [Nm] (``torque_limit_fraction`` x the effort limit). Set it (or edit it in
        place) to change the limit: the fused control tick reads the same array."""
        return self._tau_max

    @tau_max.setter
    def tau_max(self, value: FloatArray) -> None:
        self._tau_max[...] = np.broadcast_to(np.asarray(value, dtype=float), self._tau_max.shape)

    @property
    def max_step(self) -> float:
        """The rate limit the layer enforces: |tau_k - tau_last,k| <= max_step [Nm] per cycle, every joint."""
        return float(self._max_step[0])

    @max_step.setter
    def max_step(self, value: float) -> None:
        self._max_step[0] = float(value)

    def reset(self) -> None:
        """Clear the fault latch and every counter (an explicit operator action)."""
        self.fault = False
        self.fault_reason = ""
        self.missed = 0
        self.last_t = -math.inf
        self.last_tau: FloatArray | None = None

    def latch(self, reason: str) -> int:
        """Enter the fault state (idempotent; keeps the first reason). Returns the ``FAULT`` flag bit."""
        if not self.fault:
            self.fault = True
            self.fault_reason = reason
        return _F.FAULT

    # -- inputs --------------------------------------------------------------------------------
    def check_state(self, state: RobotState | None) -> StateVerdict:
        """Classify this cycle's measured state (docs/algorithm.md §7.1).

        A state whose arrays are not float64 ndarrays (lists, ints) is converted once; anything that cannot
        be read as two finite (n,) vectors with a finite time stamp is treated as non-finite and latches.

        Returns:
            The verdict: the state to control with (``None``: hold), the sound measurement for the hold, the
            time to report and the flags of the check.
        """
        if type(state) is RobotState and not self.fault:  # the common case in one test (~0.6 us less per tick)
            q, dq, t = state.q, state.dq, state.t
            if (
                type(t) is float
                and t > self.last_t
                and math.isfinite(t)
                and type(q) is np.ndarray
                and type(dq) is np.ndarray
                and q.dtype == _F64 == dq.dtype
                and q.shape == self._q_lo.shape == dq.shape
                and q.flags.carray
                and dq.flags.carray
                and state_check(q, dq, self._q_lo, self._q_hi, self.params.state_position_margin, self._dq_max) == 0
            ):
                self.missed = 0
                self.last_t = t
                return _new(StateVerdict, (state, state, t, _F.NONE))
        flags = _F.FAULT if self.fault else _F.NONE
        if state is None:
            return StateVerdict(None, None, self._report_t(None), flags | self._miss(_F.PACKET_LOST, "packet lost"))
        checked = self._as_float_state(state)
        if checked is None or not (
            checked.q.shape == checked.dq.shape == self._q_lo.shape and math.isfinite(checked.t)
        ):
            code = 1
        else:
            code = state_check(
                checked.q, checked.dq, self._q_lo, self._q_hi, self.params.state_position_margin, self._dq_max
            )
        if code == 0 and checked is not None and checked.t > self.last_t:  # the common case first
            self.missed = 0
            self.last_t = checked.t
            return _new(StateVerdict, (None if self.fault else checked, checked, checked.t, flags))
        t = self._report_t(checked)
        if code == 1 or checked is None:  # (checked is None implies code 1; repeated for the type checker)
            flags |= _F.STATE_NONFINITE | self.latch(f"non-finite or malformed robot state at t={t}")
            return StateVerdict(None, None, t, flags)
        if code == 2:
            reason = f"implausible robot state at t={t}: q={checked.q}, dq={checked.dq}"
            return StateVerdict(None, None, t, flags | _F.STATE_IMPLAUSIBLE | self.latch(reason))
        # Sound, but not newer than the last accepted state: a missed cycle.
        reason = f"repeated or backward time stamp {checked.t} <= {self.last_t}"
        return StateVerdict(None, checked, t, flags | self._miss(_F.TIMESTAMP_STALE, reason))

    def _report_t(self, checked: RobotState | None) -> float:
        if checked is not None and math.isfinite(checked.t):
            return checked.t
        return self.last_t if math.isfinite(self.last_t) else math.nan

    @staticmethod
    def _as_float_state(state: object) -> RobotState | None:
        """``state`` with float64 ndarray q, dq and a float time, or ``None`` when it cannot be read so."""
        if type(state) is RobotState:
            q, dq, t = state.q, state.dq, state.t
            if type(q) is np.ndarray and type(dq) is np.ndarray and q.dtype == dq.dtype == np.float64:
                # contiguous and writable: the layout the compiled kernels were built for (any other layout is a
                # new numba signature, compiled mid-run: 45 ms warm, seconds with a cold cache)
                if isinstance(t, float) and _kernel_layout(q) and _kernel_layout(dq):
                    return state
        st: Any = state
        try:  # anything with q, dq, t that reads as real numbers (a driver's own state type, lists, ints)
            q_arr = np.array(st.q, dtype=np.float64, order="C")  # a copy: writable and contiguous
            dq_arr = np.array(st.dq, dtype=np.float64, order="C")
            t_val = float(st.t)
        except (TypeError, ValueError, OverflowError, AttributeError):
            return None
        return RobotState(t_val, q_arr, dq_arr, getattr(st, "tau_ext", None))

    def _miss(self, flag: int, reason: str) -> int:
        self.missed += 1
        if self.missed >= self.params.max_missed_cycles:
            return flag | self.latch(f"{self.missed} missed cycles in a row (last: {reason})")
        return flag

    # -- outputs -------------------------------------------------------------------------------
    def hold_torque(self, g_hold: FloatArray, dq: FloatArray | None) -> FloatArray:
        """Gravity compensation plus joint damping (the fault reaction) [Nm], before shaping.

        ``dq`` damps only when it is this cycle's plausible (n,) velocity (finite, within the implausibility
        bound). Without one the hold is gravity compensation alone: an old velocity would not damp, it would
        push with a constant bias.
        """
        tau = np.array(g_hold, dtype=float)
        if isinstance(dq, np.ndarray) and dq.dtype.kind in "fiu" and dq.shape == tau.shape:
            if np.all(np.abs(dq) <= self._dq_max):
                tau -= self.params.hold_damping * dq
        return tau

    def hold(self, g_hold: FloatArray, dq: FloatArray | None) -> ShapedTorque:
        """The command of a cycle without a usable state (docs/algorithm.md §7.4), shaped by :meth:`limit`.

        While faulted (or before any command) the hold torque ``g_hold - hold_damping * dq``; otherwise (a
        single missed cycle) the last command again.

        Args:
            g_hold: Gravity torque [Nm] of the current configuration when the measurement is sound, else of the
                last good one.
            dq: This cycle's sound joint velocity [rad/s], or ``None``.
        """
        if self.fault or self.last_tau is None:
            return self.limit(self.hold_torque(g_hold, dq))
        return self.limit(self.last_tau)

    def limit(self, tau: FloatArray) -> ShapedTorque:
        """Finite check, per-joint saturation and rate limit of the commanded torque [Nm] (docs/algorithm.md §7.2).

        A non-finite input latches a fault and sends the last command (or zero) instead, shaped the same way.
        """
        out = np.empty_like(self.tau_max)
        last = self.last_tau if self.last_tau is not None else self.tau_max
        bits = shape_torque(tau, self.tau_max, last, self.last_tau is not None, self.max_step, out)
        flags = _F.NONE
        if bits & 4:
            flags = _F.TORQUE_NONFINITE | self.latch("non-finite torque from the controller")
            hold = self.last_tau.copy() if self.last_tau is not None else np.zeros_like(self.tau_max)
            bits = shape_torque(hold, self.tau_max, last, self.last_tau is not None, self.max_step, out)
        if bits & 1:
            flags |= _F.TORQUE_CLIPPED
        if bits & 2:
            flags |= _F.RATE_LIMITED
        self.last_tau = out  # writable: numba kernels take it, and read-only arrays are a separate (slow) signature
        view = out.view()
        view.flags.writeable = False  # the rate limit's reference: a caller editing tau_cmd must not move it
        return _new(ShapedTorque, (view, flags))
