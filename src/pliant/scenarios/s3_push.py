"""S3, paper Figs. 3e, 7, 8: a static obstacle on the path and an undetected human hand that pushes the robot.

"The reference stops" is measured from the first contact: the time from ‖e_p‖ passing c_sig until
τ/τ0 passes 10 and 100 (:mod:`pliant.analysis.stopping`). By eq. (4) the error has to grow by
ln 9 / a_sig = 22 mm and ln 99 / a_sig = 46 mm beyond c_sig for that; the hand of S3 pushes the flange
back at >= 0.15 m/s, so the bounds are 22 mm / 0.15 m/s = 0.15 s and 46 mm / 0.15 m/s = 0.31 s
(docs/algorithm.md §8, docs/decisions.md).
"""

from __future__ import annotations

from typing import Any

from pydantic import Field

from pliant.analysis.report import base_report, obstacle_clearance
from pliant.analysis.stopping import reference_stop
from pliant.scenarios import config
from pliant.scenarios._common import common_checks
from pliant.sim.log import RunLog

NAME = "s3_push"
TITLE = "Static obstacle on the path, then an undetected hand pushes the robot (Figs. 3e, 7, 8)"
NEEDS_FREE_RUN = False


class Checks(config.Checks):
    """S3: how fast the reference stops after the error passes c_sig, and how fast it resumes."""

    max_delay_to_ratio_10: float = Field(0.15, gt=0.0, description="‖e_p‖ > c_sig until τ/τ0 >= 10 [s]")
    max_delay_to_ratio_100: float = Field(0.31, gt=0.0, description="‖e_p‖ > c_sig until τ/τ0 >= 100 [s]")
    max_resume_delay: float = Field(0.5, gt=0.0, description="release until τ/τ0 < 1.1 [s]")
    min_contact_time: float = Field(1.0, ge=0.0, description="the hand really presses on the robot [s]")


def report(log: RunLog, free: RunLog | None = None) -> dict[str, Any]:
    """DMP stop after the contact, contact forces vs ISO/TS 15066, resume, goal, static-obstacle clearance."""
    checks = Checks.model_validate(log.config.get("checks", {}))
    out = base_report(log, checks.settle_window)
    stop = reference_stop(log)
    out["stop"] = None if stop is None else stop.to_dict()
    out["big_sphere_clearance_m"] = obstacle_clearance(log, ["big_sphere"])["big_sphere"]
    hand = out["contact"].get("hand", {})

    def within(value: float | None, bound: float) -> bool:
        return value is not None and value <= bound

    out["passed"] = {
        **common_checks(out, checks),
        "pressed": hand.get("contact_time_s", 0.0) >= checks.min_contact_time,
        "stops_by_10": stop is not None and within(stop.delay_10, checks.max_delay_to_ratio_10),
        "stops_by_100": stop is not None and within(stop.delay_100, checks.max_delay_to_ratio_100),
        "resumes": stop is not None and within(stop.resume_delay, checks.max_resume_delay),
        "goal": out["final_goal_error_m"] < checks.goal_tolerance,
    }
    return out
