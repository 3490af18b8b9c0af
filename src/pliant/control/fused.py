"""The fused control tick: the arithmetic of :meth:`Controller.step` in one compiled call (docs/algorithm.md §1.6).

:class:`FusedTick` owns the argument tuples of :func:`pliant.control._fused.fused_tick`, built once from the
controller's stages (model constants, avoidance field, impedance law, nullspace, soft limits, safety layer). A tick
is one Pinocchio pass (M, g: :meth:`RobotModel.mass_and_gravity_in_place`) and one numba call; the controller's
Python part is what needs Python: the state check, the observation's acceptance and ageing (or the estimator), a
moving goal's callable, the task sequence and the faults. The staged path (each stage its own call) stays as the
readable reference; :func:`unsupported` says which configurations the fused call does not cover (the controller runs
those staged). Tests hold the two paths together.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from pliant._records import slot_constructor, slot_setter
from pliant._types import FloatArray
from pliant.avoidance.params import AvoidanceParams
from pliant.avoidance.signal import AvoidanceField, AvoidanceSignal
from pliant.body.flags import SafetyFlag
from pliant.control import _fused as F
from pliant.control._arena import build_arena
from pliant.control.output import ControlOutput
from pliant.dmp import _kernels as DK
from pliant.dmp.reference import Reference
from pliant.geometry.obstacles import Obstacles

if TYPE_CHECKING:
    from pliant.control.controller import Controller
    from pliant.control.safety import ObstacleView, StateVerdict

_ZERO3 = np.zeros(3)
_NO_PAIR = (-1, "none", -1)  # AvoidanceField._closest without a pair in influence
_CLIPPED = int(SafetyFlag.TORQUE_CLIPPED)
_RATE = int(SafetyFlag.RATE_LIMITED)
_DROPPED = int(SafetyFlag.OBSTACLES_DROPPED)
_PAUSED = int(SafetyFlag.DMP_PAUSED)
_FAULT = int(SafetyFlag.FAULT)
_GOAL_NONFINITE = int(SafetyFlag.GOAL_NONFINITE)


class Unfused(Exception):
    """The fused call could not take this tick's arrays (raised before any state changed): run it staged."""


def unsupported(ctrl: Controller) -> str:
    """Why the fused call cannot run this controller's ticks (``""``: it can).

    Not fused: the ``ideal`` impedance mode (solves that may fail), the flange-steering baseline and the
    nullspace-first split (both put Python between the avoidance and the torque).
    """
    if ctrl.params.mode != "pd_gravity":
        return f"impedance mode {ctrl.params.mode!r}"
    if ctrl.steering is not None:
        return "the flange-steering baseline"
    if ctrl.split is not None:
        return f"obstacle split {ctrl.params.obstacle_split!r}"
    return ""


