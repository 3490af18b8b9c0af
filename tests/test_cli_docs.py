"""docs/scenarios.md is generated from the config models: the committed file is what the generator writes now."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from pliant.scenarios import config, schema_doc

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"
#: ObstacleConfig keys still without a Field description (the obstacle-shape work owns that model)
UNDESCRIBED_OBSTACLE_KEYS = {"name"}


def test_the_committed_docs_are_generated_from_the_models():
    assert DOC.read_text(encoding="utf-8") == schema_doc.render(), (
        "docs/scenarios.md is out of date: run python scripts/gen_scenario_docs.py"
    )


def test_a_changed_model_changes_the_docs(monkeypatch):
    """The comparison above can fail: a new description or default shows up in the generated text."""
    before = schema_doc.render()
    info = config.VideoConfig.model_fields["fps"]
    monkeypatch.setattr(info, "description", "frames per second, changed [1/s]")
    assert schema_doc.render() != before and "frames per second, changed" in schema_doc.render()


def _rows(text: str, section: str) -> set[str]:
    """The keys of the table under ``### `section```."""
    lines = text.split(f"### `{section}`\n", 1)[1].split("\n#", 1)[0].splitlines()
    return {line.split("`")[1] for line in lines if line.startswith("| `")}


@pytest.mark.parametrize(
    ("section", "model"),
    [
        ("plant", config.PlantConfig),
        ("controller", config.ControllerConfig),
        ("dmp", config.DMPConfig),
        ("avoidance", config.AvoidanceConfig),
        ("safety", config.SafetyConfig),
        ("perception", config.PerceptionConfig),
        ("human", config.HumanConfig),
        ("obstacles[]", config.ObstacleConfig),
        ("obstacles[].motion", config.MotionConfig),
        ("task[]", config.MovementConfig),
        ("task[].goal", config.GoalConfig),
        ("pushes[]", config.PushConfig),
        ("conveyor", config.ConveyorConfig),
        ("video", config.VideoConfig),
        ("checks", config.Checks),
    ],
)
def test_every_key_is_documented_with_a_description(section, model):
    text = schema_doc.render()
    assert _rows(text, section) == set(model.model_fields)
    table = text.split(f"### `{section}`\n", 1)[1].split("\n#", 1)[0]
    for key in model.model_fields:
        if model is config.ObstacleConfig and key in UNDESCRIBED_OBSTACLE_KEYS:
            continue
        row = next(line for line in table.splitlines() if line.startswith(f"| `{key}` |"))
        assert row.rstrip().endswith("|") and not row.endswith("| — |"), f"{section}.{key}: no description"


def test_the_parameter_sections_take_the_dataclass_docstrings():
    """Each dataclass field's ``Attributes:`` entry is its description, so the two cannot drift apart."""
    text = schema_doc.render()
    for model in (config.ControllerConfig, config.DMPConfig, config.AvoidanceConfig, config.HumanConfig):
        attrs = schema_doc.parse_attributes(model.PARAMS.__doc__ or "")
        for f in dataclasses.fields(model.PARAMS):
            if f.init and not f.name.startswith("_"):
                assert f.name in attrs, f"{model.PARAMS.__name__}.{f.name}: undocumented in its docstring"
                assert attrs[f.name].split()[0] in text


def test_units_and_defaults_are_shown():
    text = schema_doc.render()
    assert "| `duration` | float | **required** | `s` |" in text
    assert "| `c_sig` | float | `0.07` | `m` |" in text
    assert "| `t_stop` | float | `.inf` | `s` |" in text
    assert "| `centered` | **`center`**, **`amplitude`**, **`direction`**, **`frequency`** |" in text
