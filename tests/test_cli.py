"""The command line: list, run (log, report, figures, video), figures from a log, info, errors."""

from __future__ import annotations

import json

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
    assert rc in (0, 1)  # a 1.5 s run cannot reach the goal: the report may fail its goal check
    report = json.loads((out / "report.json").read_text())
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


def test_errors_exit_2_with_a_message(capsys):
    assert main(["run", "nope", "--quiet"]) == 2
    assert "unknown scenario 'nope'" in capsys.readouterr().err
    assert main(["run", "s1_three_spheres", "--set", "plant.timestep=0", "--quiet"]) == 2
    assert "plant.timestep" in capsys.readouterr().err
    assert main(["figures", "/nonexistent/run"]) == 2
    assert "log file not found" in capsys.readouterr().err
