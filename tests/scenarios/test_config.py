"""Scenario configs: validation, overrides, registry errors."""

from __future__ import annotations

import pytest

from pliant.errors import ScenarioError
from pliant.scenarios import registry
from pliant.scenarios.config import apply_overrides, validate


@pytest.mark.parametrize("name", registry.names())
def test_shipped_configs_validate(name):
    cfg = registry.load(name)
    assert cfg.name == name and cfg.duration > 0


def test_override_nested_list_and_mapping():
    data = registry.default_config("s1_three_spheres")
    out = apply_overrides(data, ["obstacles.1.radius=0.2", "plant.control_dt=0.003", "dmp.k_v=1.0"])
    assert out["obstacles"][1]["radius"] == 0.2 and out["plant"]["control_dt"] == 0.003 and out["dmp"]["k_v"] == 1.0
    assert data["obstacles"][1]["radius"] == 0.09  # the original is untouched
    assert validate(out).obstacles[1].radius == 0.2


@pytest.mark.parametrize(
    ("override", "match"),
    [
        ("obstacles.9.radius=1", "list index below 3"),
        ("duration", "key.sub=value"),
        ("duration.x=1", "is a value"),
        ("obstacles.0.colour=red", r"obstacles\.0\.colour: Extra inputs"),
        ("plant.timestep=-1", r"plant\.timestep: Input should be greater than 0"),
        ("obstacles.0.motion.type=spiral", r"obstacles\.0\.motion\.type"),
    ],
)
def test_bad_overrides_say_what_was_expected(override, match):
    with pytest.raises(ScenarioError, match=match):
        registry.load("s1_three_spheres", [override])


def test_unknown_scenario():
    with pytest.raises(ScenarioError, match="unknown scenario 'nope'; expected one of"):
        registry.load("nope")


def test_unknown_parameter_section_key_is_a_scenario_error():
    cfg = registry.load("s1_three_spheres", ["controller.stifness=100"])
    from pliant.scenarios.build import build

    with pytest.raises(ScenarioError, match=r"controller\.stifness: unknown key"):
        build(cfg)


def test_motion_needs_its_fields():
    with pytest.raises(ScenarioError, match=r"motion type 'sinusoid' needs \['a', 'b'\]"):
        registry.load("s1_three_spheres", ["obstacles.0.motion={type: sinusoid, frequency: 1.0}"])


def test_physical_body_needs_a_region():
    with pytest.raises(ScenarioError, match="needs an ISO/TS 15066 region"):
        registry.load("s3_push", ["obstacles.1.region=null"])
