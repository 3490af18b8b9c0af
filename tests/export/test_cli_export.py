"""``pliant export``: exit 0 with the files written, exit 2 with a one-line message on bad input."""

from __future__ import annotations

import sys

import pytest

from pliant.cli import main

pytest.importorskip("rerun")
pytest.importorskip("mcap_ros2.reader")


def test_export_writes_both_files(log_file, tmp_path, capsys):
    rrd, bag = tmp_path / "out" / "run.rrd", tmp_path / "out" / "run.mcap"
    assert main(["export", str(log_file), "--rerun", str(rrd), "--mcap", str(bag), "--rate", "20"]) == 0
    assert rrd.stat().st_size > 0 and bag.stat().st_size > 0
    out = capsys.readouterr().out
    assert str(rrd) in out and str(bag) in out
    from mcap_ros2.reader import read_ros2_messages

    assert sum(m.channel.topic == "/joint_states" for m in read_ros2_messages(bag)) == 21  # 1 s at 20 Hz


def test_export_accepts_a_run_folder(log_file, tmp_path):
    assert main(["export", str(log_file.parent), "--mcap", str(tmp_path / "a.mcap")]) == 0


def _bad(argv, capsys, *words):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    return err


def test_missing_log(tmp_path, capsys):
    _bad(["export", str(tmp_path / "nope.h5"), "--rerun", str(tmp_path / "a.rrd")], capsys, "nope.h5", "not found")


def test_not_an_hdf5_file(tmp_path, capsys):
    bad = tmp_path / "log.h5"
    bad.write_text("not a log")
    _bad(["export", str(bad), "--mcap", str(tmp_path / "a.mcap")], capsys, "not an HDF5 file")
    assert not (tmp_path / "a.mcap").exists()


def test_neither_rerun_nor_mcap(log_file, capsys):
    _bad(["export", str(log_file)], capsys, "--rerun", "--mcap")


@pytest.mark.parametrize("rate", ["0", "-3", "nan"])
def test_bad_rate(log_file, tmp_path, capsys, rate):
    _bad(["export", str(log_file), "--mcap", str(tmp_path / "a.mcap"), "--rate", rate], capsys, "--rate")


def test_output_is_a_folder(log_file, tmp_path, capsys):
    _bad(["export", str(log_file), "--rerun", str(tmp_path)], capsys, "folder")


@pytest.mark.parametrize(("flag", "module", "package"), [("--rerun", "rerun", "rerun-sdk"), ("--mcap", "mcap", "mcap")])
def test_missing_optional_dependency(log_file, tmp_path, capsys, monkeypatch, flag, module, package):
    for name in [m for m in sys.modules if m == module or m.startswith(module + ".")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError
    out = tmp_path / "x.out"
    _bad(["export", str(log_file), flag, str(out)], capsys, package, "pliant[export]")
    assert not out.exists()
