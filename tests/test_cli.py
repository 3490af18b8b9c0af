"""The command line: list, validate, run (log, report, figures, video) of shipped scenarios and scenario files,
figures from a log, info, --version, python -m pliant; the exit codes 0 and 1 (bad input: test_cli_errors.py)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from pliant.cli import main
from pliant.sim.log import RunLog


def test_list(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ("s1_three_spheres", "s2_elbow", "s3_push", "s4_assembly"):
        assert name in out


def test_info_prints_both_engines_agreeing(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "flange p [m]" in out and "|diff|" in out and "C6" in out


@pytest.mark.slow
def test_run_then_regenerate_figures(tmp_path, capsys):
    out = tmp_path / "s1"
    rc = main(["run", "s1_three_spheres", "--out", str(out), "--set", "duration=1.5", "--quiet", "--video"])
    report = json.loads((out / "report.json").read_text())
    # 1.5 s of a 10 s reach ends before the goal deadline (1.5 T): the goal check fails, so the exit code is 1
    assert report["passed"]["goal"] is False
    assert rc == 1
    assert report["min_true_clearance_m"] > 0.05
    log = RunLog.load(out / "log.h5")
    assert log.length == 1500 and log.config["name"] == "s1_three_spheres"
    assert (out / "video.mp4").stat().st_size > 10_000
    pngs = sorted((out / "figures").glob("*.png"))
    assert len(pngs) >= 5 and len(list((out / "figures").glob("*.pdf"))) == len(pngs)
    for p in pngs:
        p.unlink()
    assert main(["figures", str(out)]) == 0
    assert len(sorted((out / "figures").glob("*.png"))) == len(pngs)
    # the figure is drawn from the logged data
    from pliant.analysis.figures import fig_error_time_scale

    fig = fig_error_time_scale(log)
    line = fig.axes[0].get_lines()[0]
    np.testing.assert_allclose(line.get_ydata(), np.linalg.norm(log["e_p"], axis=1))
    assert "wrote" in capsys.readouterr().out


def _fake_run(passed, calls=None):
    def run(name, overrides, **kwargs):
        if calls is not None:
            calls.append((name, list(overrides), kwargs))
        return SimpleNamespace(files=[], report={"final_goal_error_m": 0.001, "passed": passed})

    return run


@pytest.mark.parametrize(
    ("passed", "code"),
    [
        ({"goal": True, "clearance": True}, 0),
        ({"goal": True, "clearance": False}, 1),
        ({"goal": False, "clearance": False}, 1),
    ],
)
def test_run_exit_code_is_0_only_when_every_check_passes(monkeypatch, capsys, passed, code):
    """The contract: 0 = every check of the report passed, 1 = a check failed, 2 = bad input."""
    from pliant.scenarios import registry

    monkeypatch.setattr(registry, "run", _fake_run(passed))
    assert main(["run", "s1_three_spheres", "--quiet", "--no-figures"]) == code
    assert ("FAIL" in capsys.readouterr().out) == (code == 1)


def test_bad_arguments_exit_2():
    with pytest.raises(SystemExit) as exc:
        main(["run"])  # no scenario: argparse rejects the command line
    assert exc.value.code == 2


def test_errors_exit_2_with_a_message(capsys):
    assert main(["run", "nope", "--quiet"]) == 2
    assert "unknown scenario 'nope'" in capsys.readouterr().err
    assert main(["run", "s1_three_spheres", "--set", "plant.timestep=0", "--quiet"]) == 2
    assert "plant.timestep" in capsys.readouterr().err
    assert main(["figures", "/nonexistent/run"]) == 2
    assert "log file not found" in capsys.readouterr().err


MY_CELL = """\
name: my_cell
description: a user-written scenario
duration: 1.0
start_q: [0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]
task:
  - demo: reach.npz
obstacles:
  - name: ball
    radius: 0.08
    motion: {type: centered, center: [0.55, 0.1, 0.45], amplitude: 0.4, direction: [0, 0, 1], frequency: 0.05}
