"""The harmonic-mean metric (eqs. 11-13): properties (hypothesis), gradient vs FD, and the kernel vs it."""

from __future__ import annotations

import numpy as np
import pytest
from avoidance_chain import RandomChain, clear_scene
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pliant.avoidance.metric import harmonic_metric
from pliant.avoidance.params import AvoidanceParams
from pliant.avoidance.signal import AvoidanceField, is_finite_signal
from pliant.errors import ConfigError, ShapeError
from pliant.geometry.obstacles import Obstacles

W = np.array([1.0, 1.0, 2.0, 2.0, 2.0, 2.0])
SETTINGS = settings(max_examples=150, deadline=None, derandomize=True)


def _table(nonneg: bool = True):
    lo = 0.0 if nonneg else -1.0
    elems = st.one_of(st.just(0.0), st.floats(lo, 2.0, allow_nan=False, allow_infinity=False))
    return st.integers(1, 6).flatmap(lambda n: arrays(np.float64, (6, n), elements=elems))


@SETTINGS
@given(_table(nonneg=False))
def test_m_positive_iff_every_distance_positive(d: np.ndarray) -> None:
    m, grad = harmonic_metric(d, W)
    assert (m > 0.0) == bool(np.all(d > 0.0))
    assert np.all(np.isfinite(grad))


@SETTINGS
@given(_table(), st.floats(1e-3, 1e3))
def test_m_is_homogeneous_of_degree_one(d: np.ndarray, lam: float) -> None:
    d = d + 1e-3
    m, grad = harmonic_metric(d, W)
    m2, _ = harmonic_metric(lam * d, W)
    assert m2 == pytest.approx(lam * m, rel=1e-12)
    assert np.sum(d * grad) == pytest.approx(m, rel=1e-12)  # Euler: Σ d ∂m/∂d = m


@SETTINGS
@given(_table(nonneg=False), st.integers(0, 8))
def test_floored_metric_is_finite_and_bounded(d: np.ndarray, slots: int) -> None:
    m, grad = harmonic_metric(d, W, n_slots=slots, d_max=0.38, d_min=1e-3)
    assert 1e-3 <= m <= 0.38 and np.all(np.isfinite(grad))


def test_penetration_counts_as_contact() -> None:
    """The plain mean of (-1, 0.5) would be 2 > 0; a penetration must give m = 0 instead."""
    m, grad = harmonic_metric([[-1.0], [0.5]], [1.0, 1.0])
    assert m == 0.0 and np.all(grad == 0.0)


def test_gradient_matches_fd_and_closed_form() -> None:
    rng = np.random.default_rng(0)
    d = rng.uniform(0.01, 0.5, (6, 4))
    _, grad = harmonic_metric(d, W, n_slots=6, d_max=0.38, d_min=1e-3)
    fd = np.zeros_like(d)
    for idx in np.ndindex(d.shape):
        e = np.zeros_like(d)
        e[idx] = 1e-7
        fd[idx] = (
            harmonic_metric(d + e, W, n_slots=6, d_max=0.38)[0] - harmonic_metric(d - e, W, n_slots=6, d_max=0.38)[0]
        ) / 2e-7
    np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-12)
    assert np.all(grad[d >= 0.38] == 0.0) and np.any(d >= 0.38)
    # Dominant pair: ∂m/∂d -> N W / w_i (docs/algorithm.md §6.4), here 4 * 10 / 2 = 20.
    tiny = np.full((6, 4), 0.38)
    tiny[3, 1] = 1e-9
    assert harmonic_metric(tiny, W, d_max=0.38)[1][3, 1] == pytest.approx(20.0, rel=1e-6)
    # Absent slots count H = d_max: all saturated gives m = d_max whatever N.
    assert harmonic_metric(np.full((6, 2), 1.0), W, n_slots=10, d_max=0.38)[0] == pytest.approx(0.38)


def test_metric_input_errors() -> None:
    with pytest.raises(ShapeError):
        harmonic_metric(np.ones((6, 2)), W[:5])
    with pytest.raises(ShapeError):
        harmonic_metric(np.ones((6, 2)), W, pairs=np.array([[True, False]] * 6))
    with pytest.raises(ConfigError):
        harmonic_metric(np.ones((6, 2)), W, d_max=0.1, d_min=0.2)


def test_kernel_metric_equals_reference_on_its_pair_table(chain: RandomChain) -> None:
    """The fused one-pass kernel's m equals eqs. (11)-(13) evaluated on its own (verified) distances."""
    rng = np.random.default_rng(4)
    for slots in (0, 40):
        params = AvoidanceParams(self_collision=True, obstacle_slots=slots)
        field = AvoidanceField(params, np.ones(7))
        for trial in range(10):
            q = rng.uniform(-2, 2, 7)
            ob = clear_scene(chain, q, 1 + 2 * trial, rng)
            kin = chain.kin(q)
            table = field.pair_table(kin, ob)
            scale = np.where(np.array(table.kinds) == "plane", params.rho / 0.3, 1.0)
            pairs = np.isfinite(table.distance)
            dp = np.where(pairs, table.distance * scale, 1.0)
            m_ref, grad_ref = harmonic_metric(dp, W, pairs=pairs, n_slots=slots, d_max=params.rho, d_min=params.d_min)
            sig = field.evaluate(kin, ob)
            assert sig.m == pytest.approx(m_ref, rel=1e-12)
            qdc = np.einsum("ij,ijk->k", grad_ref * scale[None, :], table.gradient)
            np.testing.assert_allclose(sig.dm_dq, qdc, rtol=1e-10, atol=1e-14)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(
    arrays(np.float64, (4, 3), elements=st.floats(-2, 2)),
    arrays(np.float64, (4,), elements=st.floats(0, 0.5)),
    st.sampled_from(["B'", "A", "L"]),
)
def test_field_outputs_finite_for_any_finite_input(c: np.ndarray, r: np.ndarray, law: str) -> None:
    chain = RandomChain(7)
    q = np.array([0.3, -0.6, 0.4, 1.1, -0.2, 0.5, 0.1])
    kin = chain.kin(q)
    c = c.copy()
    c[0] = kin.capsules.A[2]  # one centre exactly on an axis endpoint
    ob = Obstacles(
        sphere_centers=c,
        sphere_radii=r,
        plane_points=[c[1]],
        plane_normals=[[0.0, 0.0, 1.0]],
        capsule_A=[c[2]],
        capsule_B=[c[2]],
        capsule_radii=[r[3]],
    )
    field = AvoidanceField(AvoidanceParams(law=law, self_collision=True), np.ones(7))  # type: ignore[arg-type]
    sig = field.evaluate(kin, ob)
    assert is_finite_signal(sig) and np.isfinite(sig.d_min)
    assert np.all(np.abs(sig.dq_obs) <= 0.5 + 1e-12)
