"""Scenario reports on synthetic logs whose answers are known: each check fails when its requirement does."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pliant.errors import ConfigError
from pliant.robot.description import RobotDescription
from pliant.scenarios import registry
from pliant.sim.log import RunLog

DT = 0.01
T = 3001  # 30 s
TAU0 = 10.0
C_SIG, A_SIG = 0.07, 100.0
GOAL = np.array([0.5, 0.2, 0.4])
EXTRA = {
    "true_clearance": (6,),
    "obstacle_clearance": (2,),
    "table_clearance": (),
    "contact_force": (1,),
    "elbow": (3,),
}
PRESS = (5.0, 7.0)  # the hand touches the robot [s]
PUSH_SPEED = 0.2  # ‖e_p‖ grows at this rate while pressed [m/s]
NEAR = (10.0, 15.0)  # the detected sphere is within the influence distance [s]


def good_log() -> RunLog:
    """A run that passes every check of every scenario."""
    log = RunLog.allocate(T, EXTRA)
    log.length = T
    t = np.arange(T) * DT
    c = log.channels
    c["t"][:] = t
    desc = RobotDescription.load()
    c["q"][:] = 0.5 * (desc.position_lower + desc.position_upper)
    c["tau_cmd"][:] = 0.0
    c["p"][:] = GOAL
    c["goal"][:] = GOAL
    c["dmp_index"][:] = np.where(t < 10.0, 0, 1)
    # the hand pushes the flange back at PUSH_SPEED, up to 15 cm; eq. (4) gives tau
    pressed = (t >= PRESS[0]) & (t < PRESS[1])
    err = np.where(pressed, np.minimum(PUSH_SPEED * (t - PRESS[0]), 0.15), 0.0)
    c["e_p"][:] = 0.0
    c["e_p"][:, 0] = err
    c["time_scale"][:] = TAU0 * (1.0 + np.exp(A_SIG * (err - C_SIG)))
    c["contact_force"][:, 0] = np.where(pressed, 30.0, 0.0)
    c["true_clearance"][:] = 0.2
    c["table_clearance"][:] = 0.2
    near = (t >= NEAR[0]) & (t < NEAR[1])
    c["obstacle_clearance"][:, 0] = np.where(near, 0.1, 1.0)  # the detected sphere
    c["obstacle_clearance"][:, 1] = 0.5  # the undetected hand
    free_elbow = np.tile([0.3, 0.0, 0.8], (T, 1))
    c["elbow"][:] = free_elbow
    c["elbow"][near, 1] += 0.25  # the elbow moves out of the way, the flange does not
    log.static["reference_free_p"] = np.tile(GOAL, (T, 1))
    log.static["reference_free_elbow"] = free_elbow
    log.meta.update(
        scenario="synthetic",
        nominal_duration=10.0,
        final_goal=GOAL.tolist(),
        obstacle_names=["big_sphere", "hand"],
        obstacle_detected=[True, False],
        contact_bodies=["hand"],
        contact_regions=["hand"],
        robot_limits={
            "q_lower": desc.position_lower.tolist(),
            "q_upper": desc.position_upper.tolist(),
            "dq_max": desc.velocity_limit.tolist(),
            "tau_max": desc.effort_limit.tolist(),
        },
        dmp_timing={"tau0": [TAU0, TAU0], "c_sig": C_SIG, "control_dt": DT},
    )
    log.config = {
        "avoidance": {"rho": 0.38, "influence": None},
        "task": [{"demo": "a.npz", "goal": {"point": GOAL.tolist()}}, {"demo": "b.npz", "goal": {"conveyor_slot": 0}}],
        "checks": {},
    }
    return log


def report(name: str, log: RunLog) -> dict:
    return registry.module(name).report(log, None)


@pytest.mark.parametrize("name", registry.names())
def test_the_synthetic_run_passes_every_check(name):
    r = report(name, good_log())
    assert all(r["passed"].values()), r["passed"]


@pytest.mark.parametrize("name", registry.names())
@pytest.mark.parametrize("joint", range(7))
@pytest.mark.parametrize("side", ["lower", "upper"])
def test_every_report_fails_when_a_joint_passes_its_position_limit(name, joint, side):
    log = good_log()
    lim = log.meta["robot_limits"]
    past = lim["q_lower"][joint] - 0.01 if side == "lower" else lim["q_upper"][joint] + 0.01
    log.channels["q"][1234, joint] = past  # one tick, 0.01 rad past the limit
    r = report(name, log)
    assert not r["passed"]["joint_limits"] and not all(r["passed"].values())
    assert r["min_joint_limit_margin_rad"][joint] == pytest.approx(-0.01)


@pytest.mark.parametrize("name", registry.names())
def test_joint_limits_are_the_logged_robots(name):
    """Within the shipped iiwa14's limits but past the limits stored in the log: the report fails."""
    log = good_log()
    upper = log.meta["robot_limits"]["q_upper"]
    log.meta["robot_limits"]["q_upper"] = [u - 1.0 for u in upper]
    log.channels["q"][:, 3] = upper[3] - 0.5
    assert not report(name, log)["passed"]["joint_limits"]
    del log.meta["robot_limits"]
    with pytest.raises(ConfigError, match="robot_limits"):
        report(name, log)


