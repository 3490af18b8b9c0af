"""S1, paper Figs. 3a-b, 4, 5: three spheres on sinusoids cross the reaching path."""

from __future__ import annotations

from typing import Any

from pliant.scenarios._common import base_report, goal_error_at
from pliant.sim.log import RunLog

NAME = "s1_three_spheres"
TITLE = "Three moving spheres cross the path (Figs. 3a-b, 4, 5)"
NEEDS_FREE_RUN = False


def report(log: RunLog, free: RunLog | None = None) -> dict[str, Any]:
    """Min true clearance, goal error by 1.5 x the nominal duration (the spheres leave at 7 s)."""
    out = base_report(log)
    t_check = 1.5 * float(log.meta["nominal_duration"])
    out["goal_error_at_1.5T_m"] = goal_error_at(log, t_check)
    checks = log.config.get("checks", {})
    out["passed"] = {
        "clearance": out["min_true_clearance_m"] > checks.get("min_clearance", 0.05),
        "goal": out["goal_error_at_1.5T_m"] < checks.get("goal_tolerance", 0.01),
    }
    return out
