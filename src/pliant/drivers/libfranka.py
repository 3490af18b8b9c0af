"""libfranka glue shared by the driver and the simulator launcher: the optional import, the thread's scheduling
policy, a readiness probe, and the driver's counters."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

from pliant.errors import ConfigError


def import_pylibfranka() -> Any:
    """The ``pylibfranka`` module. Raises ConfigError (with the install line) when it is not installed."""
    try:
        import pylibfranka
    except ImportError as exc:
        raise ConfigError(f'pylibfranka: expected it installed (pip install "pliant[franka]"), got {exc}') from None
    return pylibfranka


def drop_realtime() -> None:
    """Put the calling thread back on SCHED_OTHER (pylibfranka sets SCHED_FIFO 99 when it may)."""
    if hasattr(os, "sched_setscheduler") and os.sched_getscheduler(0) != os.SCHED_OTHER:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))


def probe(host: str) -> bool:
    """True when a robot (or franka-sim) at ``host`` answers with a state now; never raises."""
    try:
        plf = import_pylibfranka()
        robot = plf.Robot(host, plf.RealtimeConfig.kIgnore)
        drop_realtime()
        robot.read_once()
        return True
    except Exception:  # any failure to connect or read means "not (yet) there"
        drop_realtime()
        return False


@dataclass
class DriverStats:
    """What the driver saw (counters over the driver's life).

    Attributes:
        cycles: States read inside a torque motion.
        missed: Robot messages skipped between consecutive states (message-id gaps).
        min_success_rate: Lowest ``control_command_success_rate`` the robot reported in a motion [-].
        rejected: Commands replaced by the hold (non-finite, over the limit, or sent while latched).
        rate_limited: Commands whose rate was limited.
        faults: Every latch reason, in order (the first one is :attr:`FrankaDriver.fault_reason`).
        first_wall: Wall time [s] of the first state in a motion; last_wall: of the latest state.
        fault_wall: Wall time [s] (``time.monotonic``) of the first latch, NaN if none.
    """

    cycles: int = 0
    missed: int = 0
    min_success_rate: float = 1.0
    rejected: int = 0
    rate_limited: int = 0
    faults: list[str] = field(default_factory=list)
    first_wall: float = math.nan
    last_wall: float = math.nan
    fault_wall: float = math.nan

    @property
    def rate_hz(self) -> float:
        """Delivered cycle rate [Hz]: states per second of wall time."""
        span = self.last_wall - self.first_wall
        return (self.cycles - 1) / span if self.cycles > 1 and span > 0 else math.nan
