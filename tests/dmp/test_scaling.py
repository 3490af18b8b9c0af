"""Spatial scaling (algorithm.md §3.4): R n_d = n for random, parallel and anti-parallel pairs; degenerate cases."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pliant.dmp.scaling import rotation_between, spatial_scaling
from pliant.errors import ConfigError

unit = (
    st.lists(st.floats(-1, 1, allow_nan=False), min_size=3, max_size=3)
    .map(np.array)
    .filter(lambda v: np.linalg.norm(v) > 1e-3)
    .map(lambda v: v / np.linalg.norm(v))
)
relation = st.sampled_from(["random", "parallel", "anti", "near-anti", "wb", "anti-wb"])


def _pair(n_d: np.ndarray, other: np.ndarray, rel: str) -> tuple[np.ndarray, np.ndarray]:
    ez = np.array([0.0, 0.0, 1.0])
    if rel == "parallel":
        return n_d, n_d.copy()
    if rel == "anti":
        return n_d, -n_d
    if rel == "near-anti":
        v = -n_d + 1e-7 * other
        return n_d, v / np.linalg.norm(v)
    if rel == "wb":
        return ez, other
    if rel == "anti-wb":
        return ez, -ez
    return n_d, other


def _check_rotation(r: np.ndarray) -> None:
    assert np.max(np.abs(r @ r.T - np.eye(3))) < 1e-12
    assert abs(np.linalg.det(r) - 1.0) < 1e-12


@settings(max_examples=150, deadline=None, derandomize=True)
@given(unit, unit, relation, st.sampled_from(["rot-wb", "rot-min"]))
def test_rotation_maps_nd_to_n(a: np.ndarray, b: np.ndarray, rel: str, method: str) -> None:
    n_d, n = _pair(a, b, rel)
    r = rotation_between(n_d, n, method)
    _check_rotation(r)
    assert np.linalg.norm(r @ n_d - n) < 1e-8


@settings(max_examples=100, deadline=None, derandomize=True)
@given(unit, unit)
def test_rot_wb_axis_is_closest_to_the_workbench_normal(n_d: np.ndarray, n: np.ndarray) -> None:
    """Among the axes that map n_d to n (all k ⊥ n − n_d), rot-wb picks the one nearest e_z."""
    if np.linalg.norm(n - n_d) < 1e-6 or np.linalg.norm(n + n_d) < 1e-6:
        return
    r = rotation_between(n_d, n, "rot-wb")
    w, v = np.linalg.eig(r)
    k = np.real(v[:, np.argmin(np.abs(w - 1))])
    p = (n - n_d) / np.linalg.norm(n - n_d)
    best = np.array([0.0, 0, 1]) - p[2] * p
    if np.linalg.norm(best) < 1e-6:
        return
    best /= np.linalg.norm(best)
    if np.linalg.norm(n_d - (best @ n_d) * best) < 1e-6:  # n_d along that axis: the documented rot-min fallback
        np.testing.assert_allclose(r, rotation_between(n_d, n, "rot-min"), atol=1e-12)
        return
    assert abs(abs(k @ best) - 1) < 1e-8


def test_scale_factor_and_kinds() -> None:
    y0d, gd = np.zeros(3), np.array([1.0, 0.0, 0.0])
    y0, g = np.array([1.0, 1.0, 1.0]), np.array([1.0, 3.0, 1.0])
    for kind in ("rot-wb", "rot-min"):
        s = spatial_scaling(y0d, gd, y0, g, kind)
        assert np.allclose(s @ (gd - y0d), g - y0, atol=1e-12)
        assert np.allclose(np.linalg.svd(s)[1], 2.0)
    assert np.array_equal(spatial_scaling(y0d, gd, y0, g, "none"), np.eye(3))
    s = spatial_scaling(np.zeros(3), np.array([1.0, 2.0, -4.0]), np.zeros(3), np.array([2.0, 1.0, 2.0]), "diag")
    assert np.allclose(np.diag(s), [2.0, 0.5, -0.5])


def test_degenerate_spans_give_identity_with_a_warning() -> None:
    with pytest.warns(UserWarning, match="S = I"):
        s = spatial_scaling(np.ones(3), np.ones(3), np.zeros(3), np.ones(3), "rot-wb")  # closed demo (0/0)
    assert np.array_equal(s, np.eye(3))
    with pytest.warns(UserWarning, match="new start and goal coincide"):
        s = spatial_scaling(np.zeros(3), np.ones(3), np.ones(3), np.ones(3), "rot-min")  # g = y0
    assert np.array_equal(s, np.eye(3))
    with pytest.warns(UserWarning, match="axis"):
        s = spatial_scaling(np.zeros(3), np.array([1.0, 0, 0]), np.zeros(3), np.array([2.0, 1, 1]), "diag")
    assert np.allclose(np.diag(s), [2.0, 1.0, 1.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        spatial_scaling(np.zeros(3), np.ones(3), np.zeros(3), 2 * np.ones(3), "rot-wb")


def test_bad_arguments() -> None:
    with pytest.raises(ConfigError):
        spatial_scaling(np.zeros(3), np.ones(3), np.zeros(3), np.ones(3), "rot-foo")
    with pytest.raises(ConfigError):
        rotation_between(np.zeros(3), np.ones(3))
