"""S4, paper Fig. 9: boards placed on a chassis on a moving conveyor beside a human worker covered by spheres."""

from __future__ import annotations

from typing import Any

import numpy as np

from pliant.scenarios._common import base_report, perceived_clearance
from pliant.sim.log import RunLog

NAME = "s4_assembly"
TITLE = "Industrial cell: moving conveyor goal and a human worker with a deactivated wrist sphere (Fig. 9)"
NEEDS_FREE_RUN = False


def placement_errors(log: RunLog) -> list[float | None]:
    """Flange distance to its conveyor slot when each conveyor-goal movement ends [m] (None: never reached).

    A movement ends when the controller starts the next one, or at the end of the run for the last one.
    """
    cfg = log.config
    conv = cfg["conveyor"]
    idx = log["dmp_index"].astype(int)
    t = log["t"]
    out: list[float | None] = []
    for k, move in enumerate(cfg["task"]):
        slot = move["goal"].get("conveyor_slot")
        if slot is None:
            continue
        ticks = np.flatnonzero(idx == k)
        if ticks.size == 0 or (k < len(cfg["task"]) - 1 and not np.any(idx > k)):
            out.append(None)
            continue
        i = int(ticks[-1])
        goal = np.asarray(conv["start"]) + np.asarray(conv["velocity"]) * t[i] + np.asarray(conv["slots"][slot])
        out.append(float(np.linalg.norm(log["p"][i] - goal)))
    return out


def report(log: RunLog, free: RunLog | None = None) -> dict[str, Any]:
    """Placement accuracy on the moving chassis, clearance to perceived spheres, wrist contact forces."""
    out = base_report(log)
    checks = log.config.get("checks", {})
    out["placement_errors_m"] = placement_errors(log)
    out["perceived_clearance_m"] = perceived_clearance(log)
    tol = checks.get("place_tolerance", 0.01)
    hand: dict[str, Any] = next(iter(out["contact"].values()), {})
    out["passed"] = {
        "placed": all(e is not None and e < tol for e in out["placement_errors_m"]),
        "no_contact_with_perceived": out["perceived_clearance_m"] > 0.0,
        "hand_peak_force": hand.get("peak_N", 0.0) < (hand.get("transient_limit_N") or 0.0),
        "hand_steady_force": hand.get("steady_N", 0.0) < hand.get("quasi_static_limit_N", 0.0),
    }
    return out
