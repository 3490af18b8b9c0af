"""The safety layer between controller and robot (non-safety-rated watchdog; spec safety.md A3, A7).

Policies:
- Every input and output is checked for finite values. A non-finite robot state, or one far outside the joint
  limits (position beyond a margin, velocity above a multiple of the limit), latches a fault at once;
  a lost packet or a repeated/backward time stamp counts as a missed cycle, and ``max_missed_cycles`` in a
  row latch a fault (libfranka stops after ~20 missed cycles).
- While faulted the robot holds: gravity compensation at the last good configuration plus joint damping.
  Only :meth:`SafetyLayer.reset` clears the latch (no automatic resume, as lbr-stack does after FRI faults).
- Torque is clipped per joint to the effort limits (times ``torque_limit_fraction``), then rate limited to
  ``torque_rate_limit * dt`` per cycle. Clipping per joint (not scaling the vector) keeps every joint that
  is inside its limit exact; the flags record when either limit acted.
- Stale obstacles (observation older than now) are held with radii grown by ``obstacle_speed_bound * age``;
  past ``stale_timeout`` the DMP is paused.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np

from pliant._types import FloatArray
from pliant.body.flags import SafetyFlag
from pliant.control._kernels import shape_torque, state_check
from pliant.control.params import SafetyParams
from pliant.control.state import RobotState
from pliant.geometry.obstacles import Obstacles

#: The flag values as plain ints: IntFlag arithmetic costs ~1 us per operation, several times per tick.
_F = SimpleNamespace(**{name: int(member) for name, member in SafetyFlag.__members__.items()})


class SafetyLayer:
    """Checks inputs, shapes the torque, and latches faults.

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
        self.tau_max = np.asarray(effort_limit, dtype=float) * params.torque_limit_fraction
        n = self.tau_max.shape[0]
        inf = np.full(n, np.inf)
        lo, hi = position_limits if position_limits is not None else (-inf, inf)
        self._q_lo, self._q_hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        vmax = np.asarray(velocity_limit, dtype=float) if velocity_limit is not None else inf
        self._dq_max = vmax * params.state_velocity_factor
        self.dt = float(dt)
        self.max_step = params.torque_rate_limit * self.dt
        self.reset()

    def reset(self) -> None:
        """Clear the fault latch and every counter (an explicit operator action)."""
        self.fault = False
        self.fault_reason = ""
        self.missed = 0
        self.last_t = -math.inf
        self.last_tau: FloatArray | None = None
        self.last_good_state: RobotState | None = None
        self.flags: int = _F.NONE
        self.state_valid = False
        self.checked: RobotState | None = None

    def latch(self, reason: str) -> None:
        """Enter the fault state (idempotent; keeps the first reason)."""
        if not self.fault:
            self.fault = True
            self.fault_reason = reason
        self.flags |= _F.FAULT

    # -- inputs --------------------------------------------------------------------------------
    def check_state(self, state: RobotState | None) -> RobotState | None:
        """The state the controller may use this cycle, or ``None``. Starts the cycle's flags.

        A state whose arrays are not float64 ndarrays (lists, ints) is converted once; anything that cannot
        be read as two finite (n,) vectors with a finite time stamp is treated as non-finite and latches.
        ``state_valid`` records whether the state itself was sound (finite and plausible), even when the
        latch makes the controller hold: the hold then compensates gravity at the current configuration.
        ``checked`` is the converted state of this cycle (``None`` if lost or unreadable) for the hold.
        """
        self.flags = _F.FAULT if self.fault else _F.NONE
        self.state_valid = False
        self.checked = None
        if state is None:
            self._miss(_F.PACKET_LOST, "packet lost")
            return None
        state = self._as_float_state(state)
        self.checked = state
        if state is None or not (state.q.shape == state.dq.shape == self._q_lo.shape and math.isfinite(state.t)):
            code = 1
        else:
            code = state_check(
                state.q, state.dq, self._q_lo, self._q_hi, self.params.state_position_margin, self._dq_max
            )
        if code == 1 or state is None:  # (state is None implies code 1; repeated for the type checker)
            self.flags |= _F.STATE_NONFINITE
            self.latch(f"non-finite or malformed robot state at t={state.t if state is not None else None}")
            return None
        if code == 2:
            self.flags |= _F.STATE_IMPLAUSIBLE
            self.latch(f"implausible robot state at t={state.t}: q={state.q}, dq={state.dq}")
            return None
        self.state_valid = True
        if state.t <= self.last_t:
            self._miss(_F.TIMESTAMP_STALE, f"repeated or backward time stamp {state.t} <= {self.last_t}")
            return None
        self.missed = 0
        self.last_t = state.t
        self.last_good_state = state
        return None if self.fault else state

    @staticmethod
    def _as_float_state(state: object) -> RobotState | None:
        """``state`` with float64 ndarray q, dq and a float time, or ``None`` when it cannot be read so."""
        if type(state) is RobotState:
            q, dq, t = state.q, state.dq, state.t
            if type(q) is np.ndarray and type(dq) is np.ndarray and q.dtype == dq.dtype == np.float64:
                if isinstance(t, float):
                    return state
        st: Any = state
        try:  # anything with q, dq, t that reads as real numbers (a driver's own state type, lists, ints)
            q_arr = np.ascontiguousarray(st.q, dtype=np.float64)
            dq_arr = np.ascontiguousarray(st.dq, dtype=np.float64)
            t_val = float(st.t)
        except (TypeError, ValueError, OverflowError, AttributeError):
            return None
        return RobotState(t_val, q_arr, dq_arr, getattr(st, "tau_ext", None))

    def _miss(self, flag: int, reason: str) -> None:
        self.flags |= flag
        self.missed += 1
        if self.missed >= self.params.max_missed_cycles:
            self.latch(f"{self.missed} missed cycles in a row (last: {reason})")

    def filter_obstacles(self, obstacles: Obstacles, t: float, received: float | None = None) -> tuple[Obstacles, bool]:
        """Inflate stale obstacles; return (obstacles to use, pause the DMP).

        The age is ``t`` minus the observation's own time stamp, or minus ``received`` (when the controller
        got it) for an observation without one; with neither it counts as fresh.
        """
        stamp = obstacles.timestamp if obstacles.timestamp is not None else received
        if stamp is None:
            return obstacles, False
        age = t - stamp
        if not math.isfinite(age):
            self.flags |= _F.OBSTACLES_STALE | _F.DMP_PAUSED
            return obstacles, True
        if age <= 1e-9:
            return obstacles, False
        self.flags |= _F.OBSTACLES_STALE
        grow = self.params.obstacle_speed_bound * age
        o = obstacles
        assert o.sphere_velocities is not None and o.plane_influence is not None
        inflated = Obstacles.trusted(
            o.sphere_centers,
            o.sphere_radii + grow,
            o.sphere_velocities,
            o.plane_points,
            o.plane_normals,
            o.plane_influence,
            o.capsule_A,
            o.capsule_B,
            o.capsule_radii + grow,
            o.timestamp,
        )
        pause = age > self.params.stale_timeout
        if pause:
            self.flags |= _F.DMP_PAUSED
        return inflated, pause

    # -- outputs -------------------------------------------------------------------------------
    def hold_torque(self, g_hold: FloatArray, dq: FloatArray | None) -> FloatArray:
        """Gravity compensation plus joint damping (the fault reaction) [Nm].

        ``dq`` damps only when it is this cycle's plausible (n,) velocity (finite, within the implausibility
        bound). Without one the hold is gravity compensation alone: an old velocity would not damp, it would
        push with a constant bias.
        """
        tau = np.array(g_hold, dtype=float)
        if isinstance(dq, np.ndarray) and dq.dtype.kind in "fiu" and dq.shape == tau.shape:
            if np.all(np.abs(dq) <= self._dq_max):
                tau -= self.params.hold_damping * dq
        return tau

    def limit(self, tau: FloatArray) -> FloatArray:
        """Finite check, per-joint saturation and rate limit of the commanded torque [Nm]."""
        out = np.empty_like(self.tau_max)
        last = self.last_tau if self.last_tau is not None else self.tau_max
        bits = shape_torque(tau, self.tau_max, last, self.last_tau is not None, self.max_step, out)
        if bits & 4:
            self.flags |= _F.TORQUE_NONFINITE
            self.latch("non-finite torque from the controller")
            hold = self.last_tau.copy() if self.last_tau is not None else np.zeros_like(self.tau_max)
            bits = shape_torque(hold, self.tau_max, last, self.last_tau is not None, self.max_step, out)
        if bits & 1:
            self.flags |= _F.TORQUE_CLIPPED
        if bits & 2:
            self.flags |= _F.RATE_LIMITED
        self.last_tau = out  # writable: numba kernels take it, and read-only arrays are a separate (slow) signature
        view = out.view()
        view.flags.writeable = False  # the rate limit's reference: a caller editing tau_cmd must not move it
        return view
