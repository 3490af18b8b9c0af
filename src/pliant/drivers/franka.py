"""A Franka robot (FR3, Panda) as a :class:`~pliant.control.state.RobotInterface`, over libfranka's Python bindings.

``pylibfranka`` (the optional extra ``pip install "pliant[franka]"``) talks the robot's own protocol: a TCP
session and a 1 kHz UDP stream of states and torque commands. Its active-control API is one blocking
``readOnce()`` per cycle and one ``writeOnce(Torques)`` after it; :class:`FrankaDriver` maps them onto
``read()`` and ``send(tau)``. What the driver guarantees (docs/driver.md):

- **Gravity.** libfranka adds gravity compensation itself, while pliant's controller commands the full torque
  ``tau = g(q) + J^T F + tau_null`` (impedance mode ``pd_gravity``). The driver sends ``tau - g(q)``, with ``g`` from
  pliant's own model at the ``q`` it read this cycle (the controller's ``tau_gravity``, or one model update).
  franka-sim reports zero gravity and compensates its own gravity, exactly as the robot does: the same rule holds.
- **Never a bad command.** Before every ``writeOnce`` the command is checked: a non-finite value, or one beyond the
  joint torque limits after removing gravity, latches the fault and is replaced by the hold. Every command is also
  rate limited: within ``rate_band`` (0.9 Nm) of each of the last ``rate_window`` (4) commands, so that even after
  three lost or late cycles the robot's 1000 Nm/s check holds (libfranka does not limit in ``writeOnce``).
- **Latch.** A libfranka exception (a reflex: ``ControlException``; ``CommandException``, ``NetworkException``, ...),
  a robot in ``Reflex`` mode, or a bad command latches the driver and the controller's safety layer (``safety``,
  ``on_fault``). A robot that dies or hangs is seen only when ``readOnce`` gives up: libfranka's UDP timeout, 1 s
  (pylibfranka holds the GIL while it waits, so no thread of this process can watch the clock meanwhile; the robot
  itself stops after 20 lost cycles). While latched the driver sends only the hold, ``-hold_damping * dq`` (the robot
  keeps compensating gravity), and nothing resumes until :meth:`FrankaDriver.reset`.
- **Scheduling.** As root, ``pylibfranka.Robot()`` switches the calling thread to SCHED_FIFO 99 even with
  ``RealtimeConfig.kIgnore``; the driver switches it back to SCHED_OTHER (``realtime=0``, the default), so a busy
  loop cannot starve the machine.
- **No garbage collection in a motion.** The cyclic collector is paused from :meth:`FrankaDriver.start` to the end
  of the motion (a full collection in a large process stalled the loop > 20 ms: the communication reflex).
- **Time.** ``RobotState.t`` is the robot clock (libfranka's message time, 1 ms per message), so a controller timed
  by it stays consistent when the loop runs slower than real time.
"""

from __future__ import annotations

import gc
import math
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from pliant._types import FloatArray
from pliant.control.safety import SafetyLayer
from pliant.control.state import RobotState
from pliant.drivers._command import OK, OVER_LIMIT, band_limit, check_command
from pliant.drivers.libfranka import DriverStats, drop_realtime, import_pylibfranka, probe

__all__ = ["DriverStats", "FrankaDriver", "drop_realtime", "import_pylibfranka", "probe"]
from pliant.errors import ConfigError
from pliant.robot.model import RobotModel


