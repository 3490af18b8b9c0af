"""A fake robot driver that injects communication faults, to test the safety layer's latch."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from pliant._types import FloatArray
from pliant.control.state import RobotInterface, RobotState
from pliant.errors import ConfigError

FAULTS = ("lost", "repeat", "nan_q", "nan_dq", "inf_q", "nan_t")


class FaultInjectingDriver:
    """Wraps a :class:`RobotInterface` and corrupts what ``read`` returns on chosen cycles.

    Args:
        inner: The real (or simulated) robot.
        faults: Cycle index (0-based count of ``read`` calls) -> fault name, one of ``FAULTS``:
            ``"lost"`` (``None``: packet lost), ``"repeat"`` (the previous packet again, same time stamp),
            ``"nan_q"``, ``"nan_dq"``, ``"inf_q"``, ``"nan_t"`` (corrupted fields).
    """

    def __init__(self, inner: RobotInterface, faults: Mapping[int, str]) -> None:
        bad = {k: v for k, v in faults.items() if v not in FAULTS}
        if bad:
            raise ConfigError(f"faults: expected names in {FAULTS}, got {bad}")
        self.inner = inner
        self.faults = dict(faults)
        self.cycle = 0
        self._last: RobotState | None = None
        self.sent: list[FloatArray] = []

    def read(self) -> RobotState | None:
        state = self.inner.read()
        fault = self.faults.get(self.cycle)
        self.cycle += 1
        if fault is None or state is None:
            self._last = state
            return state
        if fault == "lost":
            return None
        if fault == "repeat":
            return self._last if self._last is not None else state
        if fault == "nan_t":
            return replace(state, t=float("nan"))
        q, dq = state.q.copy(), state.dq.copy()
        if fault == "nan_q":
            q[0] = np.nan
        elif fault == "inf_q":
            q[-1] = np.inf
        else:
            dq[2] = np.nan
        return replace(state, q=q, dq=dq)

    def send(self, tau: FloatArray) -> None:
        self.sent.append(np.array(tau))
        self.inner.send(tau)
