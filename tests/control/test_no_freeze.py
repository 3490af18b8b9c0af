"""No permanent freeze when our own joint-limit torque holds the robot off its reference (docs/algorithm.md §3.9).

The time scaling (eq. 4) must stop the reference when something outside the controller holds the robot (an
undetected push, S3) and keeps holding it; it must not stop it for good when the controller itself holds the robot:
S1 with a steady 0.1 s perception latency under the age rule (obstacles grown by 2 m/s x age) fled at t = 0, pinned
joint 4 in its soft-limit band (§5.5) at ‖e_p‖ ≈ 0.107 m > c_sig, and ended 0.64 m from its goal with τ/τ0 ≈ 40
long after the spheres had left (issue 10, item 4).
"""

from __future__ import annotations

import numpy as np
import pytest

from pliant.control.controller import Controller
from pliant.control.nullspace import NullspaceDamping
from pliant.control.params import ControllerParams
from pliant.control.state import RobotState
from pliant.dmp.held import explained_torque, own_error, time_scaling_error
from pliant.dmp.params import DMPParams
from pliant.dmp.virtual import VirtualDMP
from pliant.robot.description import Q_START

K_P = np.array([200.0, 200.0, 200.0])  # [N/m], Table I
K_O = np.array([100.0, 100.0, 100.0])  # [Nm/rad]
DEPTH = 0.07  # [rad] into joint 4's 0.15 rad soft band


# -- the explained error --------------------------------------------------------------------------------------------
def test_own_error_is_the_offset_at_which_the_impedance_balances_the_torque(robot, random_configs):
    """Static balance ``Jᵀ [K_p e; K_o e_o] = τ_own`` (no external force): own_error returns e (to the regulariser)."""
    rng = np.random.default_rng(3)
    worst = 0.0
    for q in random_configs[:50]:
        kin = robot.update(q, np.zeros(7))
        e, e_o = rng.normal(0.0, 0.05, 3), rng.normal(0.0, 0.05, 3)
        tau = kin.J.T @ np.concatenate((K_P * e, K_O * e_o))
        if np.linalg.svd(kin.J, compute_uv=False)[-1] < 0.05:  # near-singular: the regulariser shortens it (safe)
            continue
        worst = max(worst, float(np.linalg.norm(own_error(kin.J, kin.M, tau, K_P) - e) / np.linalg.norm(e)))
    assert worst < 0.02


def test_a_nullspace_torque_explains_no_error(robot, random_configs):
    """τ_n is dynamically consistent (§5.2): it holds the flange nowhere, so it must never be discounted."""
    null = NullspaceDamping(10.0, "max")
    rng = np.random.default_rng(4)
    for q in random_configs[:30]:
        kin = robot.update(q, rng.normal(0.0, 0.5, 7))
        tau_n = null.torque(kin, rng.normal(0.0, 0.5, 7)).tau
        assert np.linalg.norm(own_error(kin.J, kin.M, tau_n, K_P)) < 1e-9 * max(1.0, float(np.linalg.norm(tau_n)))


def test_time_scaling_error_removes_only_the_explained_part():
    e_own = np.array([0.1, 0.0, 0.0])
    # Fully explained: nothing left for eq. 4.
    np.testing.assert_allclose(time_scaling_error(np.array([0.1, 0.0, 0.0]), e_own), 0.0, atol=1e-15)
    # A push on top (perpendicular, or further along): kept.
    np.testing.assert_allclose(time_scaling_error(np.array([0.1, 0.08, 0.0]), e_own), [0.0, 0.08, 0.0])
    np.testing.assert_allclose(time_scaling_error(np.array([0.25, 0.0, 0.0]), e_own), [0.15, 0.0, 0.0])
    # An error against the own torque (a push the joint limit resists) is kept whole, never lengthened.
    e = np.array([-0.12, 0.03, 0.0])
    np.testing.assert_array_equal(time_scaling_error(e, e_own), e)
    # The robot has not settled into the offset yet: no error is added.
    np.testing.assert_allclose(time_scaling_error(np.array([0.04, 0.0, 0.0]), e_own), 0.0, atol=1e-15)
    # No own torque, or a non-finite estimate: e_p unchanged.
    np.testing.assert_array_equal(time_scaling_error(e, np.zeros(3)), e)
    np.testing.assert_array_equal(time_scaling_error(e, np.full(3, np.nan)), e)


def test_the_discounted_torque_fades_to_nothing_at_the_limit():
    lo, hi, m = np.full(3, -2.0), np.full(3, 2.0), 0.15
    q = np.array([-2.0 + 0.15 - 0.05, 2.0 - 0.15 + 0.1125, -2.0 + 0.01])  # depth 0.05, 0.1125, 0.14 [rad]
    tau = np.array([10.0, -22.5, 28.0])
    np.testing.assert_allclose(explained_torque(tau, q, lo, hi, m), [10.0, -11.25, 28.0 * 2 * (1 - 0.14 / m)])
    np.testing.assert_allclose(explained_torque(tau, np.array([-2.0, 2.0, -2.1]), lo, hi, m), 0.0, atol=1e-9)


