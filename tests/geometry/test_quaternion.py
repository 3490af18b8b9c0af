"""Quaternion conventions of docs/algorithm.md §1.2-1.3: log/exp, errors, rotation matrices, J_r, J_r⁻¹, J̇_r."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pliant.errors import QuaternionError, ShapeError
from pliant.geometry.quaternion import (
    jr,
    jr_dot,
    jr_inv,
    make_continuous,
    quat_conj,
    quat_error,
    quat_error_nb,
    quat_exp,
    quat_exp_nb,
    quat_log,
    quat_log_nb,
    quat_mul,
    quat_mul_nb,
    quat_normalize,
    quat_to_rotmat,
    quat_to_rotmat_nb,
    rotmat_to_quat,
    skew,
    slerp,
)

RNG = np.random.default_rng(7)
vec3 = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).map(np.array)


def _rand_quats(n: int) -> np.ndarray:
    return quat_normalize(RNG.normal(size=(n, 4)))


def _rotvecs(n: int, max_angle: float) -> np.ndarray:
    """Random rotation vectors with angles in [0, max_angle], including tiny ones around the series switches."""
    axes = RNG.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    ang = RNG.uniform(0.0, max_angle, n)
    ang[:6] = [0.0, 1e-9, 1e-6 * (1 - 1e-9), 1e-6, 1e-2 * (1 - 1e-12), 1e-2]
    return axes * ang[:, None]


def test_log_exp_round_trip() -> None:
    r = _rotvecs(200, 0.5 * np.pi * 0.999)  # ‖log‖ = θ/2 < π/2
    assert np.max(np.abs(quat_log(quat_exp(r)) - r)) < 1e-12
    q = _rand_quats(200)
    back = quat_exp(quat_log(q))
    # exp(log Q) = Q up to the shortest-path sign.
    assert np.max(np.min([np.abs(back - q).max(1), np.abs(back + q).max(1)], axis=0)) < 1e-12


def test_rotation_vector_convention() -> None:
    # 2 log(Q) is θk with θ ∈ [0, π]: a rotation of 0.7 rad about z.
    q = np.array([np.cos(0.35), 0.0, 0.0, np.sin(0.35)])
    assert np.allclose(2 * quat_log(q), [0, 0, 0.7], atol=1e-15)
    assert np.allclose(2 * quat_log(-q), [0, 0, 0.7], atol=1e-15)


def test_q_and_minus_q_give_the_same_error() -> None:
    a, b = _rand_quats(100), _rand_quats(100)
    e = quat_error(a, b)
    for s1, s2 in ((-1, 1), (1, -1), (-1, -1)):
        assert np.max(np.abs(quat_error(s1 * a, s2 * b) - e)) < 1e-12
    assert np.all(np.linalg.norm(e, axis=1) <= np.pi + 1e-12)


def test_error_is_the_rotation_vector_of_the_relative_rotation() -> None:
    a, b = _rand_quats(50), _rand_quats(50)
    e = quat_error(a, b)
    r_rel = quat_to_rotmat(a) @ np.swapaxes(quat_to_rotmat(b), -1, -2)
    r_e = quat_to_rotmat(quat_exp(0.5 * e))
    assert np.max(np.abs(r_rel - r_e)) < 1e-12


def test_numba_versions_match_numpy() -> None:
    a, b = _rand_quats(20), _rand_quats(20)
    for qa, qb in zip(a, b, strict=True):
        assert np.allclose(quat_mul_nb(qa, qb), quat_mul(qa, qb), atol=1e-15)
        assert np.allclose(quat_log_nb(qa), quat_log(qa), atol=1e-15)
        assert np.allclose(quat_error_nb(qa, qb), quat_error(qa, qb), atol=1e-14)
        assert np.allclose(quat_to_rotmat_nb(qa), quat_to_rotmat(qa), atol=1e-15)
        r = quat_log(qa)
        assert np.allclose(quat_exp_nb(r), quat_exp(r), atol=1e-15)


def test_rotmat_round_trip_and_vector_rotation() -> None:
    q = _rand_quats(300)
    q[:4] = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]  # each Shepperd branch
    back = rotmat_to_quat(quat_to_rotmat(q))
    q_pos = np.where(q[:, :1] < 0, -q, q)
    assert np.max(np.abs(back - q_pos)) < 1e-12
    v = RNG.normal(size=(300, 3))
    rotated = quat_mul(quat_mul(q, np.concatenate((np.zeros((300, 1)), v), 1)), quat_conj(q))[:, 1:]
    assert np.max(np.abs(rotated - np.einsum("kij,kj->ki", quat_to_rotmat(q), v))) < 1e-12


def test_jr_and_inverse_are_inverses() -> None:
    for e in _rotvecs(300, 3.1):
        assert np.max(np.abs(jr(e) @ jr_inv(e) - np.eye(3))) < 1e-12


def test_coefficients_are_continuous_at_the_series_switches() -> None:
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    de = np.array([0.2, 0.7, -0.4])
    for th in (1e-6, 1e-2):
        lo, hi = axis * th * (1 - 1e-12), axis * th * (1 + 1e-12)
        assert np.max(np.abs(jr(lo) - jr(hi))) < 1e-13
        assert np.max(np.abs(jr_inv(lo) - jr_inv(hi))) < 1e-13
        assert np.max(np.abs(jr_dot(lo, de) - jr_dot(hi, de))) < 1e-12


@pytest.mark.parametrize("scale", [1e-7, 3e-3, 0.5, 2.5])
def test_jr_maps_minus_edot_to_angular_velocity(scale: float) -> None:
    """For Q(t) = exp(−½ e(t)) ⊗ Q_g, ω = −J_r(e) ė (docs/algorithm.md §1.3); checked against Q̇ = ½ [0, ω] ⊗ Q."""
    qg = _rand_quats(1)[0]
    e0, de = scale * np.array([0.6, -0.3, 0.7]), np.array([0.4, 0.5, -0.2])
    h = 1e-6

    def q_of(t: float) -> np.ndarray:
        return quat_mul(quat_exp(-0.5 * (e0 + t * de)), qg)

    dq = (q_of(h) - q_of(-h)) / (2 * h)
    omega_fd = 2 * quat_mul(dq, quat_conj(q_of(0.0)))[1:]
    assert np.max(np.abs(omega_fd - (-jr(e0) @ de))) < 1e-8


@pytest.mark.parametrize("scale", [0.0, 1e-7, 3e-3, 0.5, 2.5])
def test_jr_dot_matches_finite_differences(scale: float) -> None:
    e0, de = scale * np.array([0.6, -0.3, 0.7]), np.array([0.4, 0.5, -0.2])
    h = 1e-6
    fd = (jr(e0 + h * de) - jr(e0 - h * de)) / (2 * h)
    assert np.max(np.abs(fd - jr_dot(e0, de))) < 1e-8


@settings(max_examples=100, deadline=None, derandomize=True)
@given(vec3, vec3)
def test_jr_dot_hypothesis(e: np.ndarray, de: np.ndarray) -> None:
    e = 3.0 * e
    h = 1e-6
    fd = (jr(e + h * de) - jr(e - h * de)) / (2 * h)
    assert np.max(np.abs(fd - jr_dot(e, de))) < 1e-7


def test_slerp_endpoints_and_constant_speed() -> None:
    q0, q1 = _rand_quats(2)
    s = np.linspace(0, 1, 11)
    path = slerp(q0, q1, s)
    assert np.max(np.abs(quat_error(path[0], q0))) < 1e-12
    assert np.max(np.abs(quat_error(path[-1], q1))) < 1e-12
    steps = np.linalg.norm(quat_error(path[1:], path[:-1]), axis=1)
    assert np.ptp(steps) < 1e-12
    assert abs(steps.sum() - np.linalg.norm(quat_error(q1, q0))) < 1e-12


def test_make_continuous_flips_signs() -> None:
    seq = slerp(_rand_quats(1)[0], _rand_quats(1)[0], np.linspace(0, 1, 50))
    signs = RNG.choice([-1.0, 1.0], 50)
    fixed = make_continuous(seq * signs[:, None])
    assert np.all(np.sum(fixed[1:] * fixed[:-1], axis=1) > 0)
    assert np.allclose(np.abs(np.sum(fixed * seq, axis=1)), 1.0)


def test_skew_is_the_cross_product() -> None:
    v, u = RNG.normal(size=3), RNG.normal(size=3)
    assert np.allclose(skew(v) @ u, np.cross(v, u), atol=1e-15)


def test_bad_inputs_raise() -> None:
    with pytest.raises(ShapeError):
        quat_mul(np.zeros(3), np.zeros(4))
    with pytest.raises(QuaternionError):
        quat_normalize([1.0, 0.1, 0.0, 0.0], tol=1e-3)
    with pytest.raises(QuaternionError):
        quat_normalize([0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ShapeError):
        jr([1.0, 2.0])