@pytest.mark.parametrize("name", registry.names())
def test_clearance_margin_to_perceived_obstacles(name):
    log = good_log()
    margin = report(name, log)  # the default margin 0.03 m holds at 0.1 m
    assert margin["perceived_clearance_m"] == pytest.approx(0.1)
    log.channels["obstacle_clearance"][2000, 1] = -0.02  # the undetected hand touches: not an avoidance failure
    assert report(name, log)["passed"]["perceived_clearance"]
    log.channels["obstacle_clearance"][2000, 0] = 0.029  # a perceived sphere 1 mm inside the margin
    assert not report(name, log)["passed"]["perceived_clearance"]
    log = good_log()
    log.channels["table_clearance"][2500] = 0.025  # the workbench is perceived too
    assert not report(name, log)["passed"]["perceived_clearance"]


@pytest.mark.parametrize("name", registry.names())
def test_contact_force_past_the_iso_limit_fails(name):
    log = good_log()
    log.channels["contact_force"][600, 0] = 300.0  # above the hand's transient limit 280 N
    assert not report(name, log)["passed"]["contact_forces"]


@pytest.mark.parametrize("name", ["s2_elbow", "s3_push"])
def test_final_goal_error_is_the_settled_maximum_not_the_last_tick(name):
    log = good_log()
    t = log["t"]
    late = t >= t[-1] - 0.3  # 0.3 s before the end, inside the 0.5 s window: 2 cm off, back on the goal at the end
    log.channels["p"][late] = GOAL + np.array([0.02, 0.0, 0.0])
    log.channels["p"][-1] = GOAL
    r = report(name, log)
    assert r["final_goal_error_m"] == pytest.approx(0.02) and not r["passed"]["goal"]
    log.channels["p"][:] = GOAL
    log.channels["p"][t < t[-1] - 0.6] += [0.02, 0.0, 0.0]  # off before the window only
    assert report(name, log)["passed"]["goal"]


def test_s1_goal_must_hold_from_the_deadline_to_the_end():
    log = good_log()
    t = log["t"]
    log.channels["p"][(t > 20.0) & (t < 20.5)] += [0.0, 0.0, 0.015]  # after 1.5 T = 15 s
    r = report("s1_three_spheres", log)
    assert r["goal_error_after_deadline_m"] == pytest.approx(0.015) and not r["passed"]["goal"]
    log = good_log()
    log.channels["p"][(log["t"] > 14.6) & (log["t"] < 14.7)] += [0.0, 0.0, 0.015]  # in the 0.5 s before it
    r = report("s1_three_spheres", log)
    assert r["goal_error_at_deadline_m"] == pytest.approx(0.015) and not r["passed"]["goal"]
    log = good_log()
    log.channels["p"][(log["t"] > 13.0) & (log["t"] < 14.4)] += [0.0, 0.0, 0.015]  # before that: still on its way
    assert report("s1_three_spheres", log)["passed"]["goal"]
    log = good_log()
    log.length = 1400  # a run that ends before the deadline cannot pass it
    log.finish()
    assert not report("s1_three_spheres", log)["passed"]["goal"]