"""


@pytest.fixture
def my_cell(tmp_path: Path) -> Path:
    path = tmp_path / "my_cell.yaml"
    path.write_text(MY_CELL)
    return path


def test_version(capsys):
    from pliant import __version__

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"pliant {__version__}"


def test_python_m_pliant():
    from pliant import __version__

    out = subprocess.run([sys.executable, "-m", "pliant", "--version"], capture_output=True, text=True, check=False)
    assert out.returncode == 0 and out.stdout.strip() == f"pliant {__version__}"
    out = subprocess.run([sys.executable, "-m", "pliant", "run", "nope"], capture_output=True, text=True, check=False)
    assert out.returncode == 2 and "unknown scenario 'nope'" in out.stderr and "Traceback" not in out.stderr


def test_validate_a_scenario_file(capsys, my_cell):
    assert main(["validate", str(my_cell)]) == 0
    out = capsys.readouterr().out
    assert "valid scenario 'my_cell'" in out and "1 obstacle(s)" in out and "'user' report" in out
    assert main(["validate", "s3_push"]) == 0  # a shipped one: the same schema
    assert "'s3_push' report" in capsys.readouterr().out


def test_validate_names_a_missing_demonstration(capsys, tmp_path):
    path = tmp_path / "cell.yml"
    path.write_text(MY_CELL.replace("reach.npz", "nowhere.npz"))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "task.0.demo" in err and "nowhere.npz" in err and len(err.strip().splitlines()) == 1


def test_run_a_scenario_file_goes_to_runs_stem(monkeypatch, capsys, tmp_path, my_cell):
    """A path runs the file (the name of a shipped scenario would run that one); default out: runs/<file stem>."""
    from pliant.scenarios import registry

    calls: list = []
    monkeypatch.setattr(registry, "run", _fake_run({"goal": True}, calls))
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(my_cell), "--quiet", "--set", "duration=2"]) == 0
    (spec, overrides, kwargs) = calls[0]
    assert spec == str(my_cell) and overrides == ["duration=2"]
    assert Path(kwargs["out_dir"]) == Path("runs") / "my_cell" and (tmp_path / "runs" / "my_cell").is_dir()
    assert main(["run", "s2_elbow", "--quiet"]) == 0
    assert calls[1][0] == "s2_elbow" and Path(calls[1][2]["out_dir"]) == Path("runs") / "s2_elbow"


def test_print_report_prints_nested_entries(capsys):
    """S3's ``stop`` entry (a mapping) and any other nested mapping are printed as dotted rows."""
    from pliant.cli import _print_report

    _print_report(
        {
            "scenario": "s3_push",
            "stop": {"t_contact": 7.25, "delay_10": 0.0812, "delay_100": None},
            "obstacle_clearance_m": {"big_sphere": 0.061, "human/hand_r": -0.002},
            "nested": {"a": {"b": [1.0, None]}},
            "passed": {"stops_by_10": True, "goal": False},
        }
    )
    out = capsys.readouterr().out
    assert "stop.t_contact" in out and "7.25" in out
    assert "stop.delay_10" in out and "0.0812" in out
    assert "stop.delay_100" in out and "None" in out
    assert "obstacle_clearance_m.human/hand_r" in out and "-0.002" in out
    assert "nested.a.b" in out and "[1, None]" in out
    assert "stops_by_10: PASS, goal: FAIL" in out


def test_a_scenario_folder_carries_its_demonstrations(tmp_path):
    from pliant.scenarios import registry
    from pliant.scenarios.build import demo_path

    shutil.copy(demo_path("reach.npz"), tmp_path / "my_demo.npz")
    path = tmp_path / "cell.yaml"
    path.write_text(MY_CELL.replace("reach.npz", "my_demo.npz"))
    cfg = registry.load_file(path)
    assert Path(cfg.task[0].demo) == (tmp_path / "my_demo.npz").resolve()


@pytest.mark.slow
def test_run_a_scenario_file_end_to_end(tmp_path, capsys, my_cell):
    """``pliant run my_cell.yaml``: the user report, with a finite true clearance to the file's obstacle."""
    out = tmp_path / "out"
    rc = main(["run", str(my_cell), "--out", str(out), "--quiet", "--no-figures"])
    report = json.loads((out / "report.json").read_text())
    assert report["scenario"] == "my_cell"
    assert set(report["passed"]) == {"perceived_clearance", "joint_limits", "contact_forces", "finite_torque", "goal"}
    # 1 s of a 10 s reach: the final goal check fails, so the exit code is 1
    assert report["passed"]["goal"] is False and rc == 1
    assert np.isfinite(report["obstacle_clearance_m"]["ball"]) and report["obstacle_clearance_m"]["ball"] > 0.05
    assert RunLog.load(out / "log.h5").config["name"] == "my_cell"
    text = capsys.readouterr().out
    assert "obstacle_clearance_m.ball" in text and "goal: FAIL" in text
