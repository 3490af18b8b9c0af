"""The CLI contract for bad input: exit code 2, one line on stderr that names the problem, no traceback.

0 = every check passed, 1 = a check failed (tests/test_cli.py), 2 = bad input or usage (here). Every case
runs ``main`` in-process; the simulation is never reached (``registry.run`` is replaced by a tripwire).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

from pliant.cli import main
from pliant.sim.log import RunLog


@pytest.fixture(autouse=True)
def no_simulation(monkeypatch):
    """Bad input must be refused before anything is simulated."""
    from pliant.scenarios import registry, runner

    def tripwire(*args, **kwargs):
        raise AssertionError("bad input reached the simulation")

    monkeypatch.setattr(registry, "run", tripwire)
    monkeypatch.setattr(runner, "run_config", tripwire)
    monkeypatch.setattr("pliant.benchmark.main", tripwire)


def run_cli(capsys, argv: list[str]) -> tuple[int, str]:
    """Exit code and stderr of ``pliant argv`` (argparse's own exits included)."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 2
    err = capsys.readouterr().err
    return code, err


def assert_one_line(err: str, *needles: str) -> None:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, f"expected one line on stderr, got:\n{err}"
    assert "Traceback" not in err
    for needle in needles:
        assert re.search(needle, lines[0]), f"{needle!r} not in {lines[0]!r}"


@pytest.fixture
def bad_yaml(tmp_path: Path) -> Path:
    path = tmp_path / "broken.yaml"
    path.write_text("name: broken\nduration: [1.0,\nstart_q: 3\n")
    return path


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["run", "s1_three_spheres", "--set", "duration=abc"], [r"duration: Input should be a valid number"]),
        (["run", "s1_three_spheres", "--set", "duration=inf"], [r"duration: Input should be a finite number"]),
        (["run", "s1_three_spheres", "--set", "duration=1e12"], [r"duration: Input should be less than or equal to"]),
        (["run", "s1_three_spheres", "--set", "nokey"], [r"override 'nokey': expected the form key\.sub=value"]),
        (
            ["run", "s1_three_spheres", "--set", "controller.stiffness=[1,2]"],
            [r"controller\.stiffness: expected 6 finite values"],
        ),
        (["run", "s1_three_spheres", "--set", "duration=[1,"], [r"override 'duration=\[1,'.*not valid YAML"]),
        (["run", "s1_three_spheres", "--set", "=1"], [r"override '=1'.*non-empty keys"]),
        (["run", "s1_three_spheres", "--set", "colour=red"], [r"colour: unknown key; expected one of \['avoidance'"]),
        (
            ["validate", "s1_three_spheres", "--set", "controller.stifness=1"],
            [r"controller\.stifness: unknown key; expected one of \['advance_tolerance'"],
        ),
        (
            ["run", "s1_three_spheres", "--set", "obstacles.0.motion.phase=0.5"],
            [r"obstacles\.0\.motion\.phase: motion type 'centered' takes no key 'phase'", r"'center'"],
        ),
        (["run", "nope"], [r"unknown scenario 'nope'; expected one of \['s1_three_spheres'", r"\.yaml"]),
        (["validate", "nope"], [r"unknown scenario 'nope'"]),
        (["campaign", "nope", "--seeds", "1"], [r"unknown scenario 'nope'"]),
        (["run", "missing_file.yaml"], [r"scenario file not found: expected a YAML file at missing_file\.yaml"]),
        (["validate", "cells/missing"], [r"scenario file not found.*cells/missing"]),
        (["campaign", "s1_three_spheres", "--seeds", "0"], [r"--seeds: expected an integer >= 1, got 0"]),
        (["campaign", "s1_three_spheres", "--seeds", "-3"], [r"--seeds: expected an integer >= 1, got -3"]),
        (["campaign", "s1_three_spheres", "--seeds", "two"], [r"--seeds: expected an integer >= 1, got 'two'"]),
        (["bench", "--ticks", "0"], [r"--ticks: expected an integer >= 1, got 0"]),
        (["bench", "--spheres", "-1"], [r"--spheres: expected an integer >= 0, got -1"]),
        (["run"], [r"the following arguments are required: scenario"]),
        (["frobnicate"], [r"invalid choice: 'frobnicate'"]),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, needles):
    code, err = run_cli(capsys, argv)
    assert code == 2
    assert_one_line(err, *needles)


def test_invalid_yaml_names_the_file_and_the_line(capsys, bad_yaml):
    for command in ("run", "validate"):
        code, err = run_cli(capsys, [command, str(bad_yaml)])
        assert code == 2
        assert_one_line(err, re.escape(str(bad_yaml)), r"invalid YAML at line \d+, column \d+")


def test_unreadable_scenario_file(capsys, tmp_path):
    folder = tmp_path / "cell.yaml"
    folder.mkdir()  # a folder named like a scenario file
    code, err = run_cli(capsys, ["run", str(folder)])
    assert code == 2
    assert_one_line(err, r"scenario file not found.*found a folder")
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00\x81 not text")
    code, err = run_cli(capsys, ["validate", str(binary)])
    assert code == 2
    assert_one_line(err, r"binary\.yaml: expected a UTF-8 YAML text file")
    listing = tmp_path / "list.yaml"
    listing.write_text("- a\n- b\n")
    code, err = run_cli(capsys, ["validate", str(listing)])
    assert code == 2
    assert_one_line(err, r"expected a YAML mapping at the top level, got list")


