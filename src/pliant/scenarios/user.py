"""The report of a scenario file whose ``name`` is not a registered paper scenario.

Such a run is checked by what every scenario must hold (:func:`~pliant.scenarios._common.common_checks`:
clearance to the perceived obstacles, joint limits, ISO/TS 15066 contact forces, finite torques) and by
its final goal: the settled flange distance to the last movement's goal over ``checks.settle_window``
must be below ``checks.goal_tolerance``. Its ``checks`` section is the base :class:`~pliant.scenarios.config.Checks`.
"""

from __future__ import annotations

from typing import Any

from pliant.analysis.report import base_report
from pliant.scenarios import config
from pliant.scenarios._common import common_checks
from pliant.sim.log import RunLog

NAME = "user"
TITLE = "A scenario file: the common checks and the final goal"
NEEDS_FREE_RUN = False
Checks = config.Checks


def report(log: RunLog, free: RunLog | None = None) -> dict[str, Any]:
    """The numbers of :func:`~pliant.analysis.report.base_report`; checks: the common ones and the final goal."""
    checks = Checks.model_validate(log.config.get("checks", {}))
    out = base_report(log, checks.settle_window)
    err = out["final_goal_error_m"]
    out["passed"] = {
        **common_checks(out, checks),
        "goal": err is not None and bool(err < checks.goal_tolerance),
    }
    return out
