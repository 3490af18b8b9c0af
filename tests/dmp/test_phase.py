"""Phase (eq. 3) and sigmoid time scaling (eq. 4) against docs/algorithm.md §3.2."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pliant.dmp.phase import phase, phase_step, time_scale, time_scale_rate

TABLE = [
    (0.0, 1.000912),
    (0.03, 1.018),
    (0.05, 1.135),
    (0.07, 2.0),
    (0.08, 3.72),
    (0.10, 21.1),
    (0.12, 149),
    (0.15, 2982),
]


@pytest.mark.parametrize(("err", "ratio"), TABLE)
def test_spec_table(err: float, ratio: float) -> None:
    got = time_scale(err, 1.0, 100.0, 0.07, False)
    assert got == pytest.approx(ratio, rel=3e-3)  # printed to 3–4 significant digits


def test_normalised_sigmoid_is_exact_at_zero() -> None:
    assert time_scale(0.0, 10.0, 100.0, 0.07, True) == pytest.approx(10.0, rel=1e-15)


def test_clamp_keeps_tau_finite() -> None:
    big = time_scale(1e6, 10.0, 100.0, 0.07, False)
    assert math.isfinite(big) and big == pytest.approx(10.0 * (1 + math.exp(50.0)), rel=1e-12)
    assert time_scale_rate(np.array([1e6, 0, 0]), np.array([1.0, 0, 0]), 10.0, 100.0, 0.07, False) == 0.0


def test_rate_matches_finite_differences() -> None:
    e0, de = np.array([0.03, -0.05, 0.02]), np.array([0.4, 0.1, -0.3])
    h = 1e-7
    for norm in (False, True):
        fd = (
            time_scale(float(np.linalg.norm(e0 + h * de)), 10.0, 100.0, 0.07, norm)
            - time_scale(float(np.linalg.norm(e0 - h * de)), 10.0, 100.0, 0.07, norm)
        ) / (2 * h)
        assert time_scale_rate(e0, de, 10.0, 100.0, 0.07, norm) == pytest.approx(fd, rel=1e-6)


def test_phase_decay() -> None:
    assert phase(10.0, 10.0, math.log(100.0)) == pytest.approx(0.01, rel=1e-14)
    x = 1.0
    for _ in range(1000):
        x = phase_step(x, 1e-2, 10.0, math.log(100.0))
    assert x == pytest.approx(0.01, rel=1e-12)