class FusedTick:
    """The fused kernel's arguments for one controller, and the tick that calls it.

    The kernel works on the stages' own state (the impedance's hysteresis memory, the nullspace basis, the soft
    limits' torques, the safety layer's last command, the DMPs' state vectors), so the staged and the fused
    path can take turns on one controller.

    Args:
        ctrl: The controller whose stages the kernel composes.
    """

    def __init__(self, ctrl: Controller) -> None:
        robot = ctrl.robot
        self._ctrl = ctrl
        self._views = F.layout(robot.dof)
        self._size = max(b for _, b in self._views.values())
        field = ctrl.avoidance
        # without avoidance the kernel skips the field's call but still types its arguments: an idle field
        self._field = field if field is not None else AvoidanceField(AvoidanceParams(), robot.velocity_limit)
        self._use_avoidance = field is not None
        self._seen: Obstacles | None = None
        self._rows: tuple[Any, ...] = ()
        if self._field._C != robot.capsule_radius.shape[0] or not self._use_avoidance:
            self._prepare(Obstacles())  # sets the field up for the robot's capsules
        else:  # a copied controller's field: keep its normal memory (the first tick prepares its observation)
            self._prev = self._field._work.prev_normals
            self._scratch = self._field._work.sphere_scratch
        self._arena, self._table, views = build_arena(ctrl, self._field, self._use_avoidance, self._size)
        #: Ticks the fused call ran (the others held or ran staged).
        self.ticks = 0
        # The kernel writes one output buffer; the records of a tick are read-only views of it, made once
        # (``reuse_outputs``: valid until the next step) or of a copy per tick (the default: records keep).
        self.reuse_outputs = bool(ctrl.reuse_outputs)
        self._out = views[F.E_OUT]
        a, b = self._views["tau_cmd"]
        self._tau_cmd_rw = self._out[a:b]  # the safety layer's rate-limit reference (kernels take writable arrays)
        self._tau_sum = self._out[slice(*self._views["tau_sum"])]
        self._g = self._out[slice(*self._views["g"])]  # the tick's g (the hold's gravity: kernels take it writable)
        self._records = self._records_of(self._out.view())
        w = self._field._work
        self._work = (w.dm_dq, w.dq_obs, w.v_obs, w.capsule_min)
        self._work_views = tuple(_readonly(x.view()) for x in self._work)
        self._goal_dmp: Any = None  # the DMP whose fixed goal self._goal copies (_fixed_goal)
        # reuse_outputs: the records handed out last tick (written in place from the next tick on)
        self._reused: tuple[ControlOutput, Reference] | None = None
        self._signal_record: AvoidanceSignal | None = None
        # the closest pair's description, kept while the pair and the observation stay (AvoidanceField._closest)
        self._closest: tuple[int, str, int] = _NO_PAIR
        self._closest_column = -1.0
        self._closest_of: Obstacles | None = None
        self._goal_key: list[float] = []
        self._goal = _ZERO3

    def _records_of(self, buf: FloatArray) -> tuple[FloatArray, ...]:
        """Read-only views of ``buf``: tau_cmd, tau_task, tau_null, e_p, e_o, p, Q, de_p, then y, dy, ddy, Q_d, w_d,
        dw_d of the reference tracked this tick, then g."""
        buf.flags.writeable = False  # its slices are read-only too
        v = {name: buf[a:b] for name, (a, b) in self._views.items()}
        e, r = v["e"], v["ref"]
        return (
            v["tau_cmd"], v["tau_task"], v["tau_null"], e[:3], e[3:], v["p"], v["Q"], v["de_p"],
            r[0:3], r[3:6], r[6:9], r[9:13], r[13:16], r[16:19], v["g"],
        )  # fmt: skip

    def _prepare(self, obstacles: Obstacles) -> None:
        """The avoidance arguments for a new observation (kept while the same ``Obstacles`` comes again).

        Raises:
            ShapeError: box arrays of mismatched shapes (an unvalidated ``Obstacles.trusted``).
        """
        capsules = self._ctrl.robot.capsule_radius.shape[0]
        self._rows = self._field.kernel_tuples(obstacles, capsules)[0]
        self._prev = self._field._work.prev_normals  # the normal memory: resized when the column count changed
        self._scratch = self._field._work.sphere_scratch  # resized when the sphere count changed
        # boxes are packed into a buffer per call: an estimate's boxes move in place, so pack them every tick
        self._seen = obstacles if obstacles.box_centers.shape[0] == 0 else None

    def step(self, verdict: StateVerdict, flags: int, view: ObstacleView, pause: bool, arrived: bool) -> ControlOutput:
        """The tick after the state check and the obstacle stage (:meth:`Controller.step`), fused.

        Raises:
            Unfused: arrays the avoidance or the kernel cannot take (an unvalidated ``Obstacles.trusted``), raised
                before any state changed: the controller runs the tick staged, which rejects the observation.
        """
        ctrl = self._ctrl
        state = verdict.state
        assert state is not None
        t, q, dq = state.t, state.q, state.dq
        robot = ctrl.robot
        obstacles = view.obstacles
        if obstacles is not self._seen and self._use_avoidance:
            try:
                self._prepare(obstacles)
            except Exception as exc:  # mismatched box arrays
                raise Unfused from exc
        index = ctrl.index
        dmp = ctrl.dmps[index]
        st = dmp._st
        goal_reason = ""
        if callable(ctrl.goals[index]):
            goal, goal_p, dgoal_p, goal_reason = ctrl._goal_now(t)
        else:
            goal, goal_p, dgoal_p = self._fixed_goal(dmp, st), None, None
        dt = ctrl._dmp_dt(t, commit=False)
        time_scale, phase = st.item(DK.TAU), st.item(DK.X)
        gflags = 0
        if goal_p is not None:
            gflags = DK.HAS_GOAL | (DK.HAS_DGOAL if dgoal_p is not None else 0)
        stepping = not (pause or goal_reason)
        safety = ctrl.safety
        last = safety.last_tau
        M, g = robot.mass_and_gravity_in_place(q)  # Pinocchio's buffers: the kernel copies g into its outputs
        out = self._out
        try:
            bits = F.fused_tick_packed(
                q, dq, M, g, self._arena, self._table, self._prev, self._scratch, self._rows, st, dmp._cfg, dmp._mw,
                _ZERO3 if goal_p is None else goal_p, _ZERO3 if dgoal_p is None else dgoal_p,
                self._tau_cmd_rw if last is None else last, last is not None, stepping, dt, gflags,
            )  # fmt: skip
        except Exception as exc:  # numba rejects argument types before it runs anything
            raise Unfused from exc
        ctrl._t_dmp = t
        ctrl._g_hold = self._g
        self.ticks += 1
        records = self._records if self.reuse_outputs else self._records_of(out.copy())
        tau_cmd, tau_task, tau_null, e_p, e_o, p, Q, _de_p, y, dy, ddy, Q_d, w_d, dw_d, g_out = records
        # Torque shaping's outcome (§7.2).
        if bits & F.TORQUE_NONFINITE:
            shaped = safety.limit(self._tau_sum.copy())  # latches and shapes the hold, as the staged path
            tau_cmd, flags = shaped.tau, flags | shaped.flags
        else:
            safety.last_tau = self._tau_cmd_rw  # the next tick's rate-limit reference
            flags |= (_CLIPPED if bits & F.CLIPPED else 0) | (_RATE if bits & F.RATE_LIMITED else 0)
        # The avoidance signal (eqs. 6, 11-14).
        signal = None
        if self._use_avoidance:
            signal = self._signal(out, obstacles)
            if signal.dropped:
                flags |= _DROPPED
            if bits & F.AVOID_NONFINITE:
                flags |= ctrl._reject(t, "non-finite avoidance signal", arrived) | _PAUSED
                signal = None
        flags |= view.flags
        if goal_reason:
            flags |= _GOAL_NONFINITE | safety.latch(goal_reason)
        # The DMP step (eqs. 1-4, 15, with the own-torque discount of §3.9) the kernel made: its bookkeeping.
        if bits & F.STEPPED:
            flags |= ctrl._stepped(t, p, goal, bits >> F.DMP_SHIFT, dt)
        column = int(out.item(F.S_COLUMN))
        reused = self._reused
        if self.reuse_outputs and reused is not None:  # the records of the last tick, their fields written anew
            output, ref = reused
            _set_ref_scalars(ref, time_scale, phase)
            _set_output(output, t, tau_cmd, g_out, signal, flags, index, column, goal, ctrl.obstacles_rejected)
            return output
        ref = _make_reference(y, dy, ddy, Q_d, w_d, dw_d, time_scale, phase)
        output = _make_output(
            t, tau_cmd, g_out, tau_task, tau_null, e_p, e_o, p, Q, ref, signal, flags, index, column, goal,
            ctrl.obstacles_rejected,
        )  # fmt: skip
        if self.reuse_outputs:
            self._reused = (output, ref)
        return output

    def _signal(self, out: FloatArray, obstacles: Obstacles) -> AvoidanceSignal:
        """The avoidance signal of the tick (the field's buffers: views with ``reuse_outputs``, else copies)."""
        if self.reuse_outputs:
            dm_dq, dq_obs, v_obs, capsule_min = self._work_views
        else:
            dm_dq, dq_obs, v_obs, capsule_min = (x.copy() for x in self._work)
        m, d_min, bi, bj, printed, sat, contact, dropped, dm_dt = out[: F.S_DMDT + 1].tolist()
        closest = self._closest
        if bi != closest[0] or bj != self._closest_column or obstacles is not self._closest_of:
            closest = self._field._closest(int(bi), int(bj), obstacles) if bi >= 0.0 else _NO_PAIR
            self._closest, self._closest_column, self._closest_of = closest, bj, obstacles
        signal = self._signal_record
        if self.reuse_outputs and signal is not None:
            _set_signal(signal, m, d_min, closest, int(dropped), printed, contact != 0.0, sat != 0.0, dm_dt)
            return signal
        signal = _make_signal(
            m, dm_dq, dq_obs, v_obs, d_min, closest, capsule_min, int(dropped), printed, contact != 0.0, sat != 0.0,
            dm_dt,
        )  # fmt: skip
        if self.reuse_outputs:
            self._signal_record = signal
        return signal

    def _fixed_goal(self, dmp: Any, st: FloatArray) -> FloatArray:
        """The goal of a fixed-goal movement for the outputs: one read-only copy while it stays the same (a reset or a
        moving goal's step writes the DMP's state, so the value is compared, not only the DMP)."""
        key = st[DK.G : DK.G + 3].tolist()
        if dmp is not self._goal_dmp or key != self._goal_key:
            self._goal = _readonly(st[DK.G : DK.G + 3].copy())
            self._goal_dmp, self._goal_key = dmp, key
        return self._goal


_make_output = slot_constructor(ControlOutput)
_make_reference = slot_constructor(Reference)
_make_signal = slot_constructor(AvoidanceSignal)
# reuse_outputs: what changes between ticks (the array fields are views of the output buffer, apart from these)
_OUTPUT_PER_TICK = ("t", "tau_cmd", "tau_gravity", "avoidance", "flags", "dmp_index", "nullspace_column", "goal")
_set_output = slot_setter(ControlOutput, (*_OUTPUT_PER_TICK, "obstacles_rejected"))
_set_ref_scalars = slot_setter(Reference, ("time_scale", "x"))
_set_signal = slot_setter(
    AvoidanceSignal, ("m", "d_min", "closest", "dropped", "denominator_min", "contact", "saturated", "dm_dt")
)


def _readonly(a: FloatArray) -> FloatArray:
    a.flags.writeable = False
    return a
