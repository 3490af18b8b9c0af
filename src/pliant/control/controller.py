"""The whole control scheme of the paper's Fig. 1, one tick at a time (hardware-agnostic, no MuJoCo)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant.avoidance.params import AvoidanceParams
from pliant.avoidance.signal import AvoidanceField, AvoidanceSignal
from pliant.body.flags import SafetyFlag
from pliant.control._kernels import joint_limit_torque
from pliant.control.impedance import ImpedanceLaw
from pliant.control.nullspace import NullspaceDamping
from pliant.control.params import ControllerParams, SafetyParams
from pliant.control.safety import SafetyLayer
from pliant.control.state import RobotState
from pliant.dmp.reference import Reference
from pliant.dmp.virtual import VirtualDMP
from pliant.errors import ConfigError, PliantError
from pliant.geometry.obstacles import Obstacles
from pliant.robot.model import RobotModel

#: A moving goal: time [s] -> (goal position [m], goal velocity [m/s]).
MovingGoal = Callable[[float], tuple[FloatArray, FloatArray]]

_NO_OBSTACLES = Obstacles()
_DROPPED = int(SafetyFlag.OBSTACLES_DROPPED)
_GOAL_NONFINITE = int(SafetyFlag.GOAL_NONFINITE)


@dataclass(frozen=True, slots=True)
class ControlOutput:
    """Everything one tick produced (the run log is these values over time).

    ``tau_cmd``, ``tau_gravity`` and the shared zero/NaN arrays of a hold are read-only views of arrays the
    controller keeps; copy them to modify.

    Attributes:
        t: Time of the robot state [s].
        tau_cmd: Commanded torque after the safety layer [Nm], shape (n,).
        tau_gravity: Gravity compensation g(q) [Nm].
        tau_task: Impedance torque J^T F (plus inertial feed-forward in ``ideal`` mode) [Nm].
        tau_null: Nullspace torque of eq. (7) plus the soft joint-limit torque [Nm].
        e_p: Position tracking error p - y [m], shape (3,).
        e_o: Orientation error 2 log(Q conj(Q_d)) [rad], shape (3,).
        p: Flange position [m]; Q: flange orientation [w, x, y, z].
        reference: The DMP reference the torque tracked this tick.
        avoidance: The avoidance signal (None when avoidance is off or the tick held).
        flags: :class:`SafetyFlag` bits.
        dmp_index: Index of the active DMP in the task sequence.
        nullspace_column: 0-based column k* chosen for Z (-1 when unused).
        goal: The active movement's position goal this tick [m] (moving for a conveyor goal).
    """

    t: float
    tau_cmd: FloatArray
    tau_gravity: FloatArray
    tau_task: FloatArray
    tau_null: FloatArray
    e_p: FloatArray
    e_o: FloatArray
    p: FloatArray
    Q: FloatArray
    reference: Reference
    avoidance: AvoidanceSignal | None
    flags: int
    dmp_index: int
    nullspace_column: int
    goal: FloatArray

    @property
    def faulted(self) -> bool:
        return bool(self.flags & SafetyFlag.FAULT)


def _frozen(a: FloatArray) -> FloatArray:
    a.setflags(write=False)
    return a


def _finite_vec(v: object) -> bool:
    """A finite real 3-vector (a goal position or velocity); False for anything else, never raises."""
    try:
        a = np.asarray(v)
        return a.shape == (3,) and a.dtype.kind in "fiu" and math.isfinite(float(a[0]) + float(a[1]) + float(a[2]))
    except (TypeError, ValueError, OverflowError):
        return False


class Controller:
    """Virtual DMP -> Cartesian impedance + nullspace avoidance -> safety layer (paper Fig. 1).

    Per tick (DESIGN.md): update the model once; e_p = p - y; obstacles -> q_dot_obs (eqs. 11-14) and
    v_obs = J q_dot_obs (eq. 6); torque from the *current* reference (eq. 5) plus the nullspace torque
    (eqs. 7-10) and gravity; the safety layer shapes it; then the DMP advances one step with tau(e_p) and
    v_obs (eqs. 1-4, 15). A task may be a sequence of DMPs: when one is done the next starts from the
    current reference.

    Args:
        robot: The controller's model.
        dmps: One DMP or a sequence (a task made of several movements).
        params: Impedance and nullspace gains.
        avoidance: Avoidance parameters (``None``: no avoidance).
        safety: Safety-layer parameters.
        dt: Control period [s].
        goals: Optional position goal per DMP: ``None`` keeps the demonstrated goal, an array [m] is a fixed
            goal, a callable ``t -> (g, dg)`` [m, m/s] is a moving goal (eq. 15), evaluated every tick.
    """

    def __init__(
        self,
        robot: RobotModel,
        dmps: VirtualDMP | Sequence[VirtualDMP],
        params: ControllerParams | None = None,
        avoidance: AvoidanceParams | None = None,
        safety: SafetyParams | None = None,
        dt: float = 0.001,
        goals: Sequence[ArrayLike | MovingGoal | None] | None = None,
    ) -> None:
        if not 0.0 < dt <= 0.01:
            raise ConfigError(f"dt: expected a control period 0 < dt <= 0.01 s, got {dt}")
        self.robot = robot
        self.dmps = [dmps] if isinstance(dmps, VirtualDMP) else list(dmps)
        if not self.dmps:
            raise ConfigError("dmps: expected at least one DMP")
        self.goals = list(goals) if goals is not None else [None] * len(self.dmps)
        if len(self.goals) != len(self.dmps):
            raise ConfigError(f"goals: expected {len(self.dmps)} entries (one per DMP), got {len(self.goals)}")
        self.params = params or ControllerParams()
        self.dt = float(dt)
        self.impedance = ImpedanceLaw(self.params, robot.pin_model, robot.flange_frame_id)
        self.nullspace = NullspaceDamping(self.params.nullspace_damping, self.params.nullspace_basis)
        use_avoid = avoidance is not None and self.params.use_avoidance
        self.avoidance = AvoidanceField(avoidance, robot.velocity_limit) if use_avoid and avoidance else None
        self.safety = SafetyLayer(
            safety or SafetyParams(), robot.effort_limit, self.dt, robot.position_limits, robot.velocity_limit
        )
        self.index = 0
        # Inputs of numba kernels stay writable (a read-only array is a separate, compiled-on-first-use signature);
        # the constants handed out in ControlOutputs are read-only, so no caller can corrupt a later tick.
        self._zero = np.zeros(robot.dof)
        self._zero6 = np.zeros(6)
        self._zero_out = _frozen(np.zeros(robot.dof))
        self._nan3 = _frozen(np.full(3, np.nan))
        self._nan4 = _frozen(np.full(4, np.nan))
        self._last_obstacles = _NO_OBSTACLES
        self._obstacles_received: float | None = None
        self._started = False
        self._jl_margin = self.params.joint_limit_margin
        self._tau_jl = np.zeros(robot.dof)
        self._g_hold: FloatArray | None = None

    @property
    def dmp(self) -> VirtualDMP:
        """The active DMP."""
        return self.dmps[self.index]

    @property
    def done(self) -> bool:
        """True once the last DMP of the task has finished."""
        return self.index == len(self.dmps) - 1 and self.dmp.done

    def reset(self, state: RobotState) -> None:
        """Start the task at the robot's measured pose (y(0) = p(0), e_Q(0) from Q(0)); clear the safety latch."""
        kin = self.robot.update(state.q, state.dq)
        self.index = 0
        try:
            goal_p = self.movement_goal(0, state.t)[0]
        except Exception as exc:  # a user callable: say which goal failed
            raise ConfigError(f"goals[0]: the moving goal failed at reset (t={state.t}): {exc!r}") from exc
        self.dmp.reset(kin.p, kin.Q, goal_p=goal_p)
        self.safety.reset()
        self.impedance.reset()
        self._g_hold = kin.g
        self._last_obstacles = _NO_OBSTACLES
        self._obstacles_received = None
        self._started = True

    def movement_goal(self, index: int, t: float) -> tuple[FloatArray | None, FloatArray | None]:
        """(goal position, goal velocity) of movement ``index`` at time ``t``; (None, None) = demonstrated."""
        goal = self.goals[index]
        if goal is None:
            return None, None
        if callable(goal):
            g, dg = goal(t)
            return np.asarray(g, dtype=float), np.asarray(dg, dtype=float)
        return np.asarray(goal, dtype=float), None

    def step(
        self,
        state: RobotState | None,
        obstacles: Obstacles | None = None,
        goal_p: FloatArray | None = None,
        dgoal_p: FloatArray | None = None,
    ) -> ControlOutput:
        """One control tick.

        Args:
            state: The measured robot state, or ``None`` for a lost packet.
            obstacles: What perception sees now (rows with NaN are dropped and counted). ``None`` means no new
                observation this tick: the last one is reused with its old time stamp, so the stale policy
                (growing radii, then a DMP pause) applies. Pass ``Obstacles()`` for "nothing there".
            goal_p: Current position goal [m] for a moving goal (eq. 15); ``None`` uses the movement's goal
                given at construction (a callable is evaluated at ``state.t``).
            dgoal_p: Goal velocity [m/s] (moving goal only).

        Returns:
            The commanded torque and every term and diagnostic of the tick. Never raises on bad data:
            a bad state, a goal callable that fails, or a singular solve in ``ideal`` mode holds the robot
            and latches a fault.
        """
        if not self._started:
            if state is None:
                raise ConfigError("Controller.step: call reset(state) with a valid state first")
            self.reset(state)
        safety = self.safety
        ref = self.dmp.reference
        checked = safety.check_state(state)
        if checked is None:
            return self._hold(state, ref)
        state = checked
        kin = self.robot.update(state.q, state.dq)
        self._g_hold = kin.g
        twist = kin.J @ kin.dq
        e_p = kin.p - ref.y
        de_p = twist[:3] - ref.dy
        if obstacles is not None:
            self._last_obstacles, self._obstacles_received = obstacles, state.t
        obs, pause = safety.filter_obstacles(self._last_obstacles, state.t, self._obstacles_received)
        signal = self.avoidance.evaluate(kin, obs) if self.avoidance is not None else None
        if signal is not None:
            if signal.dropped:
                safety.flags |= _DROPPED
            dq_obs, v_obs = signal.dq_obs, signal.v_obs
        else:
            dq_obs, v_obs = self._zero, self._zero6
        try:
            tau_task = self.impedance.torque(kin, ref.y, ref.dy, ref.ddy, ref.Q_d, ref.w_d, ref.dw_d)
        except np.linalg.LinAlgError as exc:  # ideal mode: a singular mass or task-inertia solve
            safety.latch(f"impedance solve failed at t={state.t}: {exc}")
            return self._hold(state, ref)
        tau_null = self.nullspace.torque(kin, dq_obs) if self.params.use_nullspace else self._zero_out
        if self._jl_margin > 0.0:
            lo, hi = self.robot.position_limits
            prm = self.params
            n_active = joint_limit_torque(
                kin.q, kin.dq, lo, hi, prm.joint_limit_margin, prm.joint_limit_stiffness, prm.joint_limit_damping,
                self._tau_jl,
            )  # fmt: skip
            if n_active:
                tau_null = tau_null + self._tau_jl
        tau_cmd = safety.limit(kin.g + tau_task + tau_null)
        e_o = self.impedance.e[3:].copy()
        index = self.index
        goal_error = ""
        if goal_p is None and callable(self.goals[index]):
            try:
                goal_p, dgoal_p = self.movement_goal(index, state.t)
            except Exception as exc:  # a user callable: whatever it raises must not escape the tick
                goal_error, goal_p, dgoal_p = f"{type(exc).__name__}: {exc}", None, None
        goal = goal_p if goal_p is not None else self.dmp.goal_p
        if goal_error or not _finite_vec(goal) or (dgoal_p is not None and not _finite_vec(dgoal_p)):
            safety.flags |= _GOAL_NONFINITE
            safety.latch(f"non-finite or malformed goal at t={state.t}: {goal_error or (goal, dgoal_p)}")
            goal, goal_p, dgoal_p = self.dmp.goal_p, None, None
        if not pause and not safety.fault:
            try:
                self.dmp.step(self.dt, e_p, de_p, v_obs, goal_p=goal_p, dgoal_p=dgoal_p)
            except PliantError as exc:  # never let bad data escape the control step: hold instead
                safety.latch(f"DMP step rejected its input at t={state.t}: {exc}")
            else:
                try:
                    self._advance_task(state.t, kin.p, goal)
                except Exception as exc:  # the next movement's goal callable, or a bad goal for its reset
                    safety.flags |= _GOAL_NONFINITE
                    safety.latch(f"starting movement {self.index + 1} failed at t={state.t}: {exc!r}")
        flags = safety.flags
        return ControlOutput(
            state.t, tau_cmd, _frozen(kin.g.view()), tau_task, tau_null, e_p, e_o, kin.p, kin.Q, ref, signal, flags,
            index, self.nullspace.column, goal,
        )  # fmt: skip

    def _advance_task(self, t: float, p: FloatArray, goal: FloatArray) -> None:
        """Start the next movement once this one's phase has decayed and the flange is at its goal."""
        if self.index >= len(self.dmps) - 1:
            return
        dmp = self.dmp
        at_goal = float(np.linalg.norm(p - goal)) < self.params.advance_tolerance
        if dmp.reference.x < dmp.params.done_phase and at_goal:
            ref, nxt = dmp.reference, self.index + 1
            goal_p = self.movement_goal(nxt, t)[0]  # may raise (a user callable): then nothing has changed
            self.dmps[nxt].reset(np.array(ref.y), np.array(ref.Q_d), goal_p=goal_p)
            self.index = nxt

    def _hold(self, state: RobotState | None, ref: Reference) -> ControlOutput:
        """No usable state this tick: repeat the last command, or hold (gravity + damping) once faulted.

        While faulted with a sound measured state, gravity is compensated at the current configuration
        (the robot may sag or be moved by hand) and the current velocity is damped; otherwise gravity of the
        last good configuration alone. Uses the safety layer's converted state, never the raw input.
        """
        safety = self.safety
        good, checked = safety.last_good_state, safety.checked
        if safety.state_valid and checked is not None:
            self._g_hold = self.robot.update(checked.q, checked.dq).g
        elif self._g_hold is None:
            self._g_hold = np.zeros(self.robot.dof)
        if safety.fault or safety.last_tau is None:
            dq = checked.dq if safety.state_valid and checked is not None else None
            tau = safety.limit(safety.hold_torque(self._g_hold, dq))
        else:
            tau = safety.limit(safety.last_tau)
        t = good.t if good is not None else float("nan")
        if checked is not None and math.isfinite(checked.t):
            t = checked.t
        return ControlOutput(
            t, tau, _frozen(self._g_hold.view()), self._zero_out, self._zero_out, self._nan3, self._nan3, self._nan3,
            self._nan4, ref, None, int(safety.flags), self.index, -1, self.dmp.goal_p,
        )  # fmt: skip
