"""The tick outside the fused call: each stage its own call (the readable reference), and the hold.

A part of :class:`~pliant.control.controller.Controller` (its base class, on top of the task and the intake):
:meth:`StagedTick._staged` is the tick after the state check and the obstacle stage when the fused call does not
run it (``fused=False``, the configurations :func:`~pliant.control.fused.unsupported` names, arrays it cannot take);
:meth:`StagedTick._hold` is the tick without a usable state (docs/algorithm.md §1.5, §7.4).
"""

from __future__ import annotations

import numpy as np

from pliant._types import FloatArray
from pliant.avoidance.signal import AvoidanceField
from pliant.avoidance.steering import SteeringParams, steering_acceleration
from pliant.body.flags import SafetyFlag
from pliant.control._kernels import all_finite2, joint_limit_torque, joint_velocity_barrier
from pliant.control.impedance import ImpedanceLaw
from pliant.control.intake import ObstacleIntake
from pliant.control.nullspace import NullspaceDamping
from pliant.control.output import ControlOutput
from pliant.control.safety import ObstacleView, StateVerdict
from pliant.control.split import ObstacleSplit
from pliant.control.task import TaskSequence
from pliant.dmp.reference import Reference

_DROPPED = int(SafetyFlag.OBSTACLES_DROPPED)
_PAUSED = int(SafetyFlag.DMP_PAUSED)
_GOAL_NONFINITE = int(SafetyFlag.GOAL_NONFINITE)
_FAULT = int(SafetyFlag.FAULT)


def frozen(a: FloatArray) -> FloatArray:
    """``a``, made read-only (an output's arrays: a record must not change under its holder)."""
    a.setflags(write=False)
    return a


