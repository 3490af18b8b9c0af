"""DMPParams: Table I defaults, docs/algorithm.md §3.3 defaults, and validation."""

from __future__ import annotations

import math

import pytest

from pliant.dmp import DMPParams
from pliant.errors import ConfigError, PliantError


def test_table_one_defaults() -> None:
    p = DMPParams()
    assert (p.alpha_z, p.beta_z, p.n_kernels, p.c_sig, p.a_sig) == (30.0, 7.5, 80, 0.07, 100.0)
    assert p.alpha_x == pytest.approx(math.log(100.0), rel=1e-15)
    assert p.c_e_value == 7.5  # docs/algorithm.md §3.3: c_e = β_z
    assert p.k_v_value(10.0) == 10.0  # docs/algorithm.md §3.3: k_v = τ0
    assert p.scaling == "rot-wb" and p.obstacle_q == "literal" and p.regression == "ridge"
    assert p.sigmoid_normalized  # τ = τ0 at zero error: a demonstration is reproduced at its own speed


def test_paper_literal_switch() -> None:
    p = DMPParams.paper_literal()
    assert p.c_e_value == 1.0 and p.k_v_value(10.0) == 1.0 and p.obstacle_q == "literal"
    assert p.regression == "lwr" and not p.sigmoid_normalized


@pytest.mark.parametrize(
    "kw",
    [
        {"alpha_z": -1.0},
        {"beta_z": 0.0},
        {"alpha_x": float("nan")},
        {"n_kernels": 0},
        {"n_kernels": 1},
        {"n_kernels": 10.5},
        {"c_sig": -0.07},
        {"a_sig": 0.0},
        {"c_e": -1.0},
        {"k_v": -2.0},
        {"scaling": "rot-xyz"},
        {"regression": "svm"},
        {"obstacle_q": "approx"},
        {"n_wb": (0.0, 0.0, 0.0)},
        {"n_wb": (1.0, 2.0)},
        {"ridge_lambda": -1.0},
        {"done_tol_p": 0.0},
    ],
)
def test_bad_parameters_raise_config_error(kw: dict) -> None:
    with pytest.raises(ConfigError) as info:
        DMPParams(**kw)
    assert isinstance(info.value, PliantError)
    assert "expected" in str(info.value)


def test_n_wb_is_normalised() -> None:
    assert DMPParams(n_wb=(0.0, 0.0, 2.0)).n_wb == (0.0, 0.0, 1.0)
