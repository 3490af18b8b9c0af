"""What a run log must say about its robot and its DMPs: joint limits, τ0, c_sig and the control period.

The closed loop stores them in every log (``meta["robot_limits"]`` and ``meta["dmp_timing"]``), so a
report computed from a saved log never falls back on the shipped robot or on Table I defaults. A log
without them raises :class:`~pliant.errors.ConfigError` that says which key is missing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pliant._types import FloatArray
from pliant.errors import ConfigError
from pliant.sim.log import RunLog

ROBOT_LIMIT_KEYS = ("q_lower", "q_upper", "dq_max", "tau_max")
DMP_TIMING_KEYS = ("tau0", "c_sig", "control_dt")


@dataclass(frozen=True)
class RobotLimits:
    """Joint limits of the robot that made the log (docs/algorithm.md §2).

    Attributes:
        q_lower: Position lower limits [rad], (n,).
        q_upper: Position upper limits [rad], (n,).
        dq_max: Velocity limits [rad/s], (n,).
        tau_max: Effort limits [Nm], (n,).
    """

    q_lower: FloatArray
    q_upper: FloatArray
    dq_max: FloatArray
    tau_max: FloatArray


@dataclass(frozen=True)
class DmpTiming:
    """Time scaling of the log's DMPs (docs/algorithm.md §3, paper eq. 4).

    Attributes:
        tau0: Nominal time scaling τ0 of each movement of the task [s], (M,).
        c_sig: Sigmoid centre c_sig [m].
        control_dt: Control period [s].
    """

    tau0: FloatArray
    c_sig: float
    control_dt: float


def _section(log: RunLog, key: str, fields: tuple[str, ...]) -> dict[str, Any]:
    value = log.meta.get(key)
    if not isinstance(value, dict):
        raise ConfigError(f"log meta[{key!r}]: expected a mapping with {list(fields)}, got {value!r}")
    missing = [f for f in fields if f not in value]
    if missing:
        raise ConfigError(f"log meta[{key!r}]: missing {missing}; expected the keys {list(fields)}")
    return value


def robot_limits(log: RunLog) -> RobotLimits:
    """The joint limits stored in ``log.meta["robot_limits"]``. Raises ConfigError when absent or malformed."""
    raw = _section(log, "robot_limits", ROBOT_LIMIT_KEYS)
    arrays = [np.asarray(raw[k], dtype=float) for k in ROBOT_LIMIT_KEYS]
    n = arrays[0].shape
    if len(n) != 1 or any(a.shape != n for a in arrays):
        shapes = {k: a.shape for k, a in zip(ROBOT_LIMIT_KEYS, arrays, strict=True)}
        raise ConfigError(f"log meta['robot_limits']: expected equal-length vectors, got shapes {shapes}")
    return RobotLimits(*arrays)


def dmp_timing(log: RunLog) -> DmpTiming:
    """τ0 per movement, c_sig and the control period from ``log.meta["dmp_timing"]`` (ConfigError if absent)."""
    raw = _section(log, "dmp_timing", DMP_TIMING_KEYS)
    tau0 = np.atleast_1d(np.asarray(raw["tau0"], dtype=float))
    c_sig, dt = float(raw["c_sig"]), float(raw["control_dt"])
    if tau0.ndim != 1 or tau0.size == 0 or not np.all(tau0 > 0) or not (math.isfinite(c_sig) and dt > 0):
        raise ConfigError(f"log meta['dmp_timing']: expected tau0 > 0 per movement, finite c_sig, dt > 0, got {raw!r}")
    return DmpTiming(tau0, c_sig, dt)


def time_scale_ratio(log: RunLog) -> FloatArray:
    """τ/τ0 per tick (T,), with τ0 of the movement that ran (channel ``dmp_index``)."""
    tau0 = dmp_timing(log).tau0
    idx = np.clip(np.nan_to_num(log["dmp_index"]).astype(int), 0, tau0.size - 1)
    return np.asarray(log["time_scale"] / tau0[idx], dtype=float)
