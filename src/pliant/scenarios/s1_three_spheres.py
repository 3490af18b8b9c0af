"""S1, paper Figs. 3a-b, 4, 5: three spheres on sinusoids cross the reaching path (docs/algorithm.md §8)."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from pliant.analysis.report import base_report, goal_error_between
from pliant.scenarios import config
from pliant.scenarios._common import common_checks
from pliant.sim.log import RunLog

NAME = "s1_three_spheres"
TITLE = "Three moving spheres cross the path (Figs. 3a-b, 4, 5)"
NEEDS_FREE_RUN = False


class Checks(config.Checks):
    """S1: the goal is reached by ``goal_time_factor`` x the nominal duration, settled: within tolerance over the
    last ``settle_window`` before that deadline and from it to the end of the run."""

    goal_time_factor: float = Field(1.5, gt=0.0, description="goal deadline in nominal durations [-]")


def report(log: RunLog, free: RunLog | None = None) -> dict[str, Any]:
    """Clearance to the spheres; the settled goal error at the deadline (1.5 T: the spheres leave at 7 s)."""
    checks = Checks.model_validate(log.config.get("checks", {}))
    out = base_report(log, checks.settle_window)
    t_check = checks.goal_time_factor * float(log.meta["nominal_duration"])
    out["goal_deadline_s"] = t_check
    out["goal_error_at_deadline_m"] = goal_error_between(log, t_check - checks.settle_window, t_check)
    out["goal_error_after_deadline_m"] = goal_error_between(log, t_check)
    before, after = out["goal_error_at_deadline_m"], out["goal_error_after_deadline_m"]
    err = None if before is None else max(before, after if after is not None else before)
    out["passed"] = {
        **common_checks(out, checks),
        "goal": err is not None and err < checks.goal_tolerance,
    }
    return out
