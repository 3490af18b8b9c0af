"""Nullspace-first split of q_dot_obs (docs/algorithm.md §5.6): J q_dot_N = 0, the metric rate it delivers, the DMP
share (0 when the nullspace suffices, continuous across the boundary), the velocity bound, and the paper's split
left bit-identical."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.avoidance.params import AvoidanceParams
from pliant.control.controller import Controller
from pliant.control.nullspace import NullspaceDamping
from pliant.control.params import ControllerParams
from pliant.control.split import ObstacleSplit, nullspace_first_split
from pliant.control.state import RobotState
from pliant.dmp.virtual import VirtualDMP
from pliant.errors import ConfigError
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START


def _split(J, dm_dq, dq_obs, bound):
    z, target = np.empty(7), np.empty(7)
    r = nullspace_first_split(J, dm_dq, dq_obs, bound, z, target, np.empty((6, 6)))
    return r, target - r * dq_obs, z  # share, q_dot_N, z


@pytest.fixture(scope="module")
def bound(robot):
    return 0.5 * robot.velocity_limit


def _cases(robot, random_configs, seed=5):
    """(J, q_dot_c, q_dot_obs) with q_dot_obs = c q_dot_c, c > 0, as every one-sided barrier law gives (eq. 14)."""
    rng = np.random.default_rng(seed)
    for q in random_configs[:100]:
        J = robot.update(q, np.zeros(7)).J
        dm_dq = rng.normal(0.0, 0.3, 7)
        yield J, dm_dq, rng.uniform(0.01, 2.0) * dm_dq


def test_nullspace_part_moves_no_flange_and_the_metric_rate_is_kept(robot, random_configs, bound):
    delivered_all = 0
    for J, dm_dq, dq_obs in _cases(robot, random_configs):
        r, dq_n, _ = _split(J, dm_dq, dq_obs, bound)
        mdot = dm_dq @ dq_obs
        assert 0.0 <= r <= 1.0
        assert np.linalg.norm(J @ dq_n) < 1e-9 * max(1.0, np.linalg.norm(dq_n))  # J q_dot_N = 0
        assert np.all(np.abs(dq_n) <= bound * (1 + 1e-12))  # within the avoidance's joint velocity bound
        # the nullspace delivers (1 - r) of the requested rate, the DMP's share r of q_dot_obs the rest
        assert dm_dq @ dq_n == pytest.approx((1.0 - r) * mdot, rel=1e-9, abs=1e-15)
        assert dm_dq @ (dq_n + r * dq_obs) == pytest.approx(mdot, rel=1e-9, abs=1e-15)
        if r == 0.0:
            delivered_all += 1
            assert dm_dq @ dq_n == pytest.approx(mdot, rel=1e-9)
    assert 10 < delivered_all < 100  # both regimes occur


def test_dmp_share_is_zero_when_the_nullspace_can_deliver_and_continuous_across_the_boundary(robot, bound):
    kin = robot.update(Q_START, np.zeros(7))
    _, _, z = _split(kin.J, np.ones(7), np.ones(7), bound)  # any call gives the unit null vector z
    dm_dq = 0.3 * z + 0.2 * np.linalg.pinv(kin.J) @ np.array([1.0, 0.5, 0.0, 0.0, 0.0, 0.0])
    s_max = float(np.min(bound / np.abs(z)))
    reach = s_max * abs(dm_dq @ z)
    gains = np.linspace(0.0, 3.0, 30001) * reach / (dm_dq @ dm_dq)  # the request ṁ* crosses the reach at 1/3
    shares = np.array([_split(kin.J, dm_dq, c * dm_dq, bound)[0] for c in gains])
    mdot = gains * (dm_dq @ dm_dq)
    assert np.all(shares[(mdot > 0) & (mdot <= reach)] == 0.0)  # all in the nullspace: the flange keeps still
    expected = np.where(mdot > reach, 1.0 - reach / np.maximum(mdot, 1e-300), 0.0)
    assert np.allclose(shares[1:], expected[1:], atol=1e-12)
    assert np.max(np.abs(np.diff(shares[1:]))) < 1e-3  # no jump where the share leaves 0 (Lipschitz)
    assert 0.6 < shares[-1] < 0.7  # 1 - 1/3 at three times the reach


def test_no_request_or_a_pull_inwards_is_left_to_the_papers_split(robot, bound):
    kin = robot.update(Q_START, np.zeros(7))
    dm_dq = np.linspace(-0.3, 0.3, 7)
    for dq_obs in (np.zeros(7), -0.5 * dm_dq):  # ṁ* = 0, ṁ* < 0 (the printed law past its pole)
        r, dq_n, _ = _split(kin.J, dm_dq, dq_obs, bound)
        assert r == 1.0 and np.all(dq_n == 0.0)


def test_non_finite_gradient_gives_finite_output(robot, bound):
    kin = robot.update(Q_START, np.zeros(7))
    split = ObstacleSplit(bound)
    dm_dq = np.full(7, np.nan)
    target, v = split.apply(kin.J, dm_dq, np.full(7, 0.1), np.full(6, 0.2))
    assert np.all(np.isfinite(target)) and np.all(np.isfinite(v)) and split.share == 1.0


def test_bad_bound_and_bad_option_are_config_errors():
    with pytest.raises(ConfigError, match="velocity_bound"):
        ObstacleSplit(np.array([1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]))
    with pytest.raises(ConfigError, match="obstacle_split"):
        ControllerParams(obstacle_split="task_first")


# -- in the controller -------------------------------------------------------------------------------------------


def _controller(robot, reaching_demo, split):
    params = ControllerParams(obstacle_split=split, joint_limit_margin=0.0)
    ctrl = Controller(robot, VirtualDMP.learn(reaching_demo), params, avoidance=AvoidanceParams())
    state = RobotState(0.0, Q_START.copy(), np.full(7, 0.05))
    ctrl.reset(state)
    return ctrl, state


def _sphere_at_the_forearm(robot, state):
    caps = robot.update(state.q, state.dq).capsules
    mid = 0.5 * (caps.A[2] + caps.B[2])
    axis = caps.B[2] - caps.A[2]
    side = np.cross(axis, [0.0, 0.0, 1.0])
    center = mid + 0.12 * side / np.linalg.norm(side)
    return Obstacles(sphere_centers=center[None, :], sphere_radii=np.array([0.05]), timestamp=0.0)


def _twin_reference(reaching_demo, state, robot, v_obs):
    """The reference a fresh DMP gives after one step with this v_obs (what the controller's DMP must match)."""
    dmp = VirtualDMP.learn(reaching_demo)
    kin = robot.update(state.q, state.dq)
    dmp.reset(kin.p, kin.Q)
    ref = dmp.reference
    dmp.step(0.001, kin.p - ref.y, kin.twist[:3] - ref.dy, v_obs)
    return dmp.reference


def test_paper_split_is_eq6_bit_for_bit(robot, reaching_demo):
    ctrl, state = _controller(robot, reaching_demo, "paper")
    assert ctrl.split is None
    out = ctrl.step(state, _sphere_at_the_forearm(robot, state))
    sig = out.avoidance
    assert sig is not None and np.any(sig.dq_obs != 0.0)
    kin = robot.update(state.q, state.dq)
    expected = NullspaceDamping(ctrl.params.nullspace_damping).torque(kin, sig.dq_obs).tau
    assert np.array_equal(out.tau_null, expected)
    twin = _twin_reference(reaching_demo, state, robot, sig.v_obs)
    assert np.array_equal(ctrl.dmp.reference.y, twin.y) and np.array_equal(ctrl.dmp.reference.dy, twin.dy)


def test_nullspace_first_in_the_controller(robot, reaching_demo):
    ctrl, state = _controller(robot, reaching_demo, "nullspace_first")
    assert ctrl.split is not None
    out = ctrl.step(state, _sphere_at_the_forearm(robot, state))
    sig = out.avoidance
    assert sig is not None and sig.dm_dq @ sig.dq_obs > 0.0
    kin = robot.update(state.q, state.dq)
    r = ctrl.split.share
    assert r < 1.0
    assert np.linalg.norm(kin.J @ np.linalg.solve(kin.M, out.tau_null)) < 1e-9  # still dynamically consistent
    twin = _twin_reference(reaching_demo, state, robot, r * sig.v_obs)  # the DMP got only the remainder
    assert np.array_equal(ctrl.dmp.reference.y, twin.y)
    paper, _ = _controller(robot, reaching_demo, "paper")
    assert not np.array_equal(out.tau_null, paper.step(state, _sphere_at_the_forearm(robot, state)).tau_null)
