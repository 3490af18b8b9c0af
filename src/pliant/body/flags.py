"""Safety flag bits: stored with every control tick in a run log, so they live on the ground floor."""

from __future__ import annotations

from enum import IntFlag


class SafetyFlag(IntFlag):
    """Bit flags reported with every control output (and stored in the log's ``flags`` channel)."""

    NONE = 0
    STATE_NONFINITE = 1
    PACKET_LOST = 2
    TIMESTAMP_STALE = 4
    OBSTACLES_DROPPED = 8
    OBSTACLES_STALE = 16
    DMP_PAUSED = 32
    TORQUE_CLIPPED = 64
    RATE_LIMITED = 128
    TORQUE_NONFINITE = 256
    FAULT = 512
    STATE_IMPLAUSIBLE = 1024
    GOAL_NONFINITE = 2048
