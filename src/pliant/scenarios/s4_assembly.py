"""S4, paper Fig. 9: boards placed on a chassis on a moving conveyor beside a human worker covered by spheres."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from pliant.analysis.report import base_report, placement_errors
from pliant.scenarios import config
from pliant.scenarios._common import common_checks
from pliant.sim.log import RunLog

NAME = "s4_assembly"
TITLE = "Industrial cell: moving conveyor goal and a human worker with a deactivated wrist sphere (Fig. 9)"
NEEDS_FREE_RUN = False


class Checks(config.Checks):
    """S4: each board is placed within ``place_tolerance`` of its moving slot, settled."""

    place_tolerance: float = Field(
        0.01, gt=0.0, description="max flange distance to the slot over the last settle_window of a place [m]"
    )


def report(log: RunLog, free: RunLog | None = None) -> dict[str, Any]:
    """Settled placement accuracy on the moving chassis, clearance to perceived obstacles, wrist contact forces."""
    checks = Checks.model_validate(log.config.get("checks", {}))
    out = base_report(log, checks.settle_window)
    out["placement_errors_m"] = placement_errors(log, checks.settle_window)
    out["passed"] = {
        **common_checks(out, checks),
        "placed": bool(out["placement_errors_m"])
        and all(e is not None and e < checks.place_tolerance for e in out["placement_errors_m"]),
    }
    return out
