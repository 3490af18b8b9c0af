"""Scenario configs: validation, overrides, registry errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pliant.avoidance.params import AvoidanceParams
from pliant.control.params import ControllerParams, SafetyParams
from pliant.dmp.params import DMPParams
from pliant.errors import ScenarioError
from pliant.perception.human import HumanWorker
from pliant.perception.sensor import PerceptionModel
from pliant.scenarios import config, registry
from pliant.scenarios.config import apply_overrides, validate
from pliant.sim.scene import PlantOptions

#: section -> the parameter dataclass it builds, and the fields a scenario sets elsewhere
SECTIONS = {
    "plant": (PlantOptions, {"floor"}),  # floor: the top-level ``workbench``
    "controller": (ControllerParams, set()),
    "dmp": (DMPParams, set()),
    "avoidance": (AvoidanceParams, set()),
    "safety": (SafetyParams, set()),
    "perception": (PerceptionModel, set()),
    "human": (HumanWorker, set()),
}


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
        ("obstacles.0.colour=red", r"obstacles\.0\.colour: unknown key; expected one of \[.*'detected', .*'motion'"),
        ("plant.timestep=-1", r"plant\.timestep: expected 0 < dt <= 0\.01 s, got -1\.0"),
        ("obstacles.0.motion.type=spiral", r"obstacles\.0\.motion\.type"),
    ],
)
def test_bad_overrides_say_what_was_expected(override, match):
    with pytest.raises(ScenarioError, match=match):
        registry.load("s1_three_spheres", [override])


def test_unknown_scenario():
    with pytest.raises(ScenarioError, match="unknown scenario 'nope'; expected one of"):
        registry.load("nope")


@pytest.mark.parametrize("section", sorted(SECTIONS))
def test_every_dataclass_field_is_a_config_key(section):
    """One field list: the section's keys are the dataclass's init fields (plus scenario-level extras)."""
    cls, elsewhere = SECTIONS[section]
    model = config.ScenarioConfig.model_fields[section].annotation
    model = next(a for a in getattr(model, "__args__", (model,)) if a is not type(None))
    wanted = {f.name for f in dataclasses.fields(cls) if f.init and not f.name.startswith("_")} - elsewhere
    assert wanted <= set(model.model_fields)
    assert set(model.model_fields) - wanted == set(model.EXTRA)


@pytest.mark.parametrize(
    ("override", "section", "field", "value"),
    [
        # the four human-worker fields that could not be set before, and the perception blackouts
        ("human.stature=1.9", "human", "stature", 1.9),
        ("human.max_body_speed=1.8", "human", "max_body_speed", 1.8),
        ("human.max_hand_speed=2.5", "human", "max_hand_speed", 2.5),
        ("human.work_direction=[0, 1, 0]", "human", "work_direction", [0.0, 1.0, 0.0]),
        ("perception.blackouts=[[1.0, 2.0]]", "perception", "blackouts", ((1.0, 2.0),)),
        ("plant.integrator=RK4", "plant", "integrator", "RK4"),
        ("plant.payload_offset=[0, 0, 0.1]", "plant", "payload_offset", (0.0, 0.0, 0.1)),
        ("controller.stiffness=[300, 300, 300, 50, 50, 50]", "controller", "stiffness", [300, 300, 300, 50, 50, 50]),
        ("dmp.c_sig=0.05", "dmp", "c_sig", 0.05),
        ("avoidance.self_collision=true", "avoidance", "self_collision", True),
        ("safety.stale_timeout=0.2", "safety", "stale_timeout", 0.2),
    ],
)
def test_set_reaches_the_parameter_dataclass(override, section, field, value):
    cfg = registry.load("s4_assembly", [override])
    kwargs = {"floor": cfg.workbench} if section == "plant" else {}
    params = getattr(cfg, section).to_params(**kwargs)
    assert isinstance(params, SECTIONS[section][0])
    got = getattr(params, field)
    if isinstance(got, np.ndarray):
        np.testing.assert_allclose(got, value)
    else:
        assert got == value


def test_every_field_of_every_dataclass_can_be_set_from_yaml():
    """Each init field of each parameter dataclass, set to its own default, validates (no field is left out)."""
    data = registry.default_config("s4_assembly")
    cfg = registry.load("s4_assembly")
    for section, (cls, elsewhere) in SECTIONS.items():
        section_model = getattr(cfg, section)
        for f in dataclasses.fields(cls):
            if f.init and not f.name.startswith("_") and f.name not in elsewhere:
                value = getattr(section_model, f.name)
                out = validate({**data, section: {**(data.get(section) or {}), f.name: value}})
                assert getattr(getattr(out, section), f.name) == value


@pytest.mark.parametrize(
    ("override", "match"),
    [
        ("controller.stifness=100", r"controller\.stifness: unknown key; expected one of \['advance_tolerance'"),
        ("human.statur=1.8", r"human\.statur: unknown key; expected one of \[.*'stature'"),
        ("task.0.goal.slot=1", r"task\.0\.goal\.slot: unknown key; expected one of \['conveyor_slot', 'point'\]"),
        ("obstacles.0.motion.speed=1", r"obstacles\.0\.motion\.speed: unknown key; expected one of \['a', 'amplitude'"),
        ("conveyor.colour=red", r"conveyor\.colour: unknown key; expected one of \['size', 'slots', 'start'"),
        ("video.width=640", r"video\.width: unknown key; expected one of \['camera', 'fps'\]"),
        ("checks.min_clearance=0.1", r"checks\.min_clearance: unknown key; expected one of \[.*'place_tolerance'"),
        ("plant.floor=false", r"plant\.floor: unknown key"),  # the workbench key sets it
        ("colour=red", r"colour: unknown key; expected one of \['avoidance', 'checks'"),
    ],
)
def test_unknown_keys_anywhere_list_the_allowed_ones(override, match):
    name = "s3_push" if override.startswith("obstacles") else "s4_assembly"
    with pytest.raises(ScenarioError, match=match):
        registry.load(name, [override])


@pytest.mark.parametrize(
    ("override", "match"),
    [
        ("controller.stiffness=[1, 2]", r"controller\.stiffness: expected 6 finite values"),
        ("controller.mode=fast", r"controller\.mode: expected one of \('pd_gravity', 'ideal'\)"),
        ("avoidance.kappa=-1", r"avoidance\.kappa: expected a finite number > 0"),
        ("dmp.n_kernels=1", r"dmp\.n_kernels: expected an integer >= 2"),
        ("safety.torque_limit_fraction=2", r"safety\.torque_limit_fraction: expected 0 < f <= 1"),
        ("perception.dropout=1.5", r"perception\.dropout: expected a probability in \[0, 1\]"),
        ("human.stature=3", r"human\.stature: expected a body height in \[1\.4, 2\.1\] m"),
        ("plant.timestep=0", r"plant\.timestep: expected 0 < dt <= 0\.01 s"),
        ("plant.integrator=leapfrog", r"plant\.integrator"),
    ],
)
def test_dataclass_validation_runs_at_load_and_names_the_key(override, match):
    with pytest.raises(ScenarioError, match=match):
        registry.load("s4_assembly", [override])


@pytest.mark.parametrize("name", registry.names())
def test_each_scenario_has_a_typed_checks_model(name):
    cfg = registry.load(name)
    model = registry.checks_model(name)
    assert type(cfg.checks) is model and issubclass(model, config.Checks)
    for field, info in model.model_fields.items():
        assert info.description, f"{name}.checks.{field}: state the threshold and its unit"
    with pytest.raises(ScenarioError, match=r"checks\.goal_tolerance: Input should be greater than 0"):
        registry.load(name, ["checks.goal_tolerance=0"])


def test_validate_picks_the_scenarios_checks_model_by_name():
    data = registry.default_config("s3_push")
    assert validate(data).checks.max_delay_to_ratio_100 == pytest.approx(0.31)
    with pytest.raises(ScenarioError, match=r"checks\.max_delay_to_ratio_10: unknown key"):
        validate({**data, "name": "my_own_scenario"})  # not registered: the base checks only


def test_motion_needs_its_fields():
    with pytest.raises(ScenarioError, match=r"motion type 'sinusoid' needs \['a', 'b'\]"):
        registry.load("s1_three_spheres", ["obstacles.0.motion={type: sinusoid, frequency: 1.0}"])


def test_physical_body_needs_a_region():
    with pytest.raises(ScenarioError, match="needs an ISO/TS 15066 region"):
        registry.load("s3_push", ["obstacles.1.region=null"])


# -- motion types take only their keys --------------------------------------------------------------
#: one complete motion per type
MOTIONS = {
    "static": {"type": "static", "position": [0.5, 0.0, 0.4]},
    "sinusoid": {"type": "sinusoid", "a": [0.5, 0, 0.4], "b": [0.5, 0, 0.8], "frequency": 0.1, "phase": 0.3},
    "centered": {
        "type": "centered",
        "center": [0.5, 0, 0.4],
        "amplitude": 0.2,
        "direction": [0, 0, 1],
        "frequency": 0.1,
    },
    "waypoints": {"type": "waypoints", "times": [0.0, 1.0], "points": [[0.5, 0, 0.4], [0.5, 0, 0.6]]},
    "conveyor": {"type": "conveyor", "position": [0.5, 0, 0.4], "velocity": [0, 0.1, 0], "t_start": 1.0, "t_stop": 3},
}
#: a value for each motion key (to put on a type that does not use it)
ANY_VALUE = {
    "position": [0.0, 0.0, 0.0], "a": [0.0, 0.0, 0.0], "b": [0.0, 0.0, 0.0], "center": [0.0, 0.0, 0.0],
    "direction": [0.0, 0.0, 1.0], "amplitude": 0.1, "frequency": 0.1, "phase": 0.5, "times": [0.0],
    "points": [[0.0, 0.0, 0.0]], "velocity": [0.0, 0.0, 0.0], "t_start": 1.0, "t_stop": 2.0,
}  # fmt: skip


def _with_motion(motion):
    data = registry.default_config("s3_push")
    data["obstacles"][0]["motion"] = motion
    return data


@pytest.mark.parametrize("kind", sorted(MOTIONS))
def test_each_motion_type_accepts_its_own_keys(kind):
    motion = {**MOTIONS[kind], "park_after": 5.0, "park_to": [2.0, 2.0, 1.0], "park_duration": 0.5}
    cfg = validate(_with_motion(motion))
    assert cfg.obstacles[0].motion.type == kind


@pytest.mark.parametrize(
    ("kind", "key"),
    [(kind, key) for kind in sorted(MOTIONS) for key in ANY_VALUE if key not in config.MOTION_KEYS[kind]],
)
def test_a_key_of_another_motion_type_is_an_error_naming_the_allowed_ones(kind, key):
    allowed = ["type", *config.MOTION_KEYS[kind], *config.PARK_KEYS]
    with pytest.raises(ScenarioError) as exc:
        validate(_with_motion({**MOTIONS[kind], key: ANY_VALUE[key]}))
    text = str(exc.value)
    assert f"obstacles.0.motion.{key}: motion type '{kind}' takes no key '{key}'; expected one of {allowed}" in text


def test_phase_on_a_centered_motion_is_refused():
    """The issue's case: a ``phase`` on a ``centered`` motion was accepted and silently ignored."""
    with pytest.raises(ScenarioError, match=r"obstacles\.0\.motion\.phase: motion type 'centered' takes no key"):
        registry.load("s1_three_spheres", ["obstacles.0.motion.phase=1.0"])


