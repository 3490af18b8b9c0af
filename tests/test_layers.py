"""Layering: reading a saved run and drawing its figures needs neither the controller, Pinocchio nor numba."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: Modules that plotting a saved log must not import (DESIGN.md: ``analysis/`` never imports ``control``).
HEAVY = ("pinocchio", "numba", "mujoco", "pliant.control")


def _imported_after(statement: str) -> list[str]:
    """The HEAVY modules in ``sys.modules`` after ``statement`` runs in a fresh interpreter."""
    code = f"import json, sys\n{statement}\nprint(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    return list(json.loads(done.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize(
    "statement",
    [
        "import pliant.analysis.figures",
        "import pliant.analysis.metrics",
        "import pliant.analysis.contact",
        "from pliant.sim.log import RunLog",
    ],
)
def test_reading_and_plotting_a_log_imports_no_controller(statement):
    assert _imported_after(statement) == []


def test_the_check_sees_a_heavy_import():
    """The probe itself: importing the controller does show up (the test above could not pass vacuously)."""
    assert {"pliant.control", "pinocchio", "numba"} <= set(_imported_after("import pliant.control.controller"))