class FrankaDriver:
    """Torque control of a Franka robot at ``host`` through libfranka (see the module docstring for the rules).

    Args:
        host: The robot's (or franka-sim's) address.
        model: pliant's model of the same robot: it gives ``g(q)`` [Nm] (when :meth:`send` is not given the
            controller's), the torque limits of the check, and the flange pose (:meth:`flange_pose`).
        safety: The controller's safety layer: latched with the driver (:meth:`SafetyLayer.latch`) and reset by
            :meth:`reset`.
        on_fault: Also called with the reason when the driver latches.
        hold_damping: Joint damping of the hold [Nms/rad].
        rate_band: Largest difference [Nm] between a command and each of the last ``rate_window`` sent (per joint):
            at most ``rate_band`` per 1 ms cycle (libfranka's limit is 1 Nm), ``rate_band / rate_window`` sustained.
        realtime: 0: run the calling thread at SCHED_OTHER; ``k > 0``: at SCHED_FIFO priority ``k`` (root; below
            the server's or the robot's communication threads). franka-sim's strict 1 ms answer window needs it on
            a loaded machine (docs/decisions.md).
    """

    def __init__(
        self,
        host: str,
        model: RobotModel,
        *,
        safety: SafetyLayer | None = None,
        on_fault: Callable[[str], object] | None = None,
        hold_damping: float = 5.0,
        rate_band: float = 0.9,
        rate_window: int = 4,
        realtime: int = 0,
    ) -> None:
        if not (isinstance(host, str) and host.strip()):
            raise ConfigError(f"host: expected a robot address, got {host!r}")
        self.plf = import_pylibfranka()
        self.host = host
        self.model = model
        self.tau_max = np.asarray(model.effort_limit, dtype=float)
        self.safety = safety
        self.on_fault = on_fault
        self.hold_damping = float(hold_damping)
        self.rate_band = float(rate_band)
        n = self.tau_max.shape[0]
        self._recent = np.zeros((max(1, int(rate_window)), n))  # a ring of the last commands sent
        self._n_sent = 0
        self._cmd = np.zeros(n)
        if not (isinstance(realtime, int) and 0 <= realtime <= 99):
            raise ConfigError(f"realtime: expected a SCHED_FIFO priority 0..99 (0: none), got {realtime!r}")
        self.realtime = realtime
        self.robot: Any = None
        self.control: Any = None  # the active torque motion, or None
        self.franka_state: Any = None  # the last pylibfranka RobotState
        self.state: RobotState | None = None
        self.fault = False
        self.fault_reason = ""
        self.stats = DriverStats()
        self._last_sent = np.zeros(self.tau_max.shape[0])
        self._last_id = -1
        self._g = np.zeros(self.tau_max.shape[0])
        self._g_fresh = False
        self._gc_paused = False

    # -- session ---------------------------------------------------------------------------------
    def connect(self) -> RobotState:
        """Connect and read one state (outside any motion). Raises ConfigError naming the host when it fails."""
        plf = self.plf
        try:
            self.robot = plf.Robot(self.host, plf.RealtimeConfig.kIgnore)
            self._restore_policy()
            raw = self.robot.read_once()
        except Exception as exc:  # NetworkException and friends: say which robot
            self._restore_policy()
            self.robot = None
            raise ConfigError(f"robot at {self.host!r}: expected a Franka robot or franka-sim, got {exc}") from None
        state = self._convert(raw)
        return state

    def start(self) -> None:
        """Start a torque motion (the next :meth:`read` reads inside it). No-op while running or latched."""
        if self.robot is None:
            raise ConfigError("FrankaDriver.start: call connect() first")
        if self.control is not None or self.fault:
            return
        try:
            self.control = self.robot.start_torque_control()
        except Exception as exc:  # a robot in Reflex, or the network
            self._latch(f"libfranka could not start torque control: {type(exc).__name__}: {exc}")
        self._restore_policy()
        if self.control is not None:
            self._pause_gc()
        self._last_sent[:] = 0.0
        self._n_sent = 0
        self._last_id = -1

    def _restore_policy(self) -> None:
        """The policy the caller asked for: libfranka's SCHED_FIFO 99 is never kept."""
        drop_realtime()
        if self.realtime:
            try:
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self.realtime))
            except PermissionError:  # not root: stay at SCHED_OTHER
                pass

    @property
    def gravity(self) -> FloatArray:
        """``g(q)`` [Nm] at the last state read, from pliant's model (computed once per state): what :meth:`send`
        subtracts unless it is given the controller's own."""
        if not self._g_fresh and self.state is not None and math.isfinite(float(self.state.q.sum())):
            self._g = self.model.update(self.state.q, np.zeros_like(self.state.q)).g.copy()
            self._g_fresh = True
        return self._g.copy()

    # -- RobotInterface --------------------------------------------------------------------------
    def read(self) -> RobotState | None:
        """The next state (blocks for the robot's next message, ~1 ms in a motion); ``None`` on a failure.

        Outside a motion (before :meth:`start`, or after a reflex aborted it) it reads the robot's state without
        commanding it. A libfranka exception latches and returns ``None``.
        """
        if self.robot is None:  # the connection is gone: do not let a caller's loop spin
            time.sleep(1e-3)
            return None
        try:
            raw = self.control.readOnce()[0] if self.control is not None else self.robot.read_once()
        except Exception as exc:  # reflexes (ControlException), a dead robot (NetworkException), ...
            self._abort(exc)
            return None
        state = self._convert(raw)
        if self.control is not None:
            self._count(raw)
        if raw.robot_mode == self.plf.RobotMode.Reflex:
            self._latch(f"robot in Reflex mode: {raw.last_motion_errors}")
        return state

    def send(self, tau: FloatArray, gravity: FloatArray | None = None) -> None:
        """Command ``tau`` [Nm] (the controller's torque, gravity included) as ``tau - g(q)``, checked and rate limited.

        ``gravity``: the ``g(q)`` [Nm] the controller added this cycle (``ControlOutput.tau_gravity``, the same model
        at the same ``q``); without it the driver computes it (:attr:`gravity`, one model update).

        Outside a motion nothing is sent. While latched, or for a command that is not finite or exceeds the joint
        torque limits after removing gravity (that latches), the hold ``-hold_damping * dq`` is sent instead.
        """
        if self.control is None:
            return
        cmd = self._cmd
        code = -1
        g = gravity if gravity is not None else self.gravity
        if g.shape != cmd.shape or g.dtype != np.float64:
            g = self.gravity
        if type(tau) is np.ndarray and tau.dtype == np.float64 and tau.shape == cmd.shape:
            code = check_command(tau, g, self.tau_max, cmd)
        if code != OK:
            what = "beyond the joint limits after removing gravity" if code == OVER_LIMIT else "non-finite or malformed"
            self._latch(f"torque command {what} (limits {self.tau_max} Nm): {tau!r}")
        if code != OK or self.fault:
            self.stats.rejected += 1
            cmd = self._hold()
        self._write(cmd, finished=False)

    # -- faults ----------------------------------------------------------------------------------
    def reset(self) -> None:
        """The explicit operator action after a fault: end the motion, libfranka's error recovery, clear the latch
        (the driver's and the safety layer's). A robot whose connection died is reconnected; :meth:`start` begins
        the next motion.

        Raises:
            ConfigError: the robot cannot be reached or its error recovery fails.
        """
        self.stop()
        if self.robot is None:
            self.connect()
        try:
            self.robot.automatic_error_recovery()
        except Exception as exc:  # libfranka's CommandException: the robot refuses
            raise ConfigError(f"robot at {self.host!r}: error recovery failed: {exc}") from None
        finally:
            self._restore_policy()
        self.fault = False
        self.fault_reason = ""
        self.stats.fault_wall = math.nan
        if self.safety is not None:
            self.safety.reset()

    def _latch(self, reason: str) -> None:
        self.stats.faults.append(reason)
        if not self.fault:
            self.fault = True
            self.fault_reason = reason
            self.stats.fault_wall = time.monotonic()
        if self.safety is not None:
            self.safety.latch(reason)
        if self.on_fault is not None:
            self.on_fault(reason)

    def _abort(self, exc: BaseException) -> None:
        """A libfranka exception: the motion is over (the robot reflexed or the connection failed)."""
        self.control = None
        self._resume_gc()
        name = type(exc).__name__
        if isinstance(exc, self.plf.NetworkException):
            self.robot = None  # the connection is gone: reset() reconnects
        self._latch(f"libfranka {name}: {exc}")

    # -- commands --------------------------------------------------------------------------------
    def _hold(self) -> FloatArray:
        """The hold torque without gravity [Nm]: joint damping of the last sound velocity (zero without one)."""
        dq = self.state.dq if self.state is not None else None
        if dq is None or not np.all(np.isfinite(dq)):
            return np.zeros_like(self._last_sent)
        return np.clip(-self.hold_damping * dq, -self.tau_max, self.tau_max)

    def _write(self, cmd: FloatArray, finished: bool) -> None:
        """Rate limit, then write: the command stays within ``rate_band`` [Nm] of each of the last ``rate_window``
        commands sent (and of the torque the robot reports applying), per joint.

        The robot (and franka-sim) checks |d tau / dt| <= 1000 Nm/s against the last command it received in time and
        holds that one through lost cycles; a command that follows a few late ones must not be their sum of steps.
        """
        ref = np.array(self.franka_state.tau_J_d) if self.franka_state is not None else self._last_sent
        n = min(self._n_sent, self._recent.shape[0])
        out = np.empty_like(cmd)
        if band_limit(cmd, self._recent, n, ref, self.rate_band, out):
            self.stats.rate_limited += 1
        torques = self.plf.Torques(out.tolist())
        torques.motion_finished = finished
        try:
            self.control.writeOnce(torques)
        except Exception as exc:  # a reflex raised on the write
            self._abort(exc)
            return
        self._last_sent = out
        self._recent[self._n_sent % self._recent.shape[0]] = out
        self._n_sent += 1

    def stop(self) -> None:
        """End the motion cleanly (Ctrl-C, the end of a task): a last hold command with ``motion_finished``, or
        ``robot.stop()`` when that fails. Idempotent; the connection stays open."""
        if self.control is not None:
            try:
                self.control.readOnce()
                self._write(self._hold(), finished=True)
            except Exception:  # the motion is already gone: stop the robot's motion outright
                try:
                    self.robot.stop()
                except Exception:  # nothing left to stop
                    pass
            self.control = None
        self._resume_gc()

    def _pause_gc(self) -> None:
        """No cyclic garbage collection inside a motion: in a process with many objects (a test session) one full
        collection took > 20 ms, 20 lost cycles, and the robot's communication reflex. Objects alive now are frozen
        (never scanned); the control loop makes no reference cycles, so nothing accumulates meanwhile."""
        if self._gc_paused:
            return
        self._gc_paused = gc.isenabled()
        gc.freeze()
        gc.disable()

    def _resume_gc(self) -> None:
        if self._gc_paused:
            gc.unfreeze()
            gc.enable()
            self._gc_paused = False

    def close(self) -> None:
        """:meth:`stop` and drop the connection."""
        self.stop()
        self.robot = None

    def __enter__(self) -> FrankaDriver:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- state -----------------------------------------------------------------------------------
    def _convert(self, raw: Any) -> RobotState:
        q = np.array(raw.q, dtype=float)
        dq = np.array(raw.dq, dtype=float)
        self.franka_state = raw
        state = RobotState(float(raw.time.to_sec()), q, dq)
        self.state = state
        self._g_fresh = False
        return state

    def _count(self, raw: Any) -> None:
        s = self.stats
        now = time.monotonic()
        if s.cycles == 0:
            s.first_wall = now
        s.cycles += 1
        s.last_wall = now
        msg = round(raw.time.to_sec() * 1000.0)
        if self._last_id >= 0 and msg > self._last_id + 1:
            s.missed += msg - self._last_id - 1
        self._last_id = msg
        s.min_success_rate = min(s.min_success_rate, float(raw.control_command_success_rate))

    def flange_pose(self) -> tuple[FloatArray, FloatArray]:
        """Flange position [m] and rotation matrix from the last measured ``q`` through pliant's model.

        (The robot's ``O_T_EE`` is the end effector; franka-sim reports it at ``link7``, 0.107 m short of the
        flange.)
        """
        if self.state is None:
            raise ConfigError("FrankaDriver.flange_pose: no state read yet")
        kin = self.model.update(self.state.q, self.state.dq)
        return kin.p.copy(), kin.R.copy()
