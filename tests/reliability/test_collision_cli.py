"""`pliant collide`: bad input is one line and exit 2 before any trial; a tiny campaign writes its table."""

from __future__ import annotations

import pytest

from pliant.cli import main


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--regions", "tail"], "region 'tail': expected one of skull_forehead"),
        (["--speeds", "0"], "expected a speed > 0 m/s"),
        (["--speeds", "-0.5"], "expected a speed > 0 m/s"),
        (["--speeds", "fast"], "expected a speed in m/s"),
        (["--speeds", "3.0"], "expected a link speed 0 < v <= 1 m/s"),
        (["--speeds", "1.5"], "expected a link speed 0 < v <= 1 m/s"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, tmp_path, argv, needle):
    assert _exit(main, ["collide", *argv, "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "c").exists()  # refused before anything ran


@pytest.mark.slow
def test_a_small_campaign_writes_the_table(capsys, tmp_path):
    assert main(["collide", "--regions", "hand", "--speeds", "0.3", "--out", str(tmp_path), "--quiet"]) == 0
    md = (tmp_path / "collisions.md").read_text()
    assert "| hand | 280 |" in md and "| hand | stiff |" in md
    assert capsys.readouterr().out == ""


def _exit(fn, argv):
    """The exit code whether ``fn`` returns it or argparse raises SystemExit."""
    try:
        return fn(argv)
    except SystemExit as exc:
        return exc.code
