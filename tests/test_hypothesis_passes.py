"""Every property test runs twice: derandomized, and with the session's fresh seed (tests/conftest.py)."""

from __future__ import annotations

import pytest
from hypothesis import given, is_hypothesis_test
from hypothesis import strategies as st

_DRAWN: dict[str, list[int]] = {}


@given(st.integers(0, 2**62))
def test_draw(request: pytest.FixtureRequest, x: int) -> None:
    _DRAWN.setdefault(request.node.callspec.params["_hypothesis_pass"], []).append(x)


def test_every_property_test_runs_in_both_passes(request: pytest.FixtureRequest) -> None:
    passes: dict[str, set[str]] = {}
    for item in request.session.items:
        if isinstance(item, pytest.Function) and is_hypothesis_test(item.obj):
            passes.setdefault(item.nodeid.split("[")[0], set()).add(str(item.callspec.params.get("_hypothesis_pass")))
    assert passes
    assert all(p == {"derandomized", "fresh-seed"} for p in passes.values()), passes


def test_the_fresh_seed_pass_draws_other_examples() -> None:
    if set(_DRAWN) != {"derandomized", "fresh-seed"}:
        pytest.skip("test_draw was not selected in both passes")
    assert _DRAWN["derandomized"] != _DRAWN["fresh-seed"]
