"""RobotModel: frames at q = 0, Jacobians against finite differences and Pinocchio, input validation."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.errors import ConfigError, NonFiniteError, ShapeError
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel

SPEC_ORIGIN_Z = [0.1575, 0.36, 0.5645, 0.78, 0.9645, 1.18, 1.261, 1.306]


def test_joint_origins_at_zero_equal_spec(robot):
    kin = robot.update(np.zeros(7), np.zeros(7))
    np.testing.assert_allclose(kin.origins[:, 2], SPEC_ORIGIN_Z, atol=1e-9)
    np.testing.assert_allclose(kin.origins[:, :2], 0.0, atol=1e-9)
    np.testing.assert_allclose(robot.joint_origins(np.zeros(7))[:, 2], SPEC_ORIGIN_Z, atol=1e-9)


def test_start_pose_matches_spec(robot):
    kin = robot.update(Q_START, np.zeros(7))
    np.testing.assert_allclose(kin.p, [0.619, 0.0, 0.415], atol=1e-3)
    assert np.linalg.svd(kin.J, compute_uv=False)[-1] == pytest.approx(0.21, abs=0.01)


def _fd(fun, q, h=1e-6):
    cols = []
    for k in range(q.size):
        e = np.zeros_like(q)
        e[k] = h
        cols.append((fun(q + e) - fun(q - e)) / (2 * h))
    return np.stack(cols, axis=-1)


def test_flange_jacobian_equals_finite_differences(robot, random_configs):
    zero = np.zeros(7)
    for q in random_configs[:40]:
        kin = robot.update(q, zero)
        Jv = _fd(lambda x: robot.update(x, zero).p, q)
        np.testing.assert_allclose(kin.J[:3], Jv, atol=1e-6)
        # angular part: R(q+h) R(q-h)^T ~ exp([w] 2h)
        Jw = np.empty((3, 7))
        for k in range(7):
            e = np.zeros(7)
            e[k] = 1e-6
            dR = robot.update(q + e, zero).R @ robot.update(q - e, zero).R.T
            Jw[:, k] = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]]) / (4e-6)
        np.testing.assert_allclose(kin.J[3:], Jw, atol=1e-6)


def test_capsule_endpoint_jacobians_equal_finite_differences(robot, random_configs):
    zero = np.zeros(7)
    for q in random_configs[:40]:
        caps = robot.update(q, zero).capsules
        JA = _fd(lambda x: robot.update(x, zero).capsules.A, q)
        JB = _fd(lambda x: robot.update(x, zero).capsules.B, q)
        np.testing.assert_allclose(caps.J_A, JA, atol=1e-6)
        np.testing.assert_allclose(caps.J_B, JB, atol=1e-6)


def test_kernel_equals_pinocchio_frames(robot, random_configs):
    zero = np.zeros(7)
    for q in random_configs[:50]:
        kin = robot.update(q, zero)
        p, R, J = robot.reference_flange(q)
        np.testing.assert_allclose(kin.p, p, atol=1e-12)
        np.testing.assert_allclose(kin.R, R, atol=1e-12)
        np.testing.assert_allclose(kin.J, J, atol=1e-12)
        np.testing.assert_allclose(kin.origins, robot.joint_origins(q), atol=1e-12)
        for i, cap in enumerate(robot.description.capsules):
            Jb = robot.reference_point_jacobian(q, cap.link_index, cap.b)
            np.testing.assert_allclose(kin.capsules.J_B[i], Jb, atol=1e-12)


def test_quaternion_matches_rotation(robot, random_configs):
    for q in random_configs[:50]:
        kin = robot.update(q, np.zeros(7))
        w, x, y, z = kin.Q
        R = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )
        np.testing.assert_allclose(R, kin.R, atol=1e-12)
        assert abs(np.linalg.norm(kin.Q) - 1.0) < 1e-12 and w >= 0.0


def test_mass_matrix_contains_armature_and_is_spd(robot, random_configs):
    bare = RobotModel(armature=0.0)
    for q in random_configs[:20]:
        M = robot.update(q, np.zeros(7)).M
        np.testing.assert_allclose(M, M.T, atol=1e-14)
        assert np.linalg.eigvalsh(M).min() > 0.0
        np.testing.assert_allclose(M - bare.update(q, np.zeros(7)).M, 0.1 * np.eye(7), atol=1e-12)


def test_in_place_pass_equals_the_copying_one_bit_for_bit(robot, random_configs):
    for q in random_configs[:20]:
        M_copy, g_copy = robot.mass_and_gravity(q)
        M, g = robot.mass_and_gravity_in_place(q)
        assert M.flags.c_contiguous and np.array_equal(M, M.T)  # both triangles filled, exactly symmetric
        np.testing.assert_array_equal(M, M_copy)
        np.testing.assert_array_equal(g, g_copy)


def test_a_copied_model_makes_views_of_its_own_buffers(robot, random_configs):
    import copy
    import pickle

    q0, q1 = random_configs[0], random_configs[1]
    M0, g0 = (a.copy() for a in robot.mass_and_gravity_in_place(q0))
    for twin in (copy.deepcopy(robot), pickle.loads(pickle.dumps(robot))):
        M1, g1 = twin.mass_and_gravity_in_place(q1)
        np.testing.assert_array_equal(M1, robot.mass_and_gravity(q1)[0])  # the copy's own pass, not a stale array
        np.testing.assert_array_equal(g1, robot.mass_and_gravity(q1)[1])
        M, g = robot.mass_and_gravity_in_place(q0)
        np.testing.assert_array_equal(M, M0)  # the original's views still read the original's buffers
        np.testing.assert_array_equal(g, g0)
        assert not np.shares_memory(M, M1)


def test_nonlinear_effects_on_request(robot):
    q, dq = Q_START, np.full(7, 0.3)
    assert robot.update(q, dq).nle is None
    kin = robot.update(q, dq, with_nle=True)
    assert kin.nle is not None and np.linalg.norm(kin.nle - kin.g) > 1e-3  # Coriolis term is present


@pytest.mark.parametrize(
    ("q", "dq", "error", "match"),
    [
        (np.zeros(6), np.zeros(7), ShapeError, r"q: expected shape \(7,\)"),
        (np.zeros(7), np.zeros((7, 1)), ShapeError, r"dq: expected shape \(7,\)"),
        (np.array([np.nan] + [0.0] * 6), np.zeros(7), NonFiniteError, "q: expected finite"),
        (np.zeros(7), np.array([np.inf] + [0.0] * 6), NonFiniteError, "dq: expected finite"),
        ("abc", np.zeros(7), ShapeError, "numeric array"),
    ],
)
def test_bad_state_raises(robot, q, dq, error, match):
    with pytest.raises(error, match=match):
        robot.update(q, dq)


def test_bad_model_options_raise():
    with pytest.raises(ConfigError, match="armature"):
        RobotModel(armature=-1.0)
    with pytest.raises(ConfigError, match="tool_length"):
        RobotModel(tool_length=-0.1)
