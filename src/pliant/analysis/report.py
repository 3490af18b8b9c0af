"""The numbers of a scenario report, computed from a :class:`~pliant.sim.log.RunLog` alone.

Robot limits, τ0 and c_sig come from the log (:mod:`pliant.analysis.run_meta`), contact forces from
:mod:`pliant.analysis.contact`. The scenario modules only compare these numbers with their thresholds.

Definitions (docs/algorithm.md §8):

* **Settled error**: the *maximum* of ‖p − g(t)‖ over the last ``settle_window`` seconds of a movement
  (or of the run), never the value at one instant; ``g(t)`` is the logged goal of the movement (moving
  for a conveyor slot, eq. 15).
* **Perceived clearance**: the true distance (MuJoCo capsule positions) from the robot to every obstacle
  the perception reports: the detected spheres and the workbench plane.
* **Deviation while avoiding**: time-aligned ‖p(t) − p_free(t)‖ against the obstacle-free run over the
  ticks at which a perceived sphere is inside the avoidance influence distance.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from pliant._types import FloatArray
from pliant.analysis.contact import contact_forces
from pliant.analysis.metrics import joint_margins
from pliant.analysis.run_meta import time_scale_ratio
from pliant.errors import ConfigError
from pliant.sim.log import RunLog


def goal_track(log: RunLog) -> FloatArray:
    """The goal per tick (T, 3) [m]: the logged ``goal``, ``meta["final_goal"]`` where it is not logged."""
    g = np.array(log["goal"], dtype=float) if "goal" in log.channels else np.full((log.length, 3), np.nan)
    missing = ~np.isfinite(g).all(axis=1)
    if missing.any():
        final = log.meta.get("final_goal")
        if final is None:
            raise ConfigError("goal: expected a logged 'goal' channel or meta['final_goal']")
        g[missing] = np.asarray(final, dtype=float)
    return g


def goal_error(log: RunLog) -> FloatArray:
    """‖p − g‖ per tick [m]."""
    return np.asarray(np.linalg.norm(log["p"] - goal_track(log), axis=1), dtype=float)


def relative_speed(log: RunLog) -> FloatArray:
    """Flange speed relative to its goal's, ‖ṗ − ġ‖ per tick [m/s] (backward differences; 0 at the first)."""
    t = log["t"]
    rel = log["p"] - goal_track(log)
    v = np.zeros(len(t))
    if len(t) > 1:
        v[1:] = np.linalg.norm(np.diff(rel, axis=0), axis=1) / np.maximum(np.diff(t), 1e-12)
    return v


def settled_max(values: FloatArray, t: FloatArray, sel: NDArray[np.bool_], window: float) -> float | None:
    """Maximum of ``values`` over the last ``window`` seconds of the selected ticks (None: none selected)."""
    idx = np.flatnonzero(sel)
    if idx.size == 0:
        return None
    last = t[idx[-1]]
    keep = idx[t[idx] >= last - window]
    return float(np.max(values[keep]))


def final_goal_error(log: RunLog, window: float) -> float:
    """Settled goal error [m]: max of ‖p − g‖ over the run's last ``window`` seconds."""
    out = settled_max(goal_error(log), log["t"], np.ones(log.length, dtype=bool), window)
    return float("nan") if out is None else out


def goal_error_between(log: RunLog, t_from: float, t_to: float = float("inf")) -> float | None:
    """Largest ‖p − g‖ over ``t_from <= t <= t_to`` [s] [m] (None: no tick there, or the run ends before ``t_to``)."""
    t = log["t"]
    sel = (t >= t_from) & (t <= t_to)
    if not sel.any() or (np.isfinite(t_to) and t[-1] < t_to - 1.5 * _dt(t)):
        return None
    return float(goal_error(log)[sel].max())


def _dt(t: FloatArray) -> float:
    return float(np.median(np.diff(t))) if len(t) > 1 else 0.0


def placement_errors(log: RunLog, window: float) -> list[float | None]:
    """Settled error of each movement with a conveyor-slot goal [m] (None: the movement never ended).

    Per movement k, the maximum of ‖p − g_k(t)‖ over its last ``window`` seconds. A movement ends when
    the controller starts the next one; the last one runs to the end of the log.
    """
    task = log.config.get("task")
    if not isinstance(task, list):
        raise ConfigError("placement_errors: expected the run config's 'task' list in the log")
    idx = np.nan_to_num(log["dmp_index"], nan=-1).astype(int)
    err, t = goal_error(log), log["t"]
    out: list[float | None] = []
    for k, move in enumerate(task):
        if (move.get("goal") or {}).get("conveyor_slot") is None:
            continue
        finished = k == len(task) - 1 or bool(np.any(idx > k))
        out.append(settled_max(err, t, idx == k, window) if finished else None)
    return out


