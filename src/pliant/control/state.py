"""What a driver reads from the robot each cycle, and the driver protocol."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from pliant._types import FloatArray


@dataclass(frozen=True, slots=True)
class RobotState:
    """One measurement of the robot.

    Attributes:
        t: Time stamp of the measurement [s].
        q: Joint positions [rad], shape (n,).
        dq: Joint velocities [rad/s], shape (n,).
        tau_ext: Measured external joint torque [Nm], shape (n,), if the robot reports it.
    """

    t: float
    q: FloatArray
    dq: FloatArray
    tau_ext: FloatArray | None = None


@runtime_checkable
class RobotInterface(Protocol):
    """A torque-controlled robot: the MuJoCo plant, a fault-injecting fake, or a real driver.

    ``read`` returns ``None`` when a packet was lost this cycle.
    """

    def read(self) -> RobotState | None: ...

    def send(self, tau: FloatArray) -> None: ...
