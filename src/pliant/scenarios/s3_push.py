"""S3, paper Figs. 3e, 7, 8: a static obstacle on the path and an undetected human hand that pushes the robot."""

from __future__ import annotations

from typing import Any

import numpy as np

from pliant.analysis.contact import CONTACT_THRESHOLD, contact_episodes
from pliant.scenarios._common import base_report, obstacle_clearance
from pliant.sim.log import RunLog

NAME = "s3_push"
TITLE = "Static obstacle on the path, then an undetected hand pushes the robot (Figs. 3e, 7, 8)"
NEEDS_FREE_RUN = False


def report(log: RunLog, free: RunLog | None = None) -> dict[str, Any]:
    """DMP stop while pressed, contact forces vs ISO/TS 15066, resume, goal, static-obstacle clearance."""
    out = base_report(log)
    checks = log.config.get("checks", {})
    t = log["t"]
    ts = log["time_scale"] / float(log.meta["tau0"][0])
    force = log["contact_force"][:, 0]
    on = force > CONTACT_THRESHOLD
    ts_min: float | None = None
    if on.any():
        # The press is the longest contact episode (a brush or a bounce elsewhere does not count): from its
        # start plus the time e_p needs to build up past c_sig, to the release (its last tick in contact).
        starts, ends = contact_episodes(on)
        longest = int(np.argmax(ends - starts))
        first, released = float(t[starts[longest]]), float(t[ends[longest] - 1])
        press = (t >= first + checks.get("contact_settle_s", 0.3)) & (t <= released)
        ts_min = float(ts[press].min()) if press.any() else None
        after = np.flatnonzero((t > released) & (ts < 1.1))
        out["contact_start_s"] = first
        out["contact_end_s"] = released
        out["resume_delay_s"] = float(t[after[0]] - released) if after.size else None
    out["time_scale_ratio_min_while_pressed"] = ts_min
    out["big_sphere_clearance_m"] = obstacle_clearance(log, ["big_sphere"])["big_sphere"]
    hand = out["contact"].get("hand", {})
    out["passed"] = {
        "dmp_stopped": ts_min is not None and ts_min > checks.get("min_time_scale_in_contact", 10.0),
        "peak_force": hand.get("peak_N", 0.0) < (hand.get("transient_limit_N") or 0.0),
        "steady_force": hand.get("steady_N", 0.0) < hand.get("quasi_static_limit_N", 0.0),
        "goal": out["final_goal_error_m"] < checks.get("goal_tolerance", 0.01),
        "static_obstacle": out["big_sphere_clearance_m"] > 0.0,
    }
    return out
