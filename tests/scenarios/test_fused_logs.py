"""The fused control tick leaves every scenario's log as the staged path writes it (issue 15: results unchanged).

Each paper scenario runs its first seconds twice, with the controller's fused call and with the staged reference
path; every logged channel must agree to 1e-9 (the two paths do the same arithmetic in the same order).
"""

from __future__ import annotations

import numpy as np
import pytest

from pliant.scenarios import registry
from pliant.scenarios.build import build
from pliant.scenarios.runner import scenario_world
from pliant.sim.loop import run_closed_loop


def _log(name: str, duration: float, fused: bool):
    cfg = registry.load(name).model_copy(update={"duration": duration})
    setup = build(cfg)
    ctrl = setup.controller
    if not fused:
        ctrl._fused, ctrl.fused_off_reason = None, "fused=False"
    assert (ctrl._fused is not None) == fused, ctrl.fused_off_reason
    setup.scene.reset()
    ctrl.reset(setup.plant.read())
    log = run_closed_loop(ctrl, setup.plant, duration, world=scenario_world(setup), ground_truth=setup.ground_truth)
    return log, ctrl


@pytest.mark.parametrize(
    ("name", "duration"),
    [("s1_three_spheres", 4.0), ("s2_elbow", 2.0), ("s3_push", 3.0), ("s4_assembly", 2.0)],
)
def test_the_fused_tick_writes_the_staged_log(name, duration):
    fused, ctrl = _log(name, duration, True)
    staged, _ = _log(name, duration, False)
    assert ctrl._fused is not None and ctrl._fused.ticks > 0.9 * fused.length
    assert fused.length == staged.length
    for channel, values in staged.channels.items():
        a, b = np.asarray(fused.channels[channel]), np.asarray(values)
        if a.dtype.kind == "f":
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9, equal_nan=True, err_msg=channel)
        else:
            np.testing.assert_array_equal(a, b, err_msg=channel)
