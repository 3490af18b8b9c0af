"""Metrics of synthetic logs whose answers are known in closed form."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pliant.analysis import metrics as mt
from pliant.body import iso15066
from pliant.body.flags import SafetyFlag
from pliant.errors import ConfigError
from pliant.robot.description import RobotDescription
from pliant.sim.log import RunLog

DT = 0.005
T = 2001  # 10 s
TAU0 = 2.0
GOAL = np.array([0.5, 0.2, 0.4])
EXTRA = {"true_clearance": (6,), "contact_force": (2,), "elbow": (3,)}


def _base(extra: dict[str, tuple[int, ...]] | None = None) -> RunLog:
    log = RunLog.allocate(T, extra)
    log.length = T
    t = np.arange(T) * DT
    c = log.channels
    c["t"][:] = t
    desc = RobotDescription.load()
    mid = 0.5 * (desc.position_lower + desc.position_upper)
    c["q"][:] = mid
    c["tau_cmd"][:] = 0.0
    # flange converges to the goal: ‖p − g‖ = 0.5 e^{-t}
    c["p"][:] = GOAL + 0.5 * np.exp(-t)[:, None] * np.array([1.0, 0.0, 0.0])
    c["e_p"][:] = [0.0, 0.02, 0.0]
    c["time_scale"][:] = TAU0
    c["m"][:] = 0.3
    c["d_min"][:] = 0.2
    c["flags"][:] = 0
    c["v_obs"][:] = 0.0
    c["dq_obs"][:] = 0.0
    log.meta.update(
        scenario="synthetic",
        robot_limits={
            "q_lower": desc.position_lower.tolist(),
            "q_upper": desc.position_upper.tolist(),
            "dq_max": desc.velocity_limit.tolist(),
            "tau_max": desc.effort_limit.tolist(),
        },
        dmp_timing={"tau0": [TAU0], "c_sig": 0.07, "control_dt": DT},
    )
    return log


@pytest.fixture()
def log() -> RunLog:
    return _base(EXTRA)


def test_clearance_minimum_per_capsule_and_time(log):
    t = log["t"]
    # d_i(t) = 0.1 (i+1) + (t - t_i)², minimum 0.1 (i+1) at t_i = i + 1
    for i in range(6):
        log.channels["true_clearance"][:, i] = 0.1 * (i + 1) + (t - (i + 1)) ** 2
    c = mt.clearance(log)
    assert c is not None
    assert c.capsule == "C1" and c.min == pytest.approx(0.1) and c.t_min == pytest.approx(1.0)
    for i in range(6):
        assert c.per_capsule[f"C{i + 1}"] == pytest.approx(0.1 * (i + 1), abs=1e-12)
        assert c.t_per_capsule[f"C{i + 1}"] == pytest.approx(i + 1.0, abs=1e-9)
    assert not c.collided
    log.channels["true_clearance"][1000, 4] = -0.01
    c = mt.clearance(log)
    assert c.collided and c.capsule == "C5" and c.t_min == pytest.approx(5.0)


def test_goal_settling_time_and_final_error(log):
    g = mt.goal_reach(log, tol=0.01)
    # the log has no goal channel: the goal comes from demo_p's end point
    assert g is None
    log.static["demo_p"] = np.stack([GOAL + np.array([0.5, 0, 0]), GOAL])
    g = mt.goal_reach(log, tol=0.01)
    assert g.final_error == pytest.approx(0.5 * math.exp(-10.0), rel=1e-6)
    assert g.t_reach == pytest.approx(math.log(50.0), abs=DT)  # 0.5 e^{-t} = 0.01
    # a pass through the tolerance that leaves it again does not count: settling is the last entry
    log.channels["p"][1000:1010] += [0.0, 0.0, 0.05]
    assert mt.goal_reach(log, tol=0.01).t_reach == pytest.approx(1010 * DT)
    # never settles
    log.channels["p"][-1] += [0.0, 0.0, 0.05]
    assert mt.goal_reach(log, tol=0.01).t_reach is None


def test_path_distance_matches_brute_force_on_a_helix():
    s = np.linspace(0.0, 4.0 * np.pi, 400)
    path = np.stack([0.3 * np.cos(s), 0.3 * np.sin(s), 0.02 * s], axis=1)
    rng = np.random.default_rng(3)
    pts = path[rng.integers(0, len(path), 300)] + rng.normal(0.0, 0.03, (300, 3))
    a, b = path[:-1], path[1:]
    ab = b - a
    tt = np.clip(np.einsum("mkj,kj->mk", pts[:, None] - a, ab) / np.einsum("kj,kj->k", ab, ab), 0, 1)
    brute = np.linalg.norm(pts[:, None] - (a + tt[..., None] * ab), axis=2).min(axis=1)
    got = mt.path_distance(pts, path)
    np.testing.assert_allclose(got, brute, atol=1e-12)


def test_tracking_rms_and_distance_to_demo(log):
    log.static["demo_p"] = np.linspace(GOAL + np.array([0.6, 0.0, -0.03]), GOAL + np.array([-0.1, 0.0, -0.03]), 11)
    tr = mt.tracking(log)
    assert tr.rms_e_p == pytest.approx(0.02) and tr.max_e_p == pytest.approx(0.02)
    # the executed path runs along the demo line 3 cm above it
    assert tr.rms_to_demo == pytest.approx(0.03, abs=1e-12) and tr.max_to_demo == pytest.approx(0.03, abs=1e-12)


def test_time_scaling_window_and_mask(log):
    t = log["t"]
    bump = np.clip(1.0 - np.abs(t - 5.0), 0.0, None)  # triangle on [4, 6], peak 1 at t = 5
    log.channels["time_scale"][:] = TAU0 * (1.0 + 9.0 * bump)
    ts = mt.time_scaling(log)
    assert ts.max_ratio == pytest.approx(10.0) and ts.t_max == pytest.approx(5.0)
    assert ts.median_ratio == pytest.approx(1.0)
    # 1 + 9 b > 2  <=>  b > 1/9: a window of width 2 (1 - 1/9)
    assert ts.time_above_2 == pytest.approx(2.0 * (1.0 - 1.0 / 9.0), abs=2 * DT)
    win = mt.time_scaling(log, window=(4.0, 6.0))
    assert win.median_ratio == pytest.approx(1.0 + 9.0 * 0.5, abs=0.05)
    assert mt.time_scaling(log, mask=t > 5.5).max_ratio == pytest.approx(1.0 + 9.0 * 0.5, abs=0.05)
    assert mt.time_scaling(log, window=(20.0, 30.0)) is None


def test_time_scaling_uses_the_logged_tau0_per_movement(log):
    # two movements with tau0 = 2 and 4 s, both running at twice their nominal time scaling
    log.meta["dmp_timing"]["tau0"] = [TAU0, 2 * TAU0]
    log.channels["dmp_index"][:] = np.where(log["t"] < 5.0, 0, 1)
    log.channels["time_scale"][:] = np.where(log["t"] < 5.0, 2 * TAU0, 4 * TAU0)
    ts = mt.time_scaling(log)
    assert ts.max_ratio == pytest.approx(2.0) and ts.median_ratio == pytest.approx(2.0)


@pytest.mark.parametrize("key", ["robot_limits", "dmp_timing"])
def test_a_log_without_its_robot_limits_or_dmp_timing_is_an_error_not_a_default(log, key):
    del log.meta[key]
    with pytest.raises(ConfigError, match=key):
        mt.joint_margins(log) if key == "robot_limits" else mt.time_scaling(log)
    log.meta[key] = {"tau0": [1.0]}  # incomplete: names what is missing
    with pytest.raises(ConfigError, match="missing"):
        mt.joint_margins(log) if key == "robot_limits" else mt.time_scaling(log)


def _contact(log: RunLog) -> None:
    t = log["t"]
    f = log.channels["contact_force"]
    f[:] = 0.0
    on = (t >= 2.0) & (t < 5.0)
    # spike of 110 N above a 40 N clamp, decaying with 50 ms: gone long before the 0.5 s window ends
    f[on, 0] = 40.0 + 110.0 * np.exp(-(t[on] - 2.0) / 0.05)
    f[(t >= 7.0) & (t < 7.2), 1] = 5.0
    log.meta.update(contact_bodies=["hand", "head"], contact_regions=["hands", "face"])


def test_contact_peak_and_steady_force_vs_iso_limits(log):
    _contact(log)
    hand, face = mt.contact_forces(log)
    qs, tr = iso15066.limits("hand")
    assert hand.region == "hand" and hand.peak == pytest.approx(150.0) and hand.t_peak == pytest.approx(2.0)
    assert hand.steady == pytest.approx(40.0, abs=1e-6)
    assert hand.contact_time == pytest.approx(3.0, abs=2 * DT)
    assert hand.peak_ratio == pytest.approx(150.0 / tr) and hand.steady_ratio == pytest.approx(40.0 / qs)
    assert hand.within_limits
    # no transient contact permitted on the face; a 0.2 s contact has no steady phase
    assert face.transient_limit is None and face.peak_ratio is None and face.steady is None
    assert face.peak == pytest.approx(5.0) and not face.within_limits


def test_contact_steady_force_over_limit_fails(log):
    _contact(log)
    qs, _ = iso15066.limits("hand")
    log.channels["contact_force"][:, 0] *= 1.1 * qs / 40.0  # clamp force 10 % above the quasi-static limit
    hand = mt.contact_forces(log)[0]
    assert hand.steady_ratio == pytest.approx(1.1) and not hand.within_limits


def test_contact_regions_must_match_bodies(log):
    _contact(log)
    log.meta["contact_regions"] = ["hands"]
    with pytest.raises(ConfigError, match="contact_regions"):
        mt.contact_forces(log)


def test_flange_deviation_and_elbow_motion(log):
    t = log["t"]
    ref = np.stack([np.linspace(0, 1, 500), np.zeros(500), np.full(500, 0.5)], axis=1)
    log.static["reference_free_p"] = ref
    bump = 0.05 * np.exp(-(((t - 6.0) / 0.5) ** 2))
    log.channels["p"][:] = np.stack([t / 10.0, bump, np.full(T, 0.5)], axis=1)
    dev = mt.path_deviation(log)
    assert dev.max == pytest.approx(0.05, abs=1e-9) and dev.t_max == pytest.approx(6.0)
    # circle of radius 0.1 through the start point: farthest 0.2 away
    ang = 2 * np.pi * t / 10.0
    log.channels["elbow"][:] = np.stack([0.1 * np.cos(ang), 0.1 * np.sin(ang), np.full(T, 0.6)], axis=1)
    e = mt.elbow_motion(log)
    assert e.max_from_start == pytest.approx(0.2, abs=1e-5) and e.deviation_from_reference is None


def test_joint_margins(log):
    d = RobotDescription.load()
    log.channels["q"][1400, 2] = d.position_upper[2] - 0.1
    log.channels["tau_cmd"][:, 1] = 0.5 * d.effort_limit[1] * np.sin(log["t"])
    j = mt.joint_margins(log)
    assert j.joint == 3 and j.min_position_margin == pytest.approx(0.1) and j.t_min == pytest.approx(7.0)
    assert j.torque_ratio[1] == pytest.approx(0.5, abs=1e-4) and j.torque_ratio[0] == 0.0


def test_joint_margins_use_the_logged_limits_not_the_shipped_robot(log):
    """A robot with narrower limits than the shipped iiwa14: the margins are the log's robot's."""
    lim = log.meta["robot_limits"]
    lim["q_upper"] = [float(x) for x in np.asarray(lim["q_upper"]) - 0.5]
    lim["tau_max"] = [float(x) for x in 0.5 * np.asarray(lim["tau_max"])]
    d = RobotDescription.load()
    log.channels["q"][700, 4] = d.position_upper[4] - 0.2  # inside the shipped limit, 0.3 rad past the logged one
    log.channels["tau_cmd"][:, 0] = 0.4 * d.effort_limit[0]
    j = mt.joint_margins(log)
    assert j.joint == 5 and j.min_position_margin == pytest.approx(-0.3) and j.t_min == pytest.approx(3.5)
    assert j.torque_ratio[0] == pytest.approx(0.8)


def test_flag_counts(log):
    f = log.channels["flags"]
    f[100:110] = SafetyFlag.TORQUE_CLIPPED
    f[200:205] = SafetyFlag.TORQUE_CLIPPED | SafetyFlag.DMP_PAUSED
    n = mt.flag_counts(log)
    assert n["any"] == 15 and n["TORQUE_CLIPPED"] == 15 and n["DMP_PAUSED"] == 5 and n["FAULT"] == 0


def test_summary_round_trip_is_json_and_skips_missing_data(log, tmp_path):
    for i in range(6):
        log.channels["true_clearance"][:, i] = 0.1 + 0.01 * i
    _contact(log)
    log.channels["elbow"][:] = 0.0
    log.save(tmp_path / "log.h5")
    s = mt.summary(RunLog.load(tmp_path / "log.h5"))
    text = json.dumps(s, allow_nan=False)
    assert json.loads(text)["clearance"]["min"] == pytest.approx(0.1)
    assert s["contact"][0]["body"] == "hand" and s["scenario"] == "synthetic"
    free = mt.summary(_base())
    assert {"clearance", "contact", "elbow", "flange_deviation"}.isdisjoint(free)
    assert {"tracking", "time_scaling", "joints", "flags"} <= set(free)


def test_summary_time_scaling_during_contact(log):
    _contact(log)
    t = log["t"]
    log.channels["time_scale"][:] = np.where((t >= 2.0) & (t < 5.0), 50.0 * TAU0, TAU0)  # DMP halted in contact
    s = mt.summary(log)
    assert s["time_scaling_in_contact"]["median_ratio"] == pytest.approx(50.0)
    assert s["time_scaling"]["median_ratio"] == pytest.approx(1.0)
