"""``pliant campaign SCENARIO --trials N``: the files it writes, and bad input as one line with exit code 2."""

from __future__ import annotations

import json

import pytest

from pliant import cli
from pliant.campaign.report import read_table, summarise


def _run(capsys, argv):
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse's own usage errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err.strip().splitlines()


def test_a_small_comparison_writes_the_table_the_report_and_the_figures(capsys, tmp_path):
    out = tmp_path / "c"
    argv = ["campaign", "s1_three_spheres", "--trials", "2", "--controllers", "compliant,proposed", "--workers", "1"]
    code, stdout, _ = _run(capsys, [*argv, "--set", "duration=1.0", "--out", str(out), "--quiet"])
    assert code == 0, stdout
    rows = read_table(out / "results.parquet")
    pairs = [(0, "compliant"), (0, "proposed"), (1, "compliant"), (1, "proposed")]
    assert [(r["trial"], r["controller"]) for r in rows] == pairs
    report = (out / "report.md").read_text()
    assert "(a) compliant impedance, no avoidance" in report and "(d) the proposed scheme" in report
    for name in ("clearance", "collision_rate", "peak_force", "success"):
        assert (out / "figures" / f"{name}.png").stat().st_size > 1000
    assert "runs per minute" in report and "4 runs" in stdout
    # --resume: nothing left to run, the same table
    code, stdout, _ = _run(capsys, [*argv, "--set", "duration=1.0", "--out", str(out), "--quiet", "--resume"])
    assert code == 0 and "0 runs" in stdout
    assert json.dumps(read_table(out / "results.parquet")) == json.dumps(rows)  # (NaN != NaN: compare the text)


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--trials", "0"], "--trials: expected an integer >= 1, got 0"),
        (["--trials", "2", "--controllers", "proposed,oracle"], "controller 'oracle': expected one of"),
        (["--trials", "2", "--scheduler", "tcp://127.0.0.1:9"], "expected a reachable Dask scheduler"),
        (["--trials", "2", "--seeds", "3"], "expected either --trials"),
        (["--trials", "2", "--undetected-fraction", "1.5"], "--undetected-fraction: expected a fraction in [0, 1]"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(capsys, tmp_path, extra, match):
    code, _, err = _run(capsys, ["campaign", "s1_three_spheres", *extra, "--out", str(tmp_path / "x"), "--quiet"])
    assert code == 2 and len(err) == 1 and match in err[0], err


def test_an_existing_table_needs_resume(capsys, tmp_path):
    (tmp_path / "results.parquet").write_bytes(b"")
    code, _, err = _run(capsys, ["campaign", "s1_three_spheres", "--trials", "1", "--out", str(tmp_path)])
    assert code == 2 and "--resume" in err[0]


def test_the_summary_counts_collisions_forces_and_successes():
    rows = [
        {"controller": "a", "collision": True, "min_clearance": -0.1, "undetected_region": "hand",
         "peak_force_ratio": 1.5, "steady_force_ratio": 0.5, "success": False, "completion_time": float("nan"),
         "path_deviation": 0.01, "pause_time": 2.0, "faults": 0, "error": ""},
        {"controller": "a", "collision": False, "min_clearance": 0.2, "undetected_region": "",
         "peak_force_ratio": float("nan"), "steady_force_ratio": float("nan"), "success": True,
         "completion_time": 9.0, "path_deviation": 0.03, "pause_time": 0.0, "faults": 0, "error": ""},
        {"controller": "a", "error": "RunTimeout: too slow"},
    ]  # fmt: skip
    (s,) = summarise(rows)
    assert s["runs"] == 3 and s["errors"] == 1 and s["collision_rate"] == 0.5
    assert s["with_body"] == 1 and s["over_transient"] == 1.0 and s["over_quasi_static"] == 0.0
    assert s["success_rate"] == 0.5 and s["completion_median"] == 9.0 and s["max_peak_ratio"] == 1.5


def test_resume_with_other_inputs_is_refused(capsys, tmp_path):
    out = tmp_path / "c"
    argv = ["campaign", "s1_three_spheres", "--trials", "1", "--controllers", "proposed", "--workers", "1"]
    assert _run(capsys, [*argv, "--set", "duration=0.2", "--out", str(out), "--quiet"])[0] == 0
    code, _, err = _run(capsys, [*argv, "--seed", "1", "--set", "duration=0.2", "--out", str(out), "--resume"])
    assert code == 2 and len(err) == 1 and "--resume: expected the inputs of" in err[0]
    report = (out / "report.md").read_text()
    assert "--set duration=0.2" in report and "--undetected-fraction 0.3" in report  # the command reproduces it


def test_a_bad_override_writes_nothing(capsys, tmp_path):
    out = tmp_path / "never"
    code, _, err = _run(capsys, ["campaign", "s1_three_spheres", "--trials", "1", "--set", "duration=-1",
                                 "--out", str(out)])  # fmt: skip
    assert code == 2 and len(err) == 1 and not out.exists()
