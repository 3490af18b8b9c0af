"""``pliant warmup`` (fills numba's cache by running the shipped scenarios briefly) and ``pliant bench``'s table
with its bare ``mj_step`` yardstick. Tiny tick counts: these check the commands, not their speed (BENCHMARKS.md)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pliant import benchmark, warmup
from pliant.cli import main
from pliant.errors import ConfigError
from pliant.scenarios import registry


def test_warmup_runs_each_item_and_reports_it(capsys):
    assert main(["warmup", "--only", "s1_three_spheres", "--ticks", "3"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("pliant warmup: 1 item(s), 3 control ticks each; numba cache: ")
    assert "[1/1] s1_three_spheres" in lines[1] and lines[1].rstrip().endswith(" s")
    assert lines[-1].startswith("pliant warmup: done in ")


def test_the_warmup_command_exits_0_and_is_quiet_with_quiet():
    env = dict(os.environ, MUJOCO_GL="egl", MPLBACKEND="Agg")
    done = subprocess.run(
        [sys.executable, "-m", "pliant", "warmup", "--only", "s1_three_spheres", "--ticks", "2", "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout == ""


def test_the_items_are_the_shipped_scenarios_and_the_campaign_variants():
    assert [label for label, _, _ in warmup.items()] == registry.names()
    runs = warmup.items(["s2_elbow"], campaign=True)
    assert runs[0] == ("s2_elbow", "s2_elbow", ())
    assert {spec for _, spec, _ in runs} == {"s2_elbow"} and len(runs) > 2
    assert all(overrides for _, _, overrides in runs[1:])


def test_warm_runs_the_requested_ticks():
    assert warmup.warm("s1_three_spheres", ["controller.use_avoidance=false"], ticks=4) == 4


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["warmup", "--only", "nope"], "unknown scenario 'nope'"),
        (["warmup", "--ticks", "0"], "--ticks: expected an integer >= 1, got 0"),
        (["bench", "--loop-duration", "0"], "--loop-duration: expected a time > 0 s, got 0.0"),
    ],
)
def test_bad_input_is_refused_before_anything_runs(capsys, monkeypatch, argv, message):
    from pliant.scenarios import runner

    def tripwire(*args, **kwargs):
        raise AssertionError("bad input reached the simulation")

    monkeypatch.setattr(runner, "run_config", tripwire)
    monkeypatch.setattr(benchmark, "measure", tripwire)
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    assert message in capsys.readouterr().err


def test_bench_prints_every_figure_in_mj_step_medians_and_writes_json(capsys, tmp_path):
    out = tmp_path / "bench.json"
    args = ["bench", "--ticks", "3", "--spheres", "2", "--loop-duration", "0.01", "--json", str(out)]
    assert main(args) == 0
    text = capsys.readouterr().out
    head, *rows = text.split("\n\n")[0].splitlines()
    assert "x mj_step" in head and "p99 x mj_step" in head
    assert rows[0].startswith(benchmark.MJ_STEP_ROW)
    assert float(rows[0].split()[-2]) == 1.0  # the yardstick in its own unit
    assert len(rows) == 19 and all(len(row[58:].split()) == 4 for row in rows)  # median, p99 and both ratios
    loops = text.split("\n\n")[1].splitlines()
    assert "x mj_step" in loops[0] and len(loops) == 4 and loops[-1].startswith("s1_three_spheres")
    data = json.loads(out.read_text())
    assert data["mj_step"]["x_mj_step"] == 1.0 and len(data["ticks"]) == 18 and len(data["closed_loops"]) == 3
    step = data["mj_step"]["median_us"]
    for row in data["ticks"]:
        assert row["x_mj_step"] == pytest.approx(row["median_us"] / step)
    for loop in data["closed_loops"]:
        assert loop["real_time_factor"] > 0 and loop["x_mj_step"] == pytest.approx(loop["us_per_tick"] / step)


def _fake_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[list[Path], Path]:
    """pliant's kernel files in a cache folder of its own (numba's CACHE_DIR layout), and another package's file."""
    from numba.core import config
    from numba.core.caching import _CacheLocator

    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path))
    package = Path(os.path.abspath(os.path.dirname(warmup.__file__)))  # as numba sees it (symlinks kept)
    ours = []
    for folder in (package, package / "control", package / "dmp"):
        cache = tmp_path / _CacheLocator.get_suitable_cache_subpath(str(folder / "x.py"))
        cache.mkdir(parents=True, exist_ok=True)
        ours += [cache / "_kernels.f-10.py311.nbi", cache / "_kernels.f-10.py311.1.nbc"]
    foreign = tmp_path / "other_0123" / "mod.g-3.py311.nbi"
    foreign.parent.mkdir()
    for f in [*ours, foreign]:
        f.write_bytes(b"cached")
    return ours, foreign


def test_rebuild_deletes_pliants_cached_kernels_only_then_compiles_in_a_new_interpreter(tmp_path, monkeypatch, capsys):
    """The kernels this process holds in memory would not be written back: the items run in a child process,
    started after the deletion (stubbed here; compiling is what the other tests do)."""
    ours, foreign = _fake_cache(tmp_path, monkeypatch)
    assert warmup.cached_kernel_files() == sorted(ours)
    calls = []

    class Child:
        def __init__(self, cmd, **kwargs):
            calls.append((cmd, [f.exists() for f in ours]))
            self.stdout = iter(["  [1/1] s1_three_spheres   1.0 s\n", "pliant warmup: done in 1.0 s\n"])

        def wait(self):
            return 0

    monkeypatch.setattr(warmup.subprocess, "Popen", Child)
    warmup.warmup(["s1_three_spheres"], ticks=2, rebuild=True)
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"pliant warmup: deleted {len(ours)} cached kernel file(s)"
    assert out[1].startswith("  [1/1] s1_three_spheres") and out[2].startswith("pliant warmup: done in")
    ((cmd, existing),) = calls
    assert cmd[1:] == ["-m", "pliant", "warmup", "--ticks", "2", "--only", "s1_three_spheres"]
    assert not any(existing) and foreign.exists()


def test_rebuild_says_which_files_it_could_not_delete(tmp_path, monkeypatch):
    ours, _ = _fake_cache(tmp_path, monkeypatch)
    real_unlink = Path.unlink

    def unlink(self, missing_ok=False):
        if self == ours[1]:
            raise PermissionError(13, "Permission denied")
        real_unlink(self, missing_ok=missing_ok)

    monkeypatch.setattr(Path, "unlink", unlink)
    with pytest.raises(ConfigError, match=rf"could not delete 1 of {len(ours)} cached kernel files .*Permission"):
        warmup.clear_cache()
    assert not ours[0].exists() and ours[1].exists()  # it went on past the failure
