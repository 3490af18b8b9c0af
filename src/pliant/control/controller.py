"""The whole control scheme of the paper's Fig. 1, one tick at a time (hardware-agnostic, no MuJoCo).

The task's movements and goals are :mod:`pliant.control.task`, the obstacle intake :mod:`pliant.control.intake`, the
staged tick and the hold :mod:`pliant.control.staged` (the controller's base class, itself on the other two); the
tick's order and the fused call are here.

Each stage returns what it computed as a value (the safety layer's verdicts and shaped torque, the impedance's and
the nullspace's records); the controller combines them top to bottom and keeps only its own state (the task
index, the last accepted obstacle observation, the gravity torque for a hold). docs/algorithm.md §1.5.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.avoidance.params import AvoidanceParams
from pliant.avoidance.signal import AvoidanceField
from pliant.avoidance.steering import SteeringParams
from pliant.body.flags import SafetyFlag
from pliant.control._discount import load_discount_kernel, work_size
from pliant.control.fused import FusedTick, Unfused, unsupported
from pliant.control.impedance import ImpedanceLaw
from pliant.control.nullspace import NullspaceDamping
from pliant.control.output import ControlOutput
from pliant.control.params import ControllerParams, SafetyParams
from pliant.control.safety import SafetyLayer
from pliant.control.split import ObstacleSplit
from pliant.control.staged import StagedTick, frozen
from pliant.control.state import RobotState
from pliant.control.task import MovingGoal
from pliant.dmp.virtual import VirtualDMP
from pliant.errors import ConfigError, PliantError
from pliant.estimation.estimator import ObstacleEstimator
from pliant.estimation.params import EstimatorParams
from pliant.geometry.obstacles import Obstacles
from pliant.robot.model import RobotModel

_NO_OBSTACLES = Obstacles()
_DROPPED = int(SafetyFlag.OBSTACLES_DROPPED)
_PAUSED = int(SafetyFlag.DMP_PAUSED)
_GOAL_NONFINITE = int(SafetyFlag.GOAL_NONFINITE)
_FAULT = int(SafetyFlag.FAULT)


class Controller(StagedTick):
    """Virtual DMP -> Cartesian impedance + nullspace avoidance -> safety layer (paper Fig. 1).

    One tick (docs/algorithm.md §1.5): the safety layer checks the state; the model is updated once;
    e_p = p - y; the obstacle observation is checked and aged, and the avoidance field gives q_dot_obs
    (eqs. 11-14) and v_obs = J q_dot_obs (eq. 6); the torque follows the *current* reference (eq. 5) plus the
    nullspace torque (eqs. 7-10) and gravity; the safety layer shapes it; then the DMP advances one step with
    tau(e_p), v_obs and this tick's goal (eqs. 1-4, 15). A task may be a sequence of DMPs: when one is done
    the next starts from the current reference.

    Args:
        robot: The controller's model.
        dmps: One DMP or a sequence (a task made of several movements).
        params: Impedance and nullspace gains.
        avoidance: Avoidance parameters (``None``: no avoidance).
        safety: Safety-layer parameters.
        dt: Control period [s].
        goals: The one door for goals, one entry per DMP: ``None`` keeps the demonstrated goal, an array [m] is a
            fixed goal, a callable ``t -> (g, dg)`` [m, m/s] is a moving goal (eq. 15), evaluated inside every
            :meth:`step` at the state's time.
        estimator: Parameters of the obstacle state estimator (docs/algorithm.md §9): with ``safety``'s
            ``obstacle_inflation = "uncertainty"`` every accepted observation updates it and the avoidance sees its
            prediction to each tick's time, inflated by the uncertainty. ``None`` (or ``"age"``): the observation
            itself, aged (§7.3).
        fused: Run each tick's arithmetic as one compiled call (:mod:`pliant.control.fused`, the same numbers
            as the staged path); configurations it does not cover run staged (:attr:`fused_off_reason`).
        reuse_outputs: With the fused tick, hand out one :class:`ControlOutput` (with one reference and one
            avoidance signal) whose fields the next :meth:`step` overwrites, its arrays views of one output buffer
            (no record and no output array is built per tick, ``tau_gravity`` is a view of the tick's g: for loops
            that copy what they keep at once, a log, a driver); ``False``: every tick's output is a record of its
            own with arrays of its own.

    Raises:
        ConfigError: a bad control period, no DMP, or a goal list of the wrong length or with a malformed
            fixed goal.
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
        estimator: EstimatorParams | None = EstimatorParams(),  # noqa: B008 (frozen, immutable)
        fused: bool = True,
        reuse_outputs: bool = False,
    ) -> None:
        if not 0.0 < dt <= 0.01:
            raise ConfigError(f"dt: expected a control period 0 < dt <= 0.01 s, got {dt}")
        self.robot = robot
        self.dmps = [dmps] if isinstance(dmps, VirtualDMP) else list(dmps)
        if not self.dmps:
            raise ConfigError("dmps: expected at least one DMP")
        goal_list = list(goals) if goals is not None else [None] * len(self.dmps)
        if len(goal_list) != len(self.dmps):
            raise ConfigError(f"goals: expected {len(self.dmps)} entries (one per DMP), got {len(goal_list)}")
        self.goals: list[FloatArray | MovingGoal | None] = [self._fixed_goal(i, g) for i, g in enumerate(goal_list)]
        self._params = params or ControllerParams()
        self.dt = float(dt)
        self.impedance = ImpedanceLaw(self.params, robot)
        self.nullspace = NullspaceDamping(self.params.nullspace_damping, self.params.nullspace_basis)
        if avoidance is not None and avoidance.self_pairs is None and robot.description.self_pairs:
            avoidance = replace(avoidance, self_pairs=robot.description.self_pairs)  # the robot's own pairs
        use_avoid = avoidance is not None and self.params.use_avoidance
        #: The flange-only baseline (Hoffmann et al. 2009) instead of the full-body field; None: the paper's.
        self.steering: SteeringParams | None = None
        if use_avoid and avoidance is not None and self.params.obstacle_coupling == "flange_steering":
            self.steering = SteeringParams(influence=avoidance.default_influence)
            use_avoid = False
        self.avoidance = AvoidanceField(avoidance, robot.velocity_limit) if use_avoid and avoidance else None
        #: Nullspace-first split of q_dot_obs (§5.6); None: the paper's eq. (6).
        self.split: ObstacleSplit | None = None
        if self.avoidance is not None and self.params.use_nullspace and self.params.obstacle_split != "paper":
            self.split = ObstacleSplit(self.avoidance.params.velocity_fraction * robot.velocity_limit)
        self.safety = SafetyLayer(
            safety or SafetyParams(), robot.effort_limit, self.dt, robot.position_limits, robot.velocity_limit
        )
        self.index = 0
        # Inputs of numba kernels stay writable (a read-only array is a separate, compiled-on-first-use signature);
        # the constants handed out in ControlOutputs are read-only, so no caller can corrupt a later tick.
        self._zero = np.zeros(robot.dof)
        self._zero6 = np.zeros(6)
        self._zero_out = frozen(np.zeros(robot.dof))
        self._nan3 = frozen(np.full(3, np.nan))
        self._nan4 = frozen(np.full(4, np.nan))
        self._last_obstacles = _NO_OBSTACLES
        self._obstacles_received: float | None = None
        self._previous: tuple[Obstacles, float | None] = (_NO_OBSTACLES, None)
        #: The obstacle state estimator (None: observations are used as they are and aged, §7.3).
        self.estimator: ObstacleEstimator | None = None
        if estimator is not None and self.safety.params.obstacle_inflation == "uncertainty":
            self.estimator = ObstacleEstimator(estimator)
        #: Obstacle observations rejected as a whole since the last reset, and the last reason.
        self.obstacles_rejected = 0
        self.last_rejection = ""
        self._started = False
        self._t_dmp: float | None = None  # time of the DMP's last step [s] (catalogue #23)
        self._jl_margin = self.params.joint_limit_margin
        onset = self.params.velocity_limit_onset
        self._dq_onset = onset * np.asarray(robot.velocity_limit, dtype=float) if onset > 0.0 else None
        self._tau_v = np.zeros(robot.dof)
        self._tau_jl = np.zeros(robot.dof)
        self._held_work = np.zeros(work_size(robot.dof))
        self._g_hold: FloatArray | None = None
        self._reuse_outputs = reuse_outputs
        #: Why the ticks run staged (``""``: fused).
        self.fused_off_reason = unsupported(self) if fused else "fused=False"
        self._fused = FusedTick(self) if not self.fused_off_reason else None
        if self._fused is None:  # staged: load (or compile) the discount's kernel now, not at the first banded tick
            load_discount_kernel(*robot.position_limits, self._params.stiffness)  # the arrays its ticks pass

    @staticmethod
    def _fixed_goal(index: int, goal: ArrayLike | MovingGoal | None) -> FloatArray | MovingGoal | None:
        if goal is None or callable(goal):
            return goal
        try:
            return as_array(goal, (3,), f"goals[{index}]")
        except PliantError as exc:
            raise ConfigError(str(exc)) from exc

    def __getstate__(self) -> dict[str, object]:
        """Copies and pickles leave the fused call's arena behind (its views would come back as separate arrays, no
        longer shared with the stages); :meth:`__setstate__` builds a new one from the copied state."""
        state = self.__dict__.copy()
        state["_fused"] = None
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        if not self.fused_off_reason:
            self._fused = FusedTick(self)
            self._fused.reuse_outputs = self._reuse_outputs

    @property
    def params(self) -> ControllerParams:
        """The impedance and nullspace gains and options, fixed for the controller's life (the stages and the fused
        call are built from them; build a new ``Controller`` to change them)."""
        return self._params

    @property
    def reuse_outputs(self) -> bool:
        """The fused tick hands out one output record and views of one buffer, both overwritten by the next
        :meth:`step` (see the class arguments); a loop that copies each output at once may switch it on for its run."""
        return self._reuse_outputs

    @reuse_outputs.setter
    def reuse_outputs(self, on: bool) -> None:
        self._reuse_outputs = bool(on)
        if self._fused is not None:
            self._fused.reuse_outputs = self._reuse_outputs

    @property
    def done(self) -> bool:
        """True once the last DMP of the task has finished."""
        return self.index == len(self.dmps) - 1 and self.dmp.done

    def reset(self, state: RobotState) -> None:
        """Start the task at the robot's measured pose (y(0) = p(0), e_Q(0) from Q(0)); clear the safety latch.

        Raises:
            ShapeError, NonFiniteError: the state is not a finite (n,) measurement.
            ConfigError: the first movement's goal callable fails.
        """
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
        self._previous = (_NO_OBSTACLES, None)
        if self.estimator is not None:
            self.estimator.reset()
        self.obstacles_rejected = 0
        self.last_rejection = ""
        self._t_dmp = float(state.t)
        self._started = True

    def step(self, state: RobotState | None, obstacles: Obstacles | None = None) -> ControlOutput:
        """One control tick (paper Fig. 1; docs/algorithm.md §1.5).

        Args:
            state: The measured robot state, or ``None`` for a lost packet.
            obstacles: What perception sees now. ``None`` means no new observation this tick: the last one is
                reused with its old time stamp, so the stale policy (growing radii, then a DMP pause) applies.
                Pass ``Obstacles()`` for "nothing there". Rows with NaN/inf or a negative radius are dropped
                and counted; an observation that is not an ``Obstacles``, has a time stamp that is not a finite
                real number, or values beyond ``SafetyParams.obstacle_bound`` is rejected as a whole (flag
                ``OBSTACLES_DROPPED``, counted in ``obstacles_rejected``) and the last observation stays.

        Returns:
            The commanded torque and every term and diagnostic of the tick. After the first call it never
            raises: a bad state, a goal callable that fails, or a singular solve in ``ideal`` mode holds the
            robot and latches a fault; a bad observation is rejected.

        Raises:
            ConfigError: the first call has no state to reset at.
        """
        if not self._started:
            if state is None:
                raise ConfigError("Controller.step: call reset(state) with a valid state first")
            self.reset(state)
        # 1. State check (§7.1): a state the controller may use, or a hold.
        verdict = self.safety.check_state(state)
        flags = verdict.flags
        if verdict.state is None:
            return self._hold(verdict, self.dmp.reference, flags)
        t = verdict.state.t
        # 2. Obstacles (§7.3, §9): accept or reject this tick's observation; a new one updates the estimator; the
        # avoidance sees the estimate predicted to t and inflated by its uncertainty (or, without an estimator, the
        # observation in force, aged).
        bits, view, arrived = self._obstacle_stage(obstacles, t)
        flags |= bits
        if self._fused is not None:
            try:
                return self._fused.step(verdict, flags, view, view.pause, arrived)
            except Unfused:  # arrays the fused call could not take (nothing changed yet): this tick staged
                pass
        return self._staged(verdict, flags, view, arrived)
