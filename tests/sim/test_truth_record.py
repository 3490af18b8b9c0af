"""The compiled per-tick recorders of the simulator repeat the Python they replace, bit for bit: the ground truth's
measurement (TruthRecorder vs GroundTruth.measure + store) and the tissue contact's no-contact step."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.body.iso15066 import BodyRegion
from pliant.robot.description import Q_START
from pliant.scenarios import registry
from pliant.scenarios.build import build
from pliant.scenarios.runner import scenario_world
from pliant.sim import tissue as tissue_module
from pliant.sim import truth_record
from pliant.sim.cell import SphereBody, build_cell
from pliant.sim.log import RunLog
from pliant.sim.loop import store
from pliant.sim.truth_record import TruthRecorder


def _started(name: str, overrides: list[str]):
    """A scenario's controller, plant, ground truth and world, reset at the plant's state."""
    setup = build(registry.load(name, overrides))
    setup.scene.reset()
    setup.controller.reset(setup.plant.read())
    return setup.controller, setup.plant, setup.ground_truth, scenario_world(setup)


def test_recorder_writes_what_measure_returns_through_a_push():
    """S3 until the undetected hand has pressed the arm: spheres, a physical body, tissue forces, contacts."""
    ctrl, plant, gt, world = _started("s3_push", ["duration=8.5"])
    n = 8500
    ref, new = RunLog.allocate(n, gt.channels), RunLog.allocate(n, gt.channels)
    recorder = TruthRecorder(gt, plant, new.channels)
    assert recorder.fused
    touched = 0
    for k in range(n):
        state = plant.read()
        sample = world(state.t)
        gt.place(plant, sample.truth.sphere_centers, sample.boxes, sample.truth)
        plant.send(ctrl.step(state, sample.seen).tau_cmd)
        store(ref, k, gt.measure(plant, sample.truth))
        recorder.record(k, sample.truth)
        touched += bool(plant.tissue is not None and plant.tissue.forces.any())
    assert touched > 100  # the hand pressed the arm
    recorder.flush()
    for name in gt.channels:
        assert np.array_equal(ref.channels[name], new.channels[name], equal_nan=True), name


def test_recorder_blocks_reach_the_log_as_store_writes_them(monkeypatch):
    """S1 with a block of 7 rows: ticks across many blocks, every third tick left out (its rows stay NaN), flushes
    inside a block on the way."""
    monkeypatch.setattr(truth_record, "CHUNK", 7)
    ctrl, plant, gt, world = _started("s1_three_spheres", ["duration=0.05"])
    n = 50
    ref, new = RunLog.allocate(n + 4, gt.channels), RunLog.allocate(n + 4, gt.channels)
    recorder = TruthRecorder(gt, plant, new.channels)
    assert recorder.fused and recorder._rows.shape[0] == 7
    for k in range(n):
        state = plant.read()
        sample = world(state.t)
        gt.place(plant, sample.truth.sphere_centers, sample.boxes, sample.truth)
        plant.send(ctrl.step(state, sample.seen).tau_cmd)
        if k % 3:
            store(ref, k, gt.measure(plant, sample.truth))
            recorder.record(k, sample.truth)
        if k in (10, 11, 25):  # a flush inside a block, recording going on (the block keeps its rows)
            recorder.flush()
    recorder.flush()
    for name in gt.channels:
        assert np.array_equal(ref.channels[name], new.channels[name], equal_nan=True), name
    assert np.isnan(new.channels["true_clearance"][::3]).all()


def test_recorder_falls_back_for_obstacle_solids():
    setup = build(registry.load("docs/examples/cell_bar_box.yaml"))
    log = RunLog.allocate(3, setup.ground_truth.channels)
    assert not TruthRecorder(setup.ground_truth, setup.plant, log.channels).fused


@pytest.mark.parametrize("gap", [-0.01, 0.0, 1e-7, 1e-3, 0.05, 0.5])
def test_tissue_no_contact_step_is_the_full_models(monkeypatch, gap):
    """A hand sphere at ``gap`` [m] from the flange capsule's surface (negative: overlapping): the compiled no-hit
    step and the full model leave the same wrenches, forces, links and remembered overlaps."""
    results = []
    for margin in (tissue_module._CLEAR_MARGIN, np.inf):  # inf: the compiled step never applies
        monkeypatch.setattr(tissue_module, "_CLEAR_MARGIN", margin)
        cell = build_cell([SphereBody("hand", 0.05, region=BodyRegion.parse("hand"))])
        plant = cell.make_plant(0.001, Q_START)
        tc = plant.tissue
        assert tc is not None
        d = plant.data
        g = tc._cap[-1]
        axis = d.geom_xmat[g].reshape(3, 3)[:, 0]  # radial direction of the last capsule
        centre = d.geom_xpos[g] + axis * (tc._rc[-1] + tc._rs[0] + gap)
        d.xfrc_applied[:] = 1.0  # stale values that a step must clear
        d.geom_xpos[tc.bodies[0].geom_id] = centre
        tc.apply(d)
        tc.apply(d)  # a second step: with a remembered overlap, or none
        results.append((d.xfrc_applied.copy(), tc.forces.copy(), tc.links.copy(), tc._prev.copy()))
    for a, b in zip(*results, strict=True):
        assert np.array_equal(a, b, equal_nan=True)
