"""S2 (Figs. 3c-d, 6): a sphere passes the elbow; how much of the avoidance happens in the nullspace."""

from __future__ import annotations

import pytest

from pliant.scenarios import registry

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def s2_runs():
    default = registry.run("s2_elbow", figures=False)
    printed = registry.run("s2_elbow", ["dmp.k_v=1.0"], figures=False, free=default.free)  # same free run
    return default, printed


def test_s2_elbow_clearance(s2_runs):
    for result in s2_runs:
        assert result.report["elbow_clearance_m"] > 0.03


def test_s2_mostly_in_the_nullspace_with_the_printed_scaling(s2_runs):
    """The paper's claim holds with k_v = 1 (elbow moves >= 3x the flange), not with the default k_v = tau0."""
    default, printed = s2_runs
    assert printed.report["elbow_to_flange_ratio"] >= 3.0
    assert default.report["flange_deviation_max_m"] > printed.report["flange_deviation_max_m"]
    # the sphere would sit 5 cm inside the forearm without avoidance: the elbow had to move
    assert printed.report["elbow_displacement_max_m"] > 0.2
