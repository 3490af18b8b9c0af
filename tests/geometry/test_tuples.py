"""The tuple kernels (geometry/_tuples.py) against the NumPy reference functions, and J_r by its closed form."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.geometry import _tuples as T
from pliant.geometry.quaternion import quat_error, quat_exp, quat_mul, quat_normalize, quat_to_rotmat, skew

RNG = np.random.default_rng(7)
VECTORS = [RNG.normal(size=3) * s for s in (1e-7, 1e-3, 0.5, 2.0, 3.0) for _ in range(4)]


def _mat(t: tuple[float, ...]) -> np.ndarray:
    return np.array(t).reshape(3, 3)


@pytest.mark.parametrize("e", VECTORS)
def test_jr_and_its_inverse_and_rate_match_the_closed_forms(e):
    th = float(np.linalg.norm(e))
    S = skew(e)
    a = 2.0 * np.sin(0.5 * th) ** 2 / th**2  # (1 - cos θ)/θ² without cancellation
    b = 1 / 6 - th**2 / 120 + th**4 / 5040 if th < 1e-2 else (th - np.sin(th)) / th**3
    jr = _mat(T.jr_t(*e))
    np.testing.assert_allclose(jr, np.eye(3) - a * S + b * S @ S, rtol=0, atol=1e-12)
    np.testing.assert_allclose(_mat(T.jr_inv_t(*e)) @ jr, np.eye(3), rtol=0, atol=1e-10)
    de, h = RNG.normal(size=3), 1e-6  # J̇_r by a central difference along e + s ė
    numeric = (_mat(T.jr_t(*(e + h * de))) - _mat(T.jr_t(*(e - h * de)))) / (2 * h)
    np.testing.assert_allclose(_mat(T.jr_dot_t(*e, *de)), numeric, rtol=0, atol=1e-7)


@pytest.mark.parametrize("r", VECTORS)
def test_quaternion_kernels_match_the_numpy_functions(r):
    a, b = quat_normalize(RNG.normal(size=4)), quat_normalize(RNG.normal(size=4))
    np.testing.assert_allclose(T.quat_exp_t(*r), quat_exp(r), rtol=0, atol=1e-15)
    np.testing.assert_allclose(T.quat_mul_t(tuple(a), tuple(b)), quat_mul(a, b), rtol=0, atol=1e-15)
    np.testing.assert_allclose(_mat(T.quat_to_rotmat_t(*a)), quat_to_rotmat(a), rtol=0, atol=1e-15)
    np.testing.assert_allclose(T.quat_error_t(a, b), quat_error(a, b), rtol=0, atol=1e-14)
    np.testing.assert_allclose(T.mv3_t(T.skew_t(*r), *b[1:]), np.cross(r, b[1:]), rtol=0, atol=1e-15)
    m1, m2 = RNG.normal(size=9), RNG.normal(size=9)
    np.testing.assert_allclose(_mat(T.mm3_t(tuple(m1), tuple(m2))), _mat(m1) @ _mat(m2), rtol=0, atol=1e-14)
