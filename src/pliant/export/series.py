"""The scalar time series an export carries at the control rate: clearance, τ/τ0 and the tracking error."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pliant._types import FloatArray
from pliant.analysis.log_access import channel, tau0
from pliant.errors import ConfigError
from pliant.sim.log import RunLog


@dataclass(frozen=True)
class Series:
    """One scalar signal over the log's ticks.

    Attributes:
        name: Path-like name, e.g. ``"clearance/true_min"``.
        unit: Unit of the values ("m", "-").
        values: One value per tick, shape (T,) (NaN where the log has none).
    """

    name: str
    unit: str
    values: FloatArray


def log_series(log: RunLog) -> list[Series]:
    """The export's time series of ``log``, those it can compute:

    * ``clearance/true_min`` [m]: the smallest true signed capsule-obstacle distance of the tick (over capsules);
    * ``clearance/perceived_min`` [m]: the controller's d_min (perceived obstacles, inflated);
    * ``time_scale/tau_over_tau0`` [-]: the DMP time scaling τ over its nominal τ0 (eq. 4: 1 while tracking,
      rising when the tracking error passes c_sig);
    * ``tracking/e_p`` [m]: the position tracking error ‖e_p‖.
    """
    out: list[Series] = []
    true = channel(log, "true_clearance")
    if true is not None:
        flat = true.reshape(len(true), -1)
        ok = np.isfinite(flat).any(axis=1)
        mins = np.full(len(flat), np.nan)
        mins[ok] = np.nanmin(flat[ok], axis=1)
        out.append(Series("clearance/true_min", "m", mins))
    d_min = channel(log, "d_min")
    if d_min is not None:
        out.append(Series("clearance/perceived_min", "m", d_min.reshape(-1)))
    ts = channel(log, "time_scale")
    if ts is not None:
        try:
            nominal = tau0(log)
        except ConfigError:
            nominal = None
        if nominal is not None:
            out.append(Series("time_scale/tau_over_tau0", "-", ts.reshape(-1) / nominal))
    e_p = channel(log, "e_p")
    if e_p is not None:
        out.append(Series("tracking/e_p", "m", np.linalg.norm(e_p, axis=1)))
    return out
