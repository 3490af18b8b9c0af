"""The controller's task: a sequence of movements (DMPs), each with a fixed, demonstrated or moving goal (eq. 15),
stepped once per tick and started one after the other (docs/algorithm.md §1.5, §3.8, §3.9).

A part of :class:`~pliant.control.controller.Controller` (its base class): the DMP side of the tick, apart from
the torques.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from pliant._types import FloatArray
from pliant.body.flags import SafetyFlag
from pliant.control._discount import discounted_error
from pliant.control.params import ControllerParams
from pliant.control.safety import SafetyLayer
from pliant.dmp.virtual import VirtualDMP
from pliant.errors import PliantError
from pliant.robot.model import RobotModel

#: A moving goal: time [s] -> (goal position [m], goal velocity [m/s]).
MovingGoal = Callable[[float], tuple[FloatArray, FloatArray]]

_GOAL_NONFINITE = int(SafetyFlag.GOAL_NONFINITE)


def _vec3(v: object) -> FloatArray | None:
    """``v`` as a finite real float64 3-vector, or ``None`` for anything else (never raises)."""
    try:
        a = np.asarray(v)
        if a.shape != (3,) or a.dtype.kind not in "fiu":
            return None
        a = np.array(a, dtype=np.float64)  # a copy: the output keeps it, whatever the callable does to its array
        return a if math.isfinite(float(a[0]) + float(a[1]) + float(a[2])) else None
    except Exception:  # a user callable's return value: whatever np.asarray or float() raises
        return None


class TaskSequence:
    """The movements of a task and their goals: :class:`~pliant.control.controller.Controller` sets the attributes
    below; these methods step the active DMP, read a moving goal, and start the next movement."""

    robot: RobotModel
    dmps: list[VirtualDMP]
    goals: list[FloatArray | MovingGoal | None]
    index: int
    dt: float
    safety: SafetyLayer
    _params: ControllerParams
    _t_dmp: float | None
    _jl_margin: float
    _tau_jl: FloatArray
    _held_work: FloatArray  # the own-torque discount's scratch (control._discount.work_size)

    @property
    def dmp(self) -> VirtualDMP:
        """The active DMP."""
        return self.dmps[self.index]

    def movement_goal(self, index: int, t: float) -> tuple[FloatArray | None, FloatArray | None]:
        """(goal position, goal velocity) of movement ``index`` at time ``t``; (None, None) = demonstrated.

        Raises:
            Exception: whatever a moving-goal callable raises.
        """
        goal = self.goals[index]
        if goal is None:
            return None, None
        if callable(goal):
            g, dg = goal(t)
            return np.asarray(g, dtype=float), np.asarray(dg, dtype=float)
        return goal, None

    def _goal_now(self, t: float) -> tuple[FloatArray, FloatArray | None, FloatArray | None, str]:
        """(goal for the output, goal_p and dgoal_p for the DMP, why it failed) of the active moving goal at ``t``
        (the caller latches the failure)."""
        source = self.goals[self.index]
        assert callable(source)
        g_raw: object = None
        dg_raw: object = None
        try:
            g_raw, dg_raw = source(t)
            error = ""
        except Exception as exc:  # a user callable: whatever it raises must not escape the tick
            error = f"{type(exc).__name__}: {exc}"
        g, dg = _vec3(g_raw), _vec3(dg_raw)
        bound = self.safety.params.obstacle_bound  # a goal [m] or goal speed [m/s] beyond it is a corrupt value
        if g is not None and dg is not None and max(float(np.abs(g).max()), float(np.abs(dg).max())) > bound:
            error = f"beyond the physical bound of {bound:g} m (or m/s)"
            g = None
        if g is None or dg is None:
            return self.dmp.goal_p, None, None, f"non-finite or malformed goal at t={t}: {error or (g_raw, dg_raw)}"
        return g, g, dg, ""

    def _advance(
        self,
        t: float,
        p: FloatArray,
        e_p: FloatArray,
        de_p: FloatArray,
        v_obs: FloatArray,
        goal: FloatArray,
        goal_p: FloatArray | None,
        dgoal_p: FloatArray | None,
        e_tau: FloatArray | None = None,
        dt: float | None = None,
    ) -> int:
        """Step the DMP and start the next movement when this one is done; returns flags (a latched fault).

        ``e_tau`` (default ``e_p``) sets the time scaling τ (eq. 4; docs/algorithm.md §3.9); ``dt`` the step
        (default: the measured time since the last step, :meth:`_dmp_dt`).
        """
        try:
            step = self._dmp_dt(t) if dt is None else dt
            self.dmp.step(step, e_p, de_p, v_obs, goal_p=goal_p, dgoal_p=dgoal_p, e_tau=e_tau)
        except PliantError as exc:  # never let bad data escape the control step: hold instead
            return self.safety.latch(f"DMP step rejected its input at t={t}: {exc}")
        return self._next_movement(t, p, goal)

    def _stepped(self, t: float, p: FloatArray, goal: FloatArray, code: int, dt: float) -> int:
        """After the fused call stepped the DMP (its return ``code``): what :meth:`_advance` does after its step."""
        try:
            self.dmp._after_external_step(code, dt)
        except PliantError as exc:  # the kernel rejected the input (the state is unchanged): hold instead
            return self.safety.latch(f"DMP step rejected its input at t={t}: {exc}")
        return self._next_movement(t, p, goal)

    def _next_movement(self, t: float, p: FloatArray, goal: FloatArray) -> int:
        """Start the next movement when this one is done; returns flags (a latched fault)."""
        try:
            self._advance_task(t, p, goal)
        except Exception as exc:  # the next movement's goal callable, or a bad goal for its reset
            return _GOAL_NONFINITE | self.safety.latch(f"starting movement {self.index + 1} failed at t={t}: {exc!r}")
        return 0

    def _dmp_dt(self, t: float, commit: bool = True) -> float:
        """The DMP's integration step [s]: the measured time since its last step (catalogue #23).

        A late or early cycle (jitter) or one after lost packets moves the reference by the time that passed, so the
        path keeps its timing; the nominal period when the cycle was on time (to 1 ns: nominal runs stay
        bit-identical), at most ``max_missed_cycles + 1`` periods (more latches a fault first).
        """
        last = self._t_dmp
        if commit:
            self._t_dmp = t
        if last is None:
            return self.dt
        elapsed = t - last
        if abs(elapsed - self.dt) <= 1e-9 or not elapsed > 0.0:  # on time; <= 0 never passes the state check
            return self.dt
        return min(elapsed, (self.safety.params.max_missed_cycles + 1) * self.dt)

    def _time_scaling_error(self, q: FloatArray, J: FloatArray, M: FloatArray, e_p: FloatArray) -> FloatArray:
        """``e_p`` less the part the soft joint-limit torque explains (docs/algorithm.md §3.9); ``e_p`` when none.

        The torque counts in full in the outer half of the band and fades to nothing at the limit (near the stop the
        freeze of eq. 4 is what keeps the impedance from pressing the joint through it).

        Only the joint-limit torque counts: the nullspace torque is dynamically consistent (``J M⁻¹ τ_n = 0``, §5.2),
        so it holds the flange nowhere. The compiled kernel the fused tick calls too (``control._discount``: the
        paths stay bit-identical; :mod:`pliant.dmp.held` is its reference). Never raises: a failed factorisation
        keeps ``e_p`` (the conservative side).
        """
        if not (self._params.discount_own_torques and self._jl_margin > 0.0 and self._tau_jl.any()):
            return e_p
        lo, hi = self.robot.position_limits
        e_tau = np.empty(3)
        discounted_error(
            q, J, M, self._tau_jl, lo, hi, self._jl_margin, self._params.stiffness, e_p, self._held_work, e_tau
        )
        return e_tau

    def _advance_task(self, t: float, p: FloatArray, goal: FloatArray) -> None:
        """Start the next movement once this one's phase has decayed and the flange is at its goal."""
        if self.index >= len(self.dmps) - 1:
            return
        dmp = self.dmp
        at_goal = float(np.linalg.norm(p - goal)) < self._params.advance_tolerance
        if dmp.reference.x < dmp.params.done_phase and at_goal:
            ref, nxt = dmp.reference, self.index + 1
            goal_p = self.movement_goal(nxt, t)[0]  # may raise (a user callable): then nothing has changed
            self.dmps[nxt].reset(np.array(ref.y), np.array(ref.Q_d), goal_p=goal_p)
            self.index = nxt
