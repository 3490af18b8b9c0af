"""What every scenario report shares: the safety and accuracy numbers computed from a run log."""

from __future__ import annotations

from typing import Any

import numpy as np

from pliant.body.iso15066 import BodyRegion, limits
from pliant.sim.log import RunLog


def final_goal_error(log: RunLog) -> float:
    """Flange distance to the last movement's goal at the end of the run [m]."""
    return float(np.linalg.norm(log["p"][-1] - np.asarray(log.meta["final_goal"])))


def goal_error_at(log: RunLog, t: float) -> float:
    """Flange distance to the final goal at time ``t`` [s] (last tick before t)."""
    i = max(int(np.searchsorted(log["t"], t)) - 1, 0)
    return float(np.linalg.norm(log["p"][i] - np.asarray(log.meta["final_goal"])))


def obstacle_clearance(log: RunLog, names: list[str] | None = None) -> dict[str, float]:
    """True minimum capsule distance per obstacle over the run [m] (all obstacles, or ``names``)."""
    oc = log["obstacle_clearance"]
    out = {}
    for i, name in enumerate(log.meta["obstacle_names"]):
        if names is None or name in names:
            out[name] = float(np.nanmin(oc[:, i])) if oc.shape[0] else float("nan")
    return out


def perceived_clearance(log: RunLog) -> float:
    """True minimum distance to any obstacle the perception sees [m] (+inf if none)."""
    det = np.asarray(log.meta["obstacle_detected"], dtype=bool)
    oc = log["obstacle_clearance"]
    if not det.any():
        return float("inf")
    return float(np.nanmin(oc[:, det]))


def contact_report(log: RunLog, threshold: float = 1.0, settle: float = 0.5) -> dict[str, dict[str, Any]]:
    """Peak and steady contact force per physical body against its ISO/TS 15066 limits.

    Steady force: per contact episode (force > ``threshold``), the median after its first ``settle`` seconds;
    the largest over episodes. Peak: the maximum force (the transient contact).
    """
    out: dict[str, dict[str, Any]] = {}
    t = log["t"]
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1e-3
    forces = log["contact_force"]
    for j, (name, region) in enumerate(zip(log.meta["contact_bodies"], log.meta["contact_regions"], strict=True)):
        f = forces[:, j]
        on = f > threshold
        steady = 0.0
        edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
        for start, end in zip(edges[::2], edges[1::2], strict=True):
            skip = start + round(settle / dt)
            if skip < end:
                steady = max(steady, float(np.median(f[skip:end])))
        quasi, transient = limits(BodyRegion.parse(region))
        out[name] = {
            "region": region,
            "contact_time_s": float(on.sum() * dt),
            "peak_N": float(f.max()) if f.size else 0.0,
            "steady_N": steady,
            "quasi_static_limit_N": quasi,
            "transient_limit_N": transient,
        }
    return out


def base_report(log: RunLog) -> dict[str, Any]:
    """Numbers every scenario reports."""
    ts = log["time_scale"] / np.asarray(log.meta["tau0"])[log["dmp_index"].astype(int)]
    q = log["q"]
    from pliant.robot.description import RobotDescription

    desc = RobotDescription.load()
    margin = np.minimum(q - desc.position_lower, desc.position_upper - q).min(axis=0)
    return {
        "scenario": log.meta.get("scenario"),
        "duration_s": float(log["t"][-1]) if log.length else 0.0,
        "real_time_factor": float(log.meta.get("real_time_factor", float("nan"))),
        "mujoco_warnings": log.meta.get("warnings", {}),
        "nan_in_torque": bool(not np.all(np.isfinite(log["tau_cmd"]))),
        "final_goal_error_m": final_goal_error(log),
        "min_true_clearance_m": float(np.nanmin(log["true_clearance"])) if log["true_clearance"].size else None,
        "obstacle_clearance_m": obstacle_clearance(log),
        "max_time_scale_ratio": float(np.nanmax(ts)),
        "max_tracking_error_m": float(np.nanmax(np.linalg.norm(log["e_p"], axis=1))),
        "min_joint_limit_margin_rad": [float(x) for x in margin],
        "max_torque_ratio": float(np.nanmax(np.abs(log["tau_cmd"]) / desc.effort_limit)),
        "contact": contact_report(log) if log["contact_force"].shape[1] else {},
    }