def test_motion_keys_cover_the_model():
    """Every key of MotionConfig belongs to a motion type (or parks), so none is accepted and then ignored."""
    used = {k for keys in config.MOTION_KEYS.values() for k in keys} | set(config.PARK_KEYS) | {"type"}
    assert used == set(config.MotionConfig.model_fields)


# -- scenario files -----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("spec", "is_name"),
    [
        ("s1_three_spheres", True),
        ("nope", True),
        ("my_cell.yaml", False),
        ("my_cell.YML", False),
        ("cells/my_cell", False),
        ("./s1_three_spheres", False),
    ],
)
def test_a_name_has_no_suffix_and_no_separator(spec, is_name):
    assert registry.is_name(spec) is is_name


def test_a_copied_shipped_file_loads_like_the_shipped_scenario(tmp_path):
    path = tmp_path / "copy.yaml"
    path.write_text(config.config_path("s3_push").read_text())
    cfg = registry.load(str(path), ["duration=3"])
    assert cfg.duration == 3.0 and type(cfg.checks) is registry.checks_model("s3_push")
    assert registry.report_module(cfg) is registry.module("s3_push")
    other = registry.load_file(path, ["name=my_push", "checks={}"])
    assert type(other.checks) is config.Checks and registry.report_module(other).NAME == "user"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("name: x\nduration: [1,\n", r"invalid YAML at line \d+, column \d+"),
        ("- 1\n- 2\n", "expected a YAML mapping at the top level, got list"),
        ("name: x\n", r"duration: Field required"),
    ],
)
def test_bad_scenario_files(tmp_path, text, match):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=match):
        registry.load(path)


def test_missing_scenario_file(tmp_path):
    with pytest.raises(ScenarioError, match=r"scenario file not found: expected a YAML file at .*absent\.yaml"):
        registry.load(str(tmp_path / "absent.yaml"))


def test_the_output_folder_is_checked_before_simulating(tmp_path, monkeypatch):
    from pliant.scenarios import runner

    def tripwire(*args, **kwargs):
        raise AssertionError("simulated before checking the output folder")

    monkeypatch.setattr(runner, "run_config", tripwire)
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ScenarioError, match="found a file in the way"):
        registry.run("s1_three_spheres", out_dir=blocker)
    with pytest.raises(ScenarioError, match="cannot write there"):
        registry.run_file(config.config_path("s1_three_spheres"), out_dir=blocker / "sub")


def test_an_unknown_body_region_fails_validation_as_it_would_fail_the_run():
    from pliant.errors import ScenarioError
    from pliant.scenarios.registry import load

    with pytest.raises(ScenarioError, match=r"obstacle 'hand'.*body region: expected one of"):
        load("s3_push", ["obstacles.1.region=elbow"])
    assert load("s3_push", ["obstacles.1.region=forearm"])  # an alias of lower_arm
