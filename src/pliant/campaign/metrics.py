"""One results row from a finished trial: clearance, collisions, contact forces, task success, timing, motion.

Every number comes from the run's log and report (pliant.analysis), judged by the *true* distances:

- ``min_clearance``: smallest true capsule distance to the perceived (crossing) obstacles [m]; ``collision``: it is
  below 0 (the robot's cover and an obstacle overlapped);
- ``peak_force``, ``steady_force``: contact with the undetected body [N] (analysis.contact: peak over the run,
  steady = median over an episode's quasi-static part), with the region's ISO/TS 15066 limits and their ratios;
- ``success``: the settled flange distance to the goal is within the tolerance (``checks.goal_tolerance``, 1 cm) and
  no fault latched; ``completion_time``: the first time from which the flange stays within the tolerance [s];
- ``path_deviation``: largest distance of the flange from the nominal (demonstrated) path [m]; ``max_flange_speed``
  [m/s]; ``pause_time``: time with τ/τ0 ≥ 10, the DMP effectively stopped [s]; ``faults``: ticks with a latched
  fault.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from pliant.analysis.run_meta import time_scale_ratio
from pliant.body.flags import SafetyFlag
from pliant.campaign.trials import NominalPath
from pliant.sim.log import RunLog

#: τ/τ0 from which the DMP counts as paused [-] (S3's "stopped" threshold).
PAUSED_RATIO = 10.0


def _completion_time(log: RunLog, tolerance: float) -> float:
    err = np.linalg.norm(log["p"] - log["goal"], axis=1)
    outside = np.flatnonzero(~(err <= tolerance))
    if outside.size == 0:
        return float(log["t"][0])
    if outside[-1] == log.length - 1:
        return math.nan  # not there at the end
    return float(log["t"][outside[-1] + 1])


def _contact(report: dict[str, Any]) -> dict[str, float]:
    """The undetected body's contact numbers (NaN without one; the largest if there are several)."""
    out = {
        "peak_force": math.nan,
        "steady_force": math.nan,
        "transient_limit": math.nan,
        "quasi_static_limit": math.nan,
        "peak_force_ratio": math.nan,
        "steady_force_ratio": math.nan,
        "contact_time": math.nan,
    }
    for c in (report.get("contact") or {}).values():
        if not math.isnan(out["peak_force"]) and c["peak_N"] <= out["peak_force"]:
            continue
        tr, qs = c.get("transient_limit_N"), c.get("quasi_static_limit_N")
        out |= {
            "peak_force": float(c["peak_N"]),
            "steady_force": float(c["steady_N"]),
            "transient_limit": math.nan if tr is None else float(tr),
            "quasi_static_limit": math.nan if qs is None else float(qs),
            "contact_time": float(c.get("contact_time_s") or 0.0),
        }
        out["peak_force_ratio"] = out["peak_force"] / out["transient_limit"]
        out["steady_force_ratio"] = out["steady_force"] / out["quasi_static_limit"]
    return out


def trial_metrics(log: RunLog, report: dict[str, Any], path: NominalPath, goal_tolerance: float) -> dict[str, Any]:
    """The results columns of one run (see the module docstring)."""
    detected = np.asarray(log.meta.get("obstacle_detected", []), dtype=bool)
    clearance = math.inf
    if detected.any() and "obstacle_clearance" in log.channels:
        col = log["obstacle_clearance"][:, detected]
        if np.isfinite(col).any():
            clearance = float(np.nanmin(col))
    p = log["p"]
    dt = float(np.median(np.diff(log["t"]))) if log.length > 1 else math.nan
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / dt if log.length > 1 else np.zeros(1)
    deviation, _ = cKDTree(path.p).query(p[np.isfinite(p).all(axis=1)])
    flags = np.nan_to_num(log["flags"]).astype(np.int64)
    faults = int(np.count_nonzero(flags & int(SafetyFlag.FAULT)))
    goal_error = report.get("final_goal_error_m")
    goal_error = math.nan if goal_error is None else float(goal_error)
    return {
        "min_clearance": clearance,
        "collision": bool(clearance < 0.0),
        **_contact(report),
        "success": bool(goal_error <= goal_tolerance and faults == 0),
        "goal_error": goal_error,
        "completion_time": _completion_time(log, goal_tolerance),
        "path_deviation": float(np.max(deviation)) if deviation.size else math.nan,
        "max_flange_speed": float(np.nanmax(speed)),
        "pause_time": float(np.count_nonzero(time_scale_ratio(log) >= PAUSED_RATIO) * dt),
        "faults": faults,
        "mujoco_warnings": int(sum((report.get("mujoco_warnings") or {}).values())),
    }
