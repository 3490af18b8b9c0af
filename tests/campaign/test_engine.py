"""The campaign engine: the same table on 1 or 2 workers (a loopback Dask LocalCluster), resume, failures."""

from __future__ import annotations

import json
import math

import pytest

from pliant.campaign import engine
from pliant.campaign.engine import CampaignSpec, run_campaign
from pliant.errors import ConfigError

#: 20 short trials (1.5 s of the S1 reach each): the issue's CI size, cheap enough for every run.
SPEC = CampaignSpec("s1_three_spheres", 11, 20, ("proposed",), overrides=("duration=1.5",))


def _canonical(rows: list[dict]) -> str:
    return json.dumps(rows, sort_keys=True, default=str)  # NaN -> NaN: equal tables give equal text


@pytest.fixture(scope="module")
def serial() -> engine.CampaignResult:
    return run_campaign(SPEC, workers=1, progress=False)


def test_twenty_trials_through_a_local_dask_cluster_equal_the_serial_table_bit_for_bit(serial):
    dask = run_campaign(SPEC, workers=2, progress=False)
    assert dask.ran == serial.ran == 20
    assert [(r["trial"], r["controller"]) for r in dask.rows] == [(i, "proposed") for i in range(20)]
    assert not any(r["error"] for r in dask.rows)
    assert _canonical(dask.rows) == _canonical(serial.rows)
    print(f"\n20 runs: serial {serial.trials_per_minute:.0f}/min, 2 Dask workers {dask.trials_per_minute:.0f}/min")


def test_every_row_has_the_sampled_parameters_and_the_measures(serial):
    row = serial.rows[0]
    for key in ("seed", "n_obstacles", "max_obstacle_speed", "latency", "noise", "rate", "undetected_region"):
        assert key in row
    for key in ("min_clearance", "collision", "peak_force", "steady_force", "success", "goal_error"):
        assert key in row
    for key in ("completion_time", "path_deviation", "max_flange_speed", "pause_time", "faults"):
        assert key in row
    assert all(r["seed"] == 11 for r in serial.rows)
    assert all(math.isfinite(r["min_clearance"]) and math.isfinite(r["max_flange_speed"]) for r in serial.rows)


def test_resume_skips_the_runs_already_done_and_reruns_failed_ones(serial):
    done = [dict(r) for r in serial.rows[:18]]
    done[3]["error"] = "RuntimeError: it failed last time"
    again = run_campaign(SPEC, workers=1, progress=False, done=done)
    assert again.ran == 3  # trials 18, 19 and the failed 3
    assert _canonical(again.rows) == _canonical(serial.rows)


def test_a_failing_run_is_recorded_and_the_campaign_goes_on(monkeypatch):
    spec = CampaignSpec("s1_three_spheres", 0, 2, ("proposed",), overrides=("duration=0.2",))
    real = engine.trial_metrics

    def broken(log, report, path, tol):
        if log.config["name"].endswith("_0"):
            raise RuntimeError("metric exploded")
        return real(log, report, path, tol)

    monkeypatch.setattr(engine, "trial_metrics", broken)
    result = run_campaign(spec, workers=1, progress=False)
    assert [r["error"] for r in result.rows] == ["RuntimeError: metric exploded", ""]


def test_a_run_past_its_wall_clock_limit_is_recorded_as_timed_out(monkeypatch):
    monkeypatch.setattr(engine, "TRIAL_TIMEOUT", 0.0)
    spec = CampaignSpec("s1_three_spheres", 0, 1, ("proposed",), overrides=("duration=1.0",))
    (row,) = run_campaign(spec, workers=1, progress=False).rows
    assert row["error"].startswith("RunTimeout:")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"trials": 0}, r"--trials: expected an integer >= 1, got 0"),
        ({"controllers": ("proposed", "psychic")}, r"controller 'psychic': expected one of compliant, stiff"),
    ],
)
def test_bad_specs_are_config_errors(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        CampaignSpec(
            **({"scenario": "s1_three_spheres", "seed": 0, "trials": 1, "controllers": ("proposed",)} | kwargs)
        )


def test_an_unreachable_scheduler_is_a_config_error():
    with pytest.raises(ConfigError, match=r"--scheduler tcp://127\.0\.0\.1:9: expected a reachable Dask scheduler"):
        run_campaign(SPEC, scheduler="tcp://127.0.0.1:9", progress=False)