def test_no_stiffness_explains_nothing(robot):
    kin = robot.update(Q_START, np.zeros(7))
    np.testing.assert_array_equal(own_error(kin.J, kin.M, np.ones(7), np.array([200.0, 0.0, 200.0])), 0.0)


# -- the controller's time scaling ----------------------------------------------------------------------------------
def _held(robot, reaching_demo, discount: bool, sign: float) -> float:
    """τ/τ0 after one tick with joint 4 0.07 rad inside its soft band (the outer half, where all of the limit's torque
    counts) and y offset by ``sign`` x the error that torque explains."""
    params = ControllerParams(discount_own_torques=discount)
    ctrl = Controller(robot, VirtualDMP.learn(reaching_demo, DMPParams()), params)
    lo, _ = robot.position_limits
    q = np.array(Q_START, dtype=float)
    q[3] = lo[3] + params.joint_limit_margin - DEPTH
    state = RobotState(0.0, q, np.zeros(7))
    ctrl.reset(state)
    kin = robot.update(q, np.zeros(7))
    tau_jl = np.zeros(7)
    tau_jl[3] = params.joint_limit_stiffness * DEPTH
    e_own = own_error(kin.J, kin.M, tau_jl, params.stiffness[:3])
    assert np.linalg.norm(e_own) > 0.09  # far past c_sig: literal eq. 4 gives τ/τ0 > 10
    ctrl.dmp.reset(kin.p - sign * e_own, kin.Q)  # e_p = p − y = sign · e_own
    out = ctrl.step(RobotState(0.001, q, np.zeros(7)))
    assert out.tau_null[3] == pytest.approx(tau_jl[3])
    return ctrl.dmp.reference.time_scale / ctrl.dmp.tau0


def test_an_error_the_joint_limit_explains_does_not_stop_the_reference(robot, reaching_demo):
    assert _held(robot, reaching_demo, discount=True, sign=1.0) < 1.01
    assert _held(robot, reaching_demo, discount=False, sign=1.0) > 10.0  # literal eq. 4: the freeze


def test_an_error_against_the_joint_limit_still_stops_the_reference(robot, reaching_demo):
    """Pushed the other way (the limit resists the push): nothing is explained, eq. 4 applies in full."""
    assert _held(robot, reaching_demo, discount=True, sign=-1.0) > 10.0


# -- closed loop ----------------------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("discount", [True, False])
def test_s1_latency_deadlock_under_the_age_rule_resumes_and_reaches_the_goal(discount):
    """S1, latency 0.1 s, age rule: joint 4 pinned in its band. With the discount the task resumes and is within
    1 cm of its goal from the deadline (1.5 τ0) on; without it the reference stays (almost) frozen: the deadlock is
    really reproduced."""
    from pliant.scenarios import registry

    overrides = [
        "perception.latency=0.1",
        "safety.obstacle_inflation=age",
        f"controller.discount_own_torques={str(discount).lower()}",
    ]
    r = registry.run("s1_three_spheres", overrides, figures=False).report
    joint4_band = 0.15  # [rad], ControllerParams.joint_limit_margin
    assert r["min_joint_limit_margin_rad"][3] < joint4_band  # the soft limit really held joint 4
    assert min(r["min_joint_limit_margin_rad"]) >= 0.0
    if discount:
        assert r["goal_error_at_deadline_m"] < 0.01
        assert r["goal_error_after_deadline_m"] < 0.01
        assert all(r["passed"].values()), r["passed"]
    else:
        assert r["goal_error_after_deadline_m"] > 0.3


@pytest.mark.slow
def test_a_persistent_push_keeps_the_reference_stopped():
    """An unperceived 40 N push against the motion from 2 s to 8 s of S1 (no soft limit is involved): τ/τ0 stays
    > 100 and the phase stalls for as long as it lasts. (S3's hand cannot be held longer: the flange slides round
    the sphere.)"""
    from pliant.scenarios import registry

    push = "pushes=[{start: 2.0, end: 8.0, force: [0.0, -40.0, 0.0]}]"
    log = registry.run("s1_three_spheres", [push], figures=False).log
    t, ratio, x = log["t"], log["time_scale"] / log.meta["tau0"][0], log["phase"]
    pressed = (t > 2.5) & (t < 7.9)
    assert ratio[pressed].min() > 100.0
    assert x[pressed][0] - x[pressed][-1] < 1e-3  # nominal: the phase would fall from 0.32 to 0.026
    assert ratio[t > 8.5].max() < 1.1  # and the task resumes once the push ends


@pytest.mark.slow
def test_s3_latency_under_the_age_rule_keeps_every_joint_inside_its_limit():
    """The discount fades near the stop: S3 with 0.1 s latency under the age rule stays inside every joint limit
    (without the fade the reference ran on and the impedance pressed joint 3 1.2 mrad past it). Its goal is still
    missed (measured 0.73 m: the robot is held deep in the band, where eq. 4 applies in full again)."""
    from pliant.scenarios import registry

    r = registry.run("s3_push", ["perception.latency=0.1", "safety.obstacle_inflation=age"], figures=False).report
    assert min(r["min_joint_limit_margin_rad"]) > 0.0
