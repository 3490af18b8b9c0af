"""What one control tick produced: :class:`ControlOutput` (the run log is these values over time)."""

from __future__ import annotations

from dataclasses import dataclass, replace

from pliant._types import FloatArray
from pliant.avoidance.signal import AvoidanceSignal
from pliant.body.flags import SafetyFlag
from pliant.dmp.reference import Reference


@dataclass(frozen=True, slots=True)
class ControlOutput:
    """Everything one tick produced (the run log is these values over time).

    The torque and error arrays are read-only (``goal`` is the movement's goal as given: a moving goal's own
    array). With ``Controller(reuse_outputs=True)`` the fused tick hands out the same record every tick (and the same
    reference and avoidance signal), its arrays views of the controller's output buffer: all of it changes at the
    next ``step`` (the avoidance signal's arrays also at a direct ``controller.avoidance.evaluate``;
    docs/algorithm.md §1.6): keep a :meth:`copy` of an output you want to keep.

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
        obstacles_rejected: Obstacle observations rejected as a whole since the last reset (not an
            ``Obstacles``, a bad time stamp, values beyond the physical bound, or a non-finite avoidance signal).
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
    obstacles_rejected: int = 0

    @property
    def faulted(self) -> bool:
        """A fault is latched: the command is the hold (docs/algorithm.md §7.4)."""
        return bool(self.flags & SafetyFlag.FAULT)

    def copy(self) -> ControlOutput:
        """This output with its own arrays (also the reference's and the avoidance signal's): unaffected by later
        ticks."""
        ref = self.reference
        ref_copy = replace(ref, **{f: getattr(ref, f).copy() for f in ("y", "dy", "ddy", "Q_d", "w_d", "dw_d")})
        sig = self.avoidance
        sig_copy = None
        if sig is not None:
            names = ("dm_dq", "dq_obs", "v_obs", "capsule_min_distance")
            sig_copy = replace(sig, **{f: getattr(sig, f).copy() for f in names})
        arrays = ("tau_cmd", "tau_gravity", "tau_task", "tau_null", "e_p", "e_o", "p", "Q", "goal")
        return replace(self, reference=ref_copy, avoidance=sig_copy, **{f: getattr(self, f).copy() for f in arrays})
