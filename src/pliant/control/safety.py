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
state is the fault latch, the missed-cycle count, the last accepted time stamp and the last command.
"""

from __future__ import annotations

import math
from numbers import Real
from types import SimpleNamespace
from typing import Any, NamedTuple

import numpy as np

from pliant._types import FloatArray
from pliant.body.flags import SafetyFlag
from pliant.control._kernels import observation_check, shape_torque, state_check
from pliant.control.params import SafetyParams
from pliant.control.state import RobotState
from pliant.estimation._kernels import inflate_sizes
from pliant.estimation.estimator import EstimatedObstacles, ObstacleEstimator
from pliant.geometry.obstacles import Obstacles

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


class ObstacleView(NamedTuple):
    """The obstacles the avoidance uses this tick (:meth:`SafetyLayer.filter_obstacles`).

    Attributes:
        obstacles: The observation, with radii inflated when it is stale (``"age"``), or the estimate predicted to
            this tick with radii inflated by its uncertainty (``"uncertainty"``).
        pause: The newest frame is older than ``stale_timeout`` (or its age is not finite): pause the DMP.
        flags: ``OBSTACLES_STALE`` (the newest frame is older than this tick) and ``DMP_PAUSED`` bits.
    """

    obstacles: Obstacles
    pause: bool
    flags: int


class ShapedTorque(NamedTuple):
    """A command after saturation and rate limit (:meth:`SafetyLayer.limit`).

    Attributes:
        tau: The command [Nm], shape (n,): a read-only view of the layer's last command.
        flags: ``TORQUE_CLIPPED``, ``RATE_LIMITED``, and ``TORQUE_NONFINITE | FAULT`` when the input was not finite.
    """

    tau: FloatArray
    flags: int


def _finite_real(value: Real) -> bool:
    """``math.isfinite`` that also answers for ints beyond the float range (``10**400`` is not finite here)."""
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _kernel_layout(a: FloatArray) -> bool:
    # ``carray``: C-contiguous, aligned and writeable in one flags read (~0.1 us; two reads cost twice that)
    return bool(a.flags.carray)


class SafetyLayer:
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

    def check_obstacles(self, obstacles: object) -> str:
        """Why an obstacle observation must be rejected as a whole, or ``""`` when it may be used.

        Rejected: a value that is not an :class:`Obstacles`; a time stamp that is neither ``None`` nor a finite
        real number; arrays of the wrong rank or whose row counts do not match; a finite coordinate or sphere
        speed [m/s] beyond ``SafetyParams.obstacle_bound`` in magnitude, or a radius, influence or box half extent [m]
        above it (1e3 by default: no workcell measurement is that large, and a witness point on such a segment carries
        ~1e-16 of it in round-off). Rows with NaN/inf or a negative radius are not judged here: the avoidance
        kernel drops them row by row (docs/algorithm.md §6.8). Never raises.
        """
        if type(obstacles) is not Obstacles:
            return f"not an Obstacles: {type(obstacles).__name__}"
        ts = obstacles.timestamp
        if ts is None or (type(ts) is float and math.isfinite(ts)):  # the common cases first (the ABC check: ~0.3 us)
            pass
        elif isinstance(ts, bool) or not isinstance(ts, Real) or not _finite_real(ts):
            return f"time stamp not a finite real number: {ts!r}"
        o = obstacles
        try:
            rows = len(o.sphere_centers) + len(o.plane_points) + len(o.capsule_A) + len(o.box_centers)
        except TypeError:
            return "malformed arrays: not sized"
        if rows > self.params.max_obstacle_rows:
            return f"{rows} obstacle rows; expected at most max_obstacle_rows = {self.params.max_obstacle_rows}"
        try:
            code = observation_check(
                o.sphere_centers, o.sphere_radii, o.sphere_velocities, o.plane_points, o.plane_normals,
                o.plane_influence, o.capsule_A, o.capsule_B, o.capsule_radii, self._bound,
            )  # fmt: skip
            if code == 0 and (o.box_centers.shape[0] or o.box_rotations.shape[0] or o.box_half_extents.shape[0]):
                code = _box_check(o.box_centers, o.box_rotations, o.box_half_extents, self._bound)
            if code == 0 and (o.capsule_A.shape[0] or o.box_centers.shape[0]):
                code = _velocity_check(o, self._bound)
        except Exception as exc:  # arrays of the wrong type or rank (an unvalidated ``Obstacles.trusted``)
            return f"malformed arrays: {type(exc).__name__}"
        if code == 1:
            return "malformed arrays: row counts, widths or ranks do not match"
        if code == 2:
            return f"a value beyond the physical bound of {self._bound:g} m (or m/s)"
        return ""

    def filter_obstacles(self, obstacles: Obstacles, t: float, received: float | None = None) -> ObstacleView:
        """The ``"age"`` rule: inflate stale obstacles and decide whether to pause the DMP (docs/algorithm.md §7.3).

        The age is ``t`` minus the observation's own time stamp, or minus ``received`` (when the controller
        got it) for an observation without one; with neither it counts as fresh. A time stamp later than its
        arrival counts from the arrival, so that a reused observation always ages.
        """
        stamp = obstacles.timestamp
        if stamp is None:
            stamp = received
        elif received is not None and stamp > received:
            stamp = received
        if stamp is None:
            return ObstacleView(obstacles, False, _F.NONE)
        age = t - stamp
        if not math.isfinite(age):
            return ObstacleView(obstacles, True, _F.OBSTACLES_STALE | _F.DMP_PAUSED)
        if age <= 1e-9:
            return _new(ObstacleView, (obstacles, False, _F.NONE))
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
            o.box_centers,
            o.box_rotations,
            o.box_half_extents + grow,  # the grown box contains the box swept by ``grow`` in every direction
            o.capsule_velocities_A,
            o.capsule_velocities_B,
            o.box_velocities,
            o.sphere_ids,
            o.capsule_ids,
            o.box_ids,
        )
        pause = age > self.params.stale_timeout
        return ObstacleView(inflated, pause, _F.OBSTACLES_STALE | (_F.DMP_PAUSED if pause else _F.NONE))

    def filter_estimated(self, estimate: EstimatedObstacles, t: float) -> ObstacleView:
        """The estimate predicted to ``t`` with every radius and box half extent grown by its uncertainty, and the
        DMP pause of an outage (docs/algorithm.md §9.4).

        Each size grows by ``min(inflation_sigmas * sigma_row, inflation_bound)``, sigma the row's predicted position
        std. The age is ``t`` minus the newest frame's time stamp (``estimate.measured``): above 0 the flag
        ``OBSTACLES_STALE`` says that the obstacles are predicted from a frame older than this tick (latency,
        a dropped frame); above ``outage_after`` every size grows by ``obstacle_speed_bound * (age - outage_after)``
        on top (an outage: the speed bound covers what the sensor has not shown); above ``stale_timeout``, or not
        finite, the DMP pauses (``DMP_PAUSED``): no frame for that long is an outage, whatever the estimate says.
        No frame yet: nothing to pause for. Allocation-free while the track set stays the same; never raises.
        """
        if estimate.version != self._grown_version:
            self._grow_into(estimate)
        inflate_sizes(estimate.sizes, estimate.size_row, estimate.row_sigma, self._k, self._grow_max, self._grown)
        return self._estimated_view(estimate, t)

    def predict_estimated(self, estimator: ObstacleEstimator, t: float) -> ObstacleView:
        """``filter_estimated(estimator.predict(t), t)`` with the prediction and the inflation in one compiled call
        (:meth:`~pliant.estimation.ObstacleEstimator.predict_inflated`; the control tick's path, the same numbers)."""
        estimate = estimator.estimate
        if estimate.version != self._grown_version:
            self._grow_into(estimate)
        estimator.predict_inflated(t, self._k, self._grow_max)
        return self._estimated_view(estimate, t)

    def _estimated_view(self, estimate: EstimatedObstacles, t: float) -> ObstacleView:
        """The inflated obstacles stamped ``estimate.t`` and the stale flag and DMP pause of the frame's age (one of
        three records made by :meth:`_grow_into`: immutable, and building one costs ~0.4 us of the tick)."""
        _set(self._grown_obstacles, "timestamp", estimate.t)
        fresh, stale, paused = self._grown_views
        stamp = estimate.measured
        if stamp is None:
            return fresh
        age = t - stamp
        if age <= 1e-9:
            return fresh
        if age > self._outage_after:  # an outage: the speed bound covers what the sensor has not shown (§9.4)
            self._grown += self.params.obstacle_speed_bound * (age - self._outage_after) if math.isfinite(age) else 0.0
        if age > self.params.stale_timeout or not math.isfinite(age):
            return paused
        return stale

    def _grow_into(self, estimate: EstimatedObstacles) -> None:
        """A new track set: an ``Obstacles`` sharing the estimate's arrays, its sizes views of ``estimate.inflated``
        (where :meth:`predict_estimated`'s kernel writes them)."""
        o = estimate.obstacles
        n, k, m = o.n_spheres, o.n_capsules, o.n_boxes
        grown = estimate.inflated
        assert o.sphere_velocities is not None and o.plane_influence is not None
        self._grown_obstacles = Obstacles.trusted(
            o.sphere_centers, grown[:n], o.sphere_velocities, o.plane_points, o.plane_normals, o.plane_influence,
            o.capsule_A, o.capsule_B, grown[n : n + k], o.timestamp, o.box_centers, o.box_rotations,
            grown[n + k :].reshape(m, 3), o.capsule_velocities_A, o.capsule_velocities_B, o.box_velocities,
            o.sphere_ids, o.capsule_ids, o.box_ids,
        )  # fmt: skip
        self._grown = grown
        self._grown_version = estimate.version
        out = self._grown_obstacles
        self._grown_views = (
            ObstacleView(out, False, _F.NONE),
            ObstacleView(out, False, _F.OBSTACLES_STALE),
            ObstacleView(out, True, _F.OBSTACLES_STALE | _F.DMP_PAUSED),
        )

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


def _box_check(bc: FloatArray, br: FloatArray, bh: FloatArray, bound: float) -> int:
    """``observation_check``'s codes for the box rows (run only when there are boxes; rotation entries and centre
    coordinates are judged by magnitude, half extents by value; non-finite and bad rotations are the kernel's)."""
    if bc.ndim != 2 or br.ndim != 3 or bh.ndim != 2 or bc.shape[1] != 3 or br.shape[1:] != (3, 3) or bh.shape[1] != 3:
        return 1
    if br.shape[0] != bc.shape[0] or bh.shape[0] != bc.shape[0]:
        return 1
    beyond = np.any((np.abs(bc) > bound) & np.isfinite(bc)) or np.any((np.abs(br) > bound) & np.isfinite(br))
    return 2 if beyond or np.any((bh > bound) & np.isfinite(bh)) else 0


def _velocity_check(o: Obstacles, bound: float) -> int:
    """``observation_check``'s codes for the capsule endpoint and box velocities [m/s] (run only when there are
    capsules or boxes): rows that match their shapes, finite speeds within ``bound``."""
    va, vb, vx = o.capsule_velocities_A, o.capsule_velocities_B, o.box_velocities
    if va is None or vb is None or vx is None:
        return 1
    k, m = o.capsule_A.shape[0], o.box_centers.shape[0]
    if va.shape != (k, 3) or vb.shape != (k, 3) or vx.shape != (m, 3):
        return 1
    beyond = [np.any((np.abs(v) > bound) & np.isfinite(v)) for v in (va, vb, vx) if v.shape[0]]
    return 2 if any(beyond) else 0