def test_no_read_permission(capsys, tmp_path):
    path = tmp_path / "secret.yaml"
    path.write_text("name: x\n")
    path.chmod(0)
    try:
        if os.access(path, os.R_OK):  # root reads anything: a file the kernel refuses to everyone instead
            argv = ["validate", "/proc/self/mem"]
        else:
            argv = ["validate", str(path)]
        code, err = run_cli(capsys, argv)
    finally:
        (tmp_path / "secret.yaml").chmod(0o600)
    assert code == 2
    assert_one_line(err, rf"{re.escape(argv[1])}: cannot read the scenario file \(")


def test_out_folder_with_a_file_in_the_way_is_refused_before_simulating(capsys, tmp_path):
    blocker = tmp_path / "taken"
    blocker.write_text("not a folder")
    code, err = run_cli(capsys, ["run", "s1_three_spheres", "--out", str(blocker), "--quiet"])
    assert code == 2
    assert_one_line(err, r"output folder .*taken: expected a folder, found a file in the way")
    code, err = run_cli(capsys, ["run", "s1_three_spheres", "--out", str(blocker / "sub"), "--quiet"])
    assert code == 2
    assert_one_line(err, r"output folder .*taken/sub: cannot write there")


def _unwritable(tmp_path: Path) -> Path:
    """A folder this process cannot write in: chmod 0o500, or (as root, who ignores modes) sysfs."""
    folder = tmp_path / "read_only"
    folder.mkdir()
    folder.chmod(0o500)
    return folder / "out" if not os.access(folder, os.W_OK) else Path("/sys/pliant_cli_test_out")


def test_out_folder_without_write_permission_is_refused_before_simulating(capsys, tmp_path):
    target = _unwritable(tmp_path)
    try:
        code, err = run_cli(capsys, ["run", "s1_three_spheres", "--out", str(target), "--quiet"])
    finally:
        (tmp_path / "read_only").chmod(0o700)
    assert code == 2
    assert_one_line(err, rf"output folder {re.escape(str(target))}: cannot write there \(")


def test_figures_of_a_non_hdf5_file(capsys, tmp_path):
    fake = tmp_path / "log.h5"
    fake.write_text("this is not HDF5")
    for arg in (fake, tmp_path):  # the file itself, or its run folder
        code, err = run_cli(capsys, ["figures", str(arg)])
        assert code == 2
        assert_one_line(err, r"log\.h5: not an HDF5 file")


def test_figures_of_an_hdf5_file_that_is_not_a_log(capsys, tmp_path):
    import h5py

    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.create_dataset("x", data=np.zeros(3))
    code, err = run_cli(capsys, ["figures", str(other)])
    assert code == 2
    assert_one_line(err, r"other\.h5: not a pliant run log")


def test_figures_of_a_missing_log(capsys):
    code, err = run_cli(capsys, ["figures", "/nonexistent/run"])
    assert code == 2
    assert_one_line(err, r"log file not found: expected an HDF5 file at /nonexistent/run")


def test_campaign_json_target_is_checked_before_running(capsys, tmp_path):
    code, err = run_cli(capsys, ["campaign", "s1_three_spheres", "--seeds", "1", "--json", str(tmp_path)])
    assert code == 2
    assert_one_line(err, r"output file .*: expected a file name, found a folder")


def _tiny_log(path: Path) -> Path:
    log = RunLog.allocate(3)
    log.channels["t"][:] = [0.0, 0.001, 0.002]
    log.channels["q"][:] = 0.0
    log.length = 3
    log.config = {"name": "tiny"}
    return log.finish().save(path)


def test_view_without_a_display_exits_2_and_says_so(capsys, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    log = _tiny_log(tmp_path / "log.h5")
    code, err = run_cli(capsys, ["view", str(log)])
    assert code == 2
    assert_one_line(err, r"no display", r"DISPLAY and WAYLAND_DISPLAY are unset", r"--video")


def test_view_of_a_bad_log_exits_2(capsys, tmp_path):
    bad = tmp_path / "log.h5"
    bad.write_text("nope")
    code, err = run_cli(capsys, ["view", str(tmp_path)])
    assert code == 2
    assert_one_line(err, r"not an HDF5 file")


def test_debug_shows_the_traceback(capsys):
    code = main(["--debug", "run", "nope"])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" in err and "unknown scenario 'nope'" in err.splitlines()[-1]
    code = main(["run", "nope", "--debug"])  # after the command, too
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" in err


def test_internal_errors_exit_3_not_1(capsys, monkeypatch):
    """A bug is neither "checks failed" (1) nor bad input (2)."""
    from pliant.scenarios import registry

    def broken(name):
        raise RuntimeError("boom")

    monkeypatch.setattr(registry, "module", broken)
    code, err = run_cli(capsys, ["list"])
    assert code == 3
    assert_one_line(err, r"internal error: RuntimeError: boom", r"--debug")
