"""Kernel centres/widths (docs/algorithm.md §3.1), forcing term (eq. 17), LWR and ridge regression."""

from __future__ import annotations

import math

import numpy as np

from pliant.dmp.basis import (
    SAMPLES_PER_KERNEL,
    basis,
    densify_target,
    forcing,
    kernel_centres,
    kernel_widths,
    lwr_weights,
    ridge_weights,
)


def test_centres_are_the_phase_at_uniform_times() -> None:
    ax = math.log(100.0)
    c = kernel_centres(80, ax)
    t = np.linspace(0, 1, 80)
    assert np.allclose(c, np.exp(-ax * t), rtol=1e-15)
    h = kernel_widths(c)
    assert np.allclose(h[:-1], 1 / np.diff(c) ** 2) and h[-1] == h[-2]


def test_forcing_matches_the_formula() -> None:
    rng = np.random.default_rng(0)
    c = kernel_centres(10, 3.0)
    h = kernel_widths(c)
    w = rng.normal(size=(10, 2))
    x = np.array([0.7])
    psi = np.exp(-h * (x[0] - c) ** 2)
    expected = x[0] * (psi @ w) / (psi.sum() + 1e-12)
    assert np.allclose(forcing(x, w, c, h)[0], expected, rtol=1e-14)
    assert basis(x, c, h).shape == (1, 10)


def test_regressions_reproduce_a_smooth_target() -> None:
    ax = math.log(100.0)
    t = np.linspace(0, 1, 2001)
    x = np.exp(-ax * t)
    f = np.column_stack((np.sin(2 * np.pi * t) * 50, 30 * t * (1 - t)))
    c = kernel_centres(80, ax)
    h = kernel_widths(c)
    for w in (lwr_weights(x, f, c, h), ridge_weights(x, f, c, h, 1e-10)):
        err = forcing(x, w, c, h) - f
        # Relative RMS error of the fit (the target scale is ~35).
        assert np.sqrt(np.mean(err**2)) / np.sqrt(np.mean(f**2)) < 2e-2


def test_sparse_targets_are_resampled_and_dense_ones_kept() -> None:
    t = np.linspace(0.0, 2.0, 21)
    f = np.column_stack((t**3, np.sin(t)))
    tt, ff = densify_target(t, f, 80)
    assert len(tt) == SAMPLES_PER_KERNEL * 80 and tt[0] == 0.0 and tt[-1] == 2.0
    assert np.allclose(ff[:, 0], tt**3, atol=1e-3)  # a cubic spline through a cubic (not-a-knot ends)
    dense = np.linspace(0.0, 2.0, SAMPLES_PER_KERNEL * 80)
    td, fd = densify_target(dense, dense[:, None], 80)
    assert td is dense and fd.shape == (len(dense), 1)
