"""S2, paper Figs. 3c-d, 6: a sphere passes the elbow; the avoidance works mostly in the nullspace."""

from __future__ import annotations

from typing import Any

import numpy as np

from pliant.scenarios._common import base_report
from pliant.sim.log import RunLog

NAME = "s2_elbow"
TITLE = "A sphere passes the elbow, avoided mostly in the nullspace (Figs. 3c-d, 6)"
#: The report compares with the same run without obstacles (flange deviation, elbow displacement).
NEEDS_FREE_RUN = True

ELBOW_CAPSULES = (1, 2, 3)  # C2 (upper arm), C3 (forearm), C4 (0-based indices into true_clearance)


def report(log: RunLog, free: RunLog | None = None) -> dict[str, Any]:
    """Elbow clearance; elbow displacement and flange deviation from the obstacle-free run."""
    out = base_report(log)
    elbow_clear = float(np.nanmin(log["true_clearance"][:, list(ELBOW_CAPSULES)]))
    out["elbow_clearance_m"] = elbow_clear
    if free is not None:
        n = min(log.length, free.length)
        out["elbow_displacement_max_m"] = float(np.max(np.linalg.norm(log["elbow"][:n] - free["elbow"][:n], axis=1)))
        out["flange_deviation_max_m"] = float(np.max(np.linalg.norm(log["p"][:n] - free["p"][:n], axis=1)))
        out["elbow_to_flange_ratio"] = out["elbow_displacement_max_m"] / max(out["flange_deviation_max_m"], 1e-9)
    out["k_v"] = log.config.get("dmp", {}).get("k_v")
    out["passed"] = {"elbow_clearance": elbow_clear > log.config.get("checks", {}).get("min_elbow_clearance", 0.03)}
    return out