def test_s2_flange_deviation_while_avoiding_against_its_bound():
    log = good_log()
    t = log["t"]
    log.channels["p"][(t > 12.0) & (t < 13.0), 2] += 0.025  # 2.5 cm while the sphere is near: within 3 cm
    r = report("s2_elbow", log)
    assert r["flange_deviation_max_m"] == pytest.approx(0.025) and r["passed"]["flange_mostly_still"]
    assert r["elbow_displacement_max_m"] == pytest.approx(0.25) and r["avoiding_s"] == pytest.approx(5.0, abs=DT)
    log.channels["p"][(t > 2.0) & (t < 3.0), 2] += 0.2  # far from the sphere: not avoidance, not counted
    assert report("s2_elbow", log)["flange_deviation_max_m"] == pytest.approx(0.025)
    log.channels["p"][(t > 14.0) & (t < 14.5), 1] += 0.035
    r = report("s2_elbow", log)
    assert r["flange_deviation_max_m"] == pytest.approx(0.035) and not r["passed"]["flange_mostly_still"]


def test_s2_fails_when_the_elbow_does_not_move():
    log = good_log()
    log.channels["elbow"][:] = log.static["reference_free_elbow"]
    assert not report("s2_elbow", log)["passed"]["elbow_moved"]


def test_s3_stop_is_timed_from_the_error_passing_c_sig():
    r = report("s3_push", good_log())
    stop = r["stop"]
    t_err = PRESS[0] + C_SIG / PUSH_SPEED
    assert stop["t_contact"] == pytest.approx(PRESS[0]) and stop["t_error"] == pytest.approx(t_err, abs=DT)
    # eq. (4): tau/tau0 = 10 and 100 once the error is ln 9 / a_sig and ln 99 / a_sig past c_sig
    assert stop["delay_10"] == pytest.approx(math.log(9.0) / A_SIG / PUSH_SPEED, abs=1.5 * DT)
    assert stop["delay_100"] == pytest.approx(math.log(99.0) / A_SIG / PUSH_SPEED, abs=1.5 * DT)
    assert stop["resume_delay"] == pytest.approx(DT, abs=DT)


def test_s3_fails_when_the_reference_stops_too_slowly():
    """An error that grows at 0.12 m/s needs 0.18 s / 0.38 s to tau/tau0 = 10 / 100: past 0.15 s and 0.31 s."""
    speed = 0.12
    log = good_log()
    t = log["t"]
    pressed = (t >= PRESS[0]) & (t < PRESS[1])
    err = np.where(pressed, np.minimum(speed * (t - PRESS[0]), 0.15), 0.0)
    log.channels["e_p"][:, 0] = err
    log.channels["time_scale"][:] = TAU0 * (1.0 + np.exp(A_SIG * (err - C_SIG)))
    r = report("s3_push", log)
    assert {k for k, v in r["passed"].items() if not v} == {"stops_by_10", "stops_by_100"}


def test_s3_without_contact_fails():
    log = good_log()
    log.channels["contact_force"][:] = 0.0
    r = report("s3_push", log)
    assert r["stop"] is None and not r["passed"]["stops_by_100"] and not r["passed"]["pressed"]


def test_s4_placement_is_the_settled_maximum_of_each_place_movement():
    log = good_log()
    t = log["t"]
    log.channels["p"][(t > t[-1] - 0.4) & (t < t[-1] - 0.1)] += [0.012, 0.0, 0.0]  # back on the slot at the end
    r = report("s4_assembly", log)
    assert r["placement_errors_m"] == [pytest.approx(0.012)] and not r["passed"]["placed"]
    # a movement that never ended (the run stopped in the one before) is no placement
    log = good_log()
    log.config["task"].append({"demo": "c.npz", "goal": {"conveyor_slot": 1}})
    log.config["task"].append({"demo": "d.npz", "goal": {"point": GOAL.tolist()}})
    log.channels["dmp_index"][log["t"] >= 20.0] = 2  # the run ends in movement 2 of 4
    r = report("s4_assembly", log)
    assert r["placement_errors_m"] == [0.0, None] and not r["passed"]["placed"]


def test_dmp_timing_is_read_from_the_log():
    log = good_log()
    del log.meta["dmp_timing"]
    with pytest.raises(ConfigError, match="dmp_timing"):
        report("s3_push", log)
    log = good_log()
    log.meta["dmp_timing"]["c_sig"] = 0.1  # a larger c_sig: the error passes it later
    stop = report("s3_push", log)["stop"]
    assert stop["t_error"] == pytest.approx(PRESS[0] + 0.1 / PUSH_SPEED, abs=DT)