class StagedTick(ObstacleIntake, TaskSequence):
    """The staged tick and the hold, on the task's and the intake's state and methods:
    :class:`~pliant.control.controller.Controller` (its subclass) sets the attributes below."""

    avoidance: AvoidanceField | None
    impedance: ImpedanceLaw
    nullspace: NullspaceDamping
    split: ObstacleSplit | None
    steering: SteeringParams | None
    _zero: FloatArray
    _zero6: FloatArray
    _zero_out: FloatArray
    _nan3: FloatArray
    _nan4: FloatArray
    _g_hold: FloatArray | None
    _dq_onset: FloatArray | None
    _tau_v: FloatArray

    def _staged(self, verdict: StateVerdict, flags: int, view: ObstacleView, arrived: bool) -> ControlOutput:
        """The tick after the obstacle stage, each stage its own call (the readable reference of the fused path)."""
        assert verdict.state is not None
        ref = self.dmp.reference
        t = verdict.state.t
        # 3. Model update (§2.6).
        kin = self.robot.update(verdict.state.q, verdict.state.dq)
        self._g_hold = kin.g
        # 4. Tracking errors of the DMP coupling (§4.1).
        e_p = kin.p - ref.y
        de_p = kin.twist[:3] - ref.dy
        flags |= view.flags
        pause = view.pause
        # 5. Avoidance (eqs. 6, 11-14; §6).
        signal = None
        if self.avoidance is not None:
            try:
                signal = self.avoidance.evaluate(kin, view.obstacles)
            except Exception as exc:  # arrays the check could not judge (an unvalidated Obstacles.trusted)
                flags |= self._reject(t, f"avoidance rejected the arrays: {type(exc).__name__}", arrived) | _PAUSED
                pause = True
        dq_obs, v_obs = self._zero, self._zero6
        if signal is not None:
            if signal.dropped:
                flags |= _DROPPED
            if all_finite2(signal.dq_obs, signal.v_obs):
                dq_obs, v_obs = signal.dq_obs, signal.v_obs
            else:  # never reached with bounded rows; if geometry fails, drop the observation, not the robot
                flags |= self._reject(t, "non-finite avoidance signal", arrived) | _PAUSED
                pause, signal = True, None
        dq_null = dq_obs  # what the nullspace torque tracks: all of q_dot_obs (eq. 7), or the split's (§5.6)
        if self.split is not None and signal is not None:
            dq_null, v_obs = self.split.apply(kin.J, signal.dm_dq, dq_obs, v_obs)
        # 6. Impedance (eq. 5, §4) + nullspace (eqs. 7-10, §5) + soft joint limits (§5.5) + velocity barrier (§7.8).
        try:
            imp = self.impedance.torque(kin, ref.y, ref.dy, ref.ddy, ref.Q_d, ref.w_d, ref.dw_d)
        except np.linalg.LinAlgError as exc:  # ideal mode: a singular mass or task-inertia solve
            flags |= self.safety.latch(f"impedance solve failed at t={t}: {exc}")
            return self._hold(verdict, ref, flags)
        if self._params.use_nullspace:
            null = self.nullspace.torque(kin, dq_null)
            tau_null, column = null.tau, null.column
        else:
            tau_null, column = self._zero_out, -1
        if self._jl_margin > 0.0:
            lo, hi = self.robot.position_limits
            prm = self._params
            n_active = joint_limit_torque(
                kin.q, kin.dq, lo, hi, prm.joint_limit_margin, prm.joint_limit_stiffness, prm.joint_limit_damping,
                self._tau_jl,
            )  # fmt: skip
            if n_active:
                tau_null = tau_null + self._tau_jl
        if self._dq_onset is not None and joint_velocity_barrier(
            kin.dq, self._dq_onset, kin.M, self._params.velocity_limit_rate, self._tau_v
        ):  # catalogue #11: brake a joint past the onset (§7.8); its e_p slows the DMP through eq. 4
            tau_null = tau_null + self._tau_v
        # 7. Safety shaping (§7.2): finite check, saturation, rate limit.
        shaped = self.safety.limit(kin.g + imp.tau + tau_null)
        flags |= shaped.flags
        # 8. DMP step (eqs. 1-4, 15; §3.8) with this tick's goal, unless paused or faulted.
        index = self.index
        if callable(self.goals[index]):
            goal, goal_p, dgoal_p, reason = self._goal_now(t)
            if reason:
                flags |= _GOAL_NONFINITE | self.safety.latch(reason)
        else:
            goal, goal_p, dgoal_p = self.dmp.goal_p, None, None
        if not (pause or flags & _FAULT):
            if self.steering is not None:
                z = ref.dy * ref.time_scale  # τ ẏ: the scaled velocity the steering term turns
                self.dmp.set_acceleration_coupling(steering_acceleration(ref.y, z, view.obstacles, self.steering))
            e_tau = self._time_scaling_error(kin.q, kin.J, kin.M, e_p)
            flags |= self._advance(t, kin.p, e_p, de_p, v_obs, goal, goal_p, dgoal_p, e_tau)
        else:  # a paused DMP does not catch up the paused time when it resumes (_dmp_dt)
            self._t_dmp = t
        # 9. Output.
        return ControlOutput(
            t, shaped.tau, frozen(kin.g.view()), imp.tau, tau_null, e_p, imp.e_o, kin.p, kin.Q, ref, signal, flags,
            index, column, goal, self.obstacles_rejected,
        )  # fmt: skip

    def _hold(self, verdict: StateVerdict, ref: Reference, flags: int) -> ControlOutput:
        """No usable state this tick: repeat the last command, or hold (gravity + damping) once faulted.

        With a sound measurement (``verdict.measured``) gravity is compensated at the current configuration (the
        robot may sag or be moved by hand) and the current velocity is damped; otherwise gravity of the last good
        configuration alone (docs/algorithm.md §7.4).
        """
        measured = verdict.measured
        if measured is not None:
            self._g_hold = self.robot.update(measured.q, measured.dq).g
        elif self._g_hold is None:
            self._g_hold = np.zeros(self.robot.dof)
        else:  # the last good tick's g: its own array (the fused tick's is a slice of the buffer the next tick writes)
            self._g_hold = self._g_hold.copy()
        shaped = self.safety.hold(self._g_hold, measured.dq if measured is not None else None)
        return ControlOutput(
            verdict.t, shaped.tau, frozen(self._g_hold.view()), self._zero_out, self._zero_out, self._nan3,
            self._nan3, self._nan3, self._nan4, ref, None, flags | shaped.flags, self.index, -1, self.dmp.goal_p,
            self.obstacles_rejected,
        )  # fmt: skip
