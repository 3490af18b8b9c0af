"""The checks every scenario report shares; the numbers come from :mod:`pliant.analysis.report`."""

from __future__ import annotations

from typing import Any

from pliant.scenarios.config import Checks


def common_checks(report: dict[str, Any], checks: Checks) -> dict[str, bool]:
    """Pass/fail of what every scenario must hold (docs/algorithm.md §8).

    - ``perceived_clearance``: the true distance to every perceived obstacle stays at or above
      ``checks.min_perceived_clearance`` [m];
    - ``joint_limits``: no joint passes its position limit (margin >= ``checks.min_joint_limit_margin``);
    - ``contact_forces``: every contact with a physical body stays within its ISO/TS 15066 limits;
    - ``finite_torque``: no NaN or inf torque command.
    """
    margins = report["min_joint_limit_margin_rad"]
    return {
        "perceived_clearance": report["perceived_clearance_m"] >= checks.min_perceived_clearance,
        "joint_limits": bool(margins) and min(margins) >= checks.min_joint_limit_margin,
        "contact_forces": all(c["within_limits"] for c in report["contact"].values()),
        "finite_torque": not report["nan_in_torque"],
    }
