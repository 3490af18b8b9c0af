"""The command line: list, run (log, report, figures, video), figures from a log, info, errors."""

from __future__ import annotations

import json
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


def _fake_run(passed):
    def run(name, overrides, **kwargs):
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
