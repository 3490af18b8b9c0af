"""Fixtures of the DMP tests."""

from __future__ import annotations

import pytest
from dmp_testdata import make_demo

from pliant.dmp import Demonstration, DMPParams, VirtualDMP


@pytest.fixture(scope="session")
def demo() -> Demonstration:
    return make_demo()


@pytest.fixture()
def dmp(demo: Demonstration) -> VirtualDMP:
    return VirtualDMP.learn(demo, DMPParams())
