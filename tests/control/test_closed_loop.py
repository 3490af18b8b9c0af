"""The whole scheme in closed loop with the MuJoCo plant (docs/decisions.md, docs/algorithm.md §8)."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.body.flags import SafetyFlag
from pliant.control.fake_driver import FaultInjectingDriver
from pliant.dmp.params import DMPParams
from pliant.geometry.obstacles import Obstacles
from pliant.sim.loop import WorldSample, run_closed_loop
from pliant.sim.scene import PlantOptions

pytestmark = pytest.mark.slow
G = 9.81
K_P = 200.0
BETA_Z = 7.5


def _goal_error(log, goal):
    return float(np.linalg.norm(log["p"][-1] - goal))


def test_free_motion_tracks_the_demonstration(make_loop, reaching_demo, workbench):
    ctrl, plant = make_loop()
    log = run_closed_loop(ctrl, plant, 14.0, world=lambda t: WorldSample(workbench))
    t = log["t"]
    demo_p = np.stack([np.interp(t, reaching_demo.t, reaching_demo.position[:, i]) for i in range(3)], axis=1)
    on_time = t <= reaching_demo.duration
    rms = np.sqrt(np.mean(np.sum((log["p"][on_time] - demo_p[on_time]) ** 2, axis=1)))
    assert rms <= 3e-3
    assert _goal_error(log, reaching_demo.position[-1]) <= 1e-3
    assert not log.meta["warnings"]
    assert np.all(np.abs(log["tau_cmd"]) < ctrl.robot.effort_limit)  # never saturated


@pytest.fixture(scope="module")
def payload_runs(make_loop, reaching_demo, workbench):
    """1 kg unmodelled payload, viscous (0.5 Nms/rad) and Coulomb (0.05 Nm) joint friction in the plant."""
    runs = {}
    for c_e in (BETA_Z, 1.0):
        ctrl, plant = make_loop(PlantOptions(payload_mass=1.0, joint_friction=0.05), DMPParams(c_e=c_e))
        runs[c_e] = run_closed_loop(ctrl, plant, 16.0, world=lambda t: WorldSample(workbench))
    return runs


def test_payload_compensated_by_error_coupling(payload_runs, reaching_demo):
    assert _goal_error(payload_runs[BETA_Z], reaching_demo.position[-1]) <= 1e-3


def test_printed_coupling_leaves_the_predicted_offset(payload_runs, reaching_demo):
    """c_e = 1 compensates only 1/beta_z of a static load: goal error (1 - 1/beta_z) m g / K."""
    predicted = (1.0 - 1.0 / BETA_Z) * 1.0 * G / K_P
    assert _goal_error(payload_runs[1.0], reaching_demo.position[-1]) == pytest.approx(predicted, rel=0.10)


# The 2 kg payload (stall and the goal by 2 T) is in test_model_mismatch.py.


def test_push_freezes_the_dmp_and_the_task_resumes(make_loop, reaching_demo, workbench):
    ctrl, plant = make_loop()
    force = np.array([0.0, -30.0, 0.0])

    def world(t):
        return WorldSample(workbench, push=force if 4.0 <= t < 6.0 else None)

    log = run_closed_loop(ctrl, plant, 16.0, world=world)
    t, ep = log["t"], np.linalg.norm(log["e_p"], axis=1)
    slow = log["time_scale"] / ctrl.dmp.tau0
    end_push = np.searchsorted(t, 6.0) - 1
    assert ep[end_push] == pytest.approx(30.0 / K_P, rel=0.05)
    assert np.all(slow[(t >= 4.5) & (t < 6.0)] > 10.0)
    resumed = t[(t > 6.0) & (slow < 1.1)][0]
    assert resumed - 6.0 < 0.5
    assert _goal_error(log, reaching_demo.position[-1]) <= 1e-3


def test_nan_state_never_reaches_the_torque_and_the_latch_holds(make_loop, workbench):
    ctrl, plant = make_loop()
    driver = FaultInjectingDriver(plant, {500: "nan_q", 900: "inf_q"})
    taus, flags = [], []
    q_fault = None
    for k in range(1500):
        state = driver.read()
        out = ctrl.step(state, workbench)
        driver.send(out.tau_cmd)
        taus.append(out.tau_cmd)
        flags.append(out.flags)
        if k == 500:
            q_fault = plant.data.qpos[:7].copy()
    taus = np.array(taus)
    assert np.all(np.isfinite(taus))
    assert all(f & SafetyFlag.FAULT for f in flags[500:])
    assert not any(f & SafetyFlag.FAULT for f in flags[:500])
    assert np.all(np.abs(np.diff(taus, axis=0)) <= 1000.0 * ctrl.dt + 1e-9)
    # holding: gravity compensation + damping keeps the arm where it was (it drifts < 1 cm in 1 s)
    assert np.abs(plant.data.qpos[:7] - q_fault).max() < 0.02
    ctrl.safety.reset()
    assert not ctrl.step(driver.read(), workbench).faulted


def test_nan_obstacle_rows_are_dropped_and_counted(make_loop):
    ctrl, plant = make_loop()
    bad = Obstacles(
        sphere_centers=[[0.5, 0.2, 0.45], [np.nan, 0.0, 0.0], [0.0, np.inf, 0.0]],
        sphere_radii=[0.05, 0.1, 0.1],
    )
    log = run_closed_loop(ctrl, plant, 0.5, world=lambda t: WorldSample(bad))
    assert np.all(np.isfinite(log["tau_cmd"]))
    # the estimator skips and counts them (they open no track); the avoidance sees the one good sphere
    assert ctrl.estimator is not None and ctrl.estimator.frame_bad_rows == 2 and ctrl.estimator.n_tracks == 1
    assert np.all(log["dropped"] == 0)
    assert np.all(log["flags"].astype(int) & SafetyFlag.OBSTACLES_DROPPED)


def test_a_paused_dmp_does_not_catch_up_the_paused_time_when_it_resumes():
    """A perception blackout pauses the DMP (stale obstacles, §7.3); when data return, the first step advances the
    phase by one period, not by the measured time since the last step (catalogue #23's step is for late cycles)."""
    from pliant.scenarios import registry

    log = registry.run("s1_three_spheres", ["duration=4.0", "perception.blackouts=[[1.0, 2.0]]"], figures=False).log
    decay = -np.diff(np.log(log["phase"]))  # per tick: alpha_x dt / tau
    paused = np.flatnonzero(decay == 0)
    assert paused.size > 100  # it did pause (0.5 s after the blackout began)
    first, second = decay[paused[-1] + 1], decay[paused[-1] + 2]
    assert 0 < first <= 1.05 * second  # measured without the rule: 21x (the capped catch-up of 0.5 s)
