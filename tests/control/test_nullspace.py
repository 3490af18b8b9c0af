"""Nullspace identities (docs/algorithm.md §5.2-5.4): J Z^T = 0, J M^-1 tau_n = 0, z_4 = 0, continuity."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.control._kernels import null_vector
from pliant.control.nullspace import NullspaceDamping


def test_dynamic_consistency_on_random_configurations(robot, random_configs):
    rng = np.random.default_rng(3)
    ns = NullspaceDamping(10.0)
    for q in random_configs:
        dq = rng.normal(0.0, 0.5, 7)
        kin = robot.update(q, dq)
        terms = ns.torque(kin, rng.normal(0.0, 0.5, 7))
        Z, column = ns.basis(kin)
        assert np.linalg.norm(kin.J @ Z) < 1e-9
        assert np.linalg.norm(kin.J @ np.linalg.solve(kin.M, terms.tau)) < 1e-9
        assert terms.column == column != 3  # never joint 4
        assert abs(Z[column]) == pytest.approx(1.0)


def test_null_vector_equals_svd_and_joint4_component_vanishes(robot, random_configs):
    z = np.empty(7)
    for q in random_configs:
        J = robot.update(q, np.zeros(7)).J
        null_vector(J, z, np.empty((6, 6)))
        z_svd = np.linalg.svd(J)[2][-1]
        assert abs(abs(z @ z_svd) - 1.0) < 1e-9
        assert abs(z[3]) < 1e-9


@pytest.mark.parametrize("joint", [1, 3, 5])
@pytest.mark.parametrize("angle", [0.0, 1e-6, 1e-3, 1e-2])
def test_singular_configurations_stay_consistent(robot, joint, angle):
    q = np.array([0.2, 0.6, -0.3, -1.4, 0.4, 1.0, 0.1])
    q[joint] = angle
    kin = robot.update(q, np.full(7, 0.1))
    ns = NullspaceDamping(10.0)
    tau = ns.torque(kin, np.full(7, 0.2)).tau
    Z, _ = ns.basis(kin)
    assert np.all(np.isfinite(tau))
    assert np.linalg.norm(kin.J @ Z) < 1e-9 * max(1.0, np.linalg.norm(Z))
    assert np.linalg.norm(kin.J @ np.linalg.solve(kin.M, tau)) < 1e-9


def test_torque_is_continuous_along_a_path(robot):
    """Z = z / z_k* keeps tau_n continuous even where k* switches (|Z| = |z|_2 / |z|_inf)."""
    ns = NullspaceDamping(10.0)
    qa = np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
    qb = np.array([1.2, -0.4, 1.5, -0.6, -1.2, 0.5, 0.8])
    prev, cols = None, set()
    for s in np.linspace(0.0, 1.0, 2001):
        kin = robot.update((1 - s) * qa + s * qb, np.full(7, 0.1))
        tau, column = ns.torque(kin, np.zeros(7))
        cols.add(column)
        if prev is not None:
            assert np.abs(tau - prev).max() < 0.05
        prev = tau
    assert len(cols) >= 2  # the path does switch the column


def test_damping_is_dissipative(robot, random_configs):
    """With dq_obs = 0 the nullspace torque never injects power: dq^T tau_n <= 0."""
    rng = np.random.default_rng(5)
    ns = NullspaceDamping(10.0)
    for q in random_configs[:100]:
        dq = rng.normal(0.0, 1.0, 7)
        assert dq @ ns.torque(robot.update(q, dq), np.zeros(7)).tau <= 1e-12


def test_unit_basis_changes_only_the_gain(robot):
    q = np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
    kin = robot.update(q, np.full(7, 0.3))
    a, b = NullspaceDamping(10.0, "max"), NullspaceDamping(10.0, "unit")
    ta, tb = a.torque(kin, np.zeros(7)).tau, b.torque(kin, np.zeros(7)).tau
    c = np.linalg.norm(a.basis(kin)[0]) / np.linalg.norm(b.basis(kin)[0])
    np.testing.assert_allclose(ta, tb / c**2, atol=1e-10)
