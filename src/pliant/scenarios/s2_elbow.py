"""S2, paper Figs. 3c-d, 6: a sphere passes the elbow; the avoidance works mostly in the nullspace.

The paper's "mostly in the nullspace" is checked as a bound on the flange: while a perceived sphere is
inside the influence distance, the flange stays within ``max_flange_deviation`` of the obstacle-free run
(docs/algorithm.md §8, docs/decisions.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field

from pliant.analysis.report import base_report, deviation_while_avoiding
from pliant.scenarios import config
from pliant.scenarios._common import common_checks
from pliant.sim.log import RunLog

NAME = "s2_elbow"
TITLE = "A sphere passes the elbow, avoided mostly in the nullspace (Figs. 3c-d, 6)"
#: The report compares with the same run without obstacles (flange deviation, elbow displacement).
NEEDS_FREE_RUN = True

#: The iiwa14's capsules around the elbow, C2 (upper arm), C3, C4 (forearm): 0-based indices into true_clearance,
#: for logs that do not record their robot's capsule links.
ELBOW_CAPSULES = (1, 2, 3)


def elbow_capsules(log: RunLog) -> list[int]:
    """The capsules on the elbow link and its two neighbours (0-based columns of ``true_clearance``)."""
    links, elbow = log.meta.get("capsule_links"), log.meta.get("elbow_link_index")
    if not links or elbow is None:
        return list(ELBOW_CAPSULES)
    return [i for i, link in enumerate(links) if abs(int(link) - int(elbow)) <= 1]


class Checks(config.Checks):
    """S2: elbow clearance, and how far the flange leaves its obstacle-free path while the elbow avoids."""

    min_elbow_clearance: float = Field(0.03, ge=0.0, description="true distance of capsules C2-C4 [m]")
    max_flange_deviation: float = Field(
        0.03, gt=0.0, description="flange distance to the obstacle-free run while avoiding [m]"
    )
    min_elbow_displacement: float = Field(
        0.1, ge=0.0, description="the elbow must really move away from its obstacle-free path [m]"
    )


def report(log: RunLog, free: RunLog | None = None) -> dict[str, Any]:
    """Elbow clearance; elbow displacement and flange deviation from the obstacle-free run while avoiding."""
    checks = Checks.model_validate(log.config.get("checks", {}))
    out = base_report(log, checks.settle_window)
    out["elbow_clearance_m"] = float(np.nanmin(log["true_clearance"][:, elbow_capsules(log)]))
    flange, seconds = deviation_while_avoiding(log, "p", "reference_free_p")
    elbow, _ = deviation_while_avoiding(log, "elbow", "reference_free_elbow")
    out["avoiding_s"] = seconds
    out["flange_deviation_max_m"] = flange
    out["elbow_displacement_max_m"] = elbow
    out["elbow_to_flange_ratio"] = None if flange is None or elbow is None else elbow / max(flange, 1e-9)
    out["k_v"] = log.config.get("dmp", {}).get("k_v")
    out["passed"] = {
        **common_checks(out, checks),
        "elbow_clearance": out["elbow_clearance_m"] >= checks.min_elbow_clearance,
        "goal": out["final_goal_error_m"] < checks.goal_tolerance,
        "elbow_moved": elbow is not None and elbow >= checks.min_elbow_displacement,
        "flange_mostly_still": flange is not None and flange <= checks.max_flange_deviation,
    }
    return out