def obstacle_clearance(log: RunLog, names: list[str] | None = None) -> dict[str, float]:
    """True minimum capsule distance per obstacle (sphere, capsule, box) over the run [m] (all, or ``names``)."""
    oc = log["obstacle_clearance"]
    out = {}
    for i, name in enumerate(log.meta.get("obstacle_names", [])):
        if names is None or name in names:
            col = oc[:, i]
            out[str(name)] = float(np.nanmin(col)) if np.isfinite(col).any() else float("nan")
    return out


def perceived_clearance(log: RunLog) -> float:
    """True minimum distance to every perceived obstacle (any shape, and the workbench) [m]; +inf if none."""
    best = float("inf")
    det = np.asarray(log.meta.get("obstacle_detected", []), dtype=bool)
    if det.any():
        best = min(best, float(np.nanmin(log["obstacle_clearance"][:, det])))
    table = log.channels.get("table_clearance")
    if table is not None and np.isfinite(table).any():
        best = min(best, float(np.nanmin(table)))
    return best


def avoidance_influence(log: RunLog) -> float | None:
    """Influence distance of the spheres [m] from the run's avoidance config (None: avoidance off)."""
    avoid = log.config.get("avoidance")
    if avoid is None:
        return None
    if "rho" not in avoid:
        raise ConfigError("avoidance: expected the run config's avoidance section with 'rho' in the log")
    return float(avoid["influence"] if avoid.get("influence") is not None else avoid["rho"])


def deviation_while_avoiding(log: RunLog, channel: str, reference: str) -> tuple[float | None, float]:
    """Max time-aligned ‖x − x_free‖ [m] of channel ``channel`` against ``static[reference]`` while avoiding.

    Avoiding: a perceived sphere is closer to the robot (true distance) than the influence distance.
    Returns (deviation, seconds of avoidance); deviation is None without a reference or an avoiding tick.
    """
    ref = log.static.get(reference)
    influence = avoidance_influence(log)
    det = np.asarray(log.meta.get("obstacle_detected", []), dtype=bool)
    if ref is None or influence is None or not det.any():
        return None, 0.0
    n = min(log.length, len(ref))
    near = np.nanmin(log["obstacle_clearance"][:n][:, det], axis=1) < influence
    t = log["t"]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    if not near.any():
        return None, 0.0
    dev = np.linalg.norm(log[channel][:n] - np.asarray(ref)[:n], axis=1)
    return float(dev[near].max()), float(near.sum() * dt)


def _contact_dict(log: RunLog) -> dict[str, dict[str, Any]]:
    f = log.channels.get("contact_force")
    if f is None or f.ndim < 2 or f.shape[1] == 0:
        return {}
    out = {}
    for c in contact_forces(log) or []:
        out[c.body] = {
            "region": c.region,
            "contact_time_s": c.contact_time,
            "peak_N": c.peak,
            "steady_N": 0.0 if c.steady is None else c.steady,  # 0: no episode outlasted the transient window
            "quasi_static_limit_N": c.quasi_static_limit,
            "transient_limit_N": c.transient_limit,
            "within_limits": c.within_limits,
        }
    return out


def base_report(log: RunLog, settle_window: float) -> dict[str, Any]:
    """Numbers every scenario reports (keys end in their unit)."""
    t = log["t"]
    joints = joint_margins(log)
    true = log.channels.get("true_clearance")
    window = np.ones(log.length, dtype=bool)
    return {
        "scenario": log.meta.get("scenario"),
        "duration_s": float(t[-1]) if log.length else 0.0,
        "real_time_factor": float(log.meta.get("real_time_factor", float("nan"))),
        "mujoco_warnings": log.meta.get("warnings", {}),
        "nan_in_torque": bool(not np.all(np.isfinite(log["tau_cmd"]))),
        "final_goal_error_m": final_goal_error(log, settle_window),
        "final_relative_speed_m_s": settled_max(relative_speed(log), t, window, settle_window),
        "min_true_clearance_m": float(np.nanmin(true)) if true is not None and np.isfinite(true).any() else None,
        "perceived_clearance_m": perceived_clearance(log),
        "obstacle_clearance_m": obstacle_clearance(log) if "obstacle_clearance" in log.channels else {},
        "max_time_scale_ratio": float(np.nanmax(time_scale_ratio(log))),
        "max_tracking_error_m": float(np.nanmax(np.linalg.norm(log["e_p"], axis=1))),
        "min_joint_limit_margin_rad": [] if joints is None else joints.position_margin,
        "max_torque_ratio": float("nan") if joints is None else float(np.nanmax(joints.torque_ratio)),
        "contact": _contact_dict(log),
    }
