"""The ``pliant`` argument parser: one registration function per subcommand (:data:`COMMANDS`)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from pliant.cli import commands as C
from pliant.cli._common import EXIT_BAD_INPUT, SCENARIO_HELP, int_at_least


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line usage error (exit 2) instead of the usage block."""

    def error(self, message: str) -> Any:  # argparse's signature returns NoReturn
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


Subparsers = Any  # argparse's private _SubParsersAction


def _add_info(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("info", help="load the robot in Pinocchio and MuJoCo and print its kinematics")
    p.add_argument("--q", type=float, nargs=7, default=None, help="joint configuration [rad] (default: start_q)")
    p.add_argument("--robot", default="iiwa14", help="a shipped robot (iiwa14, fr3) or a robot description YAML")
    p.set_defaults(func=C._cmd_info)
    return p


def _add_list(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("list", help="list the shipped scenarios (the paper's experiments)")
    p.set_defaults(func=C._cmd_list)
    return p


def _add_validate(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("validate", help="check a scenario file (or a shipped scenario) without running it")
    p.add_argument("scenario", help=SCENARIO_HELP)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    p.set_defaults(func=C._cmd_validate)
    return p


def _add_run(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("run", help="run a scenario: log, report, figures (and a video)")
    p.add_argument("scenario", help=SCENARIO_HELP)
    p.add_argument("--out", help="output folder (default runs/<scenario name or file stem>)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    p.add_argument("--video", action="store_true", help="also render video.mp4 (MUJOCO_GL=egl)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=C._cmd_run)
    return p


def _add_drive(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("drive", help="run a scenario's task on a Franka robot (or franka-sim) through libfranka")
    p.add_argument("scenario", help=SCENARIO_HELP)
    p.add_argument("--robot", required=True, choices=["fr3"], help="the robot behind HOST (the scenario's robot)")
    p.add_argument("--host", required=True, help="the robot's address (franka-sim: its 127.0.0.x)")
    p.add_argument("--duration", type=float, help="robot time to run [s] (default: the scenario's duration)")
    p.add_argument("--out", help="write the run log to OUT/log.h5")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    p.add_argument("--no-home", action="store_true", help="start the task where the robot is (no move to start_q)")
    p.add_argument(
        "--rt-priority", type=int_at_least(0), default=0, help="SCHED_FIFO priority of the control loop (root; 0: none)"
    )
    p.set_defaults(func=C._cmd_drive)
    return p


def _add_view(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("view", help="replay a run in MuJoCo's interactive viewer (needs a display)")
    p.add_argument("log", help="run folder (with log.h5) or a log file")
    p.add_argument("--speed", type=float, default=1.0, help="playback speed [x simulated time]")
    p.add_argument("--once", action="store_true", help="hold the last frame instead of looping")
    p.set_defaults(func=C._cmd_view)
    return p


def _add_figures(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("figures", help="regenerate the figures of a run from its log")
    p.add_argument("run", help="run folder (with log.h5) or a log file")
    p.add_argument("--out", help="figure folder (default <run>/figures)")
    p.set_defaults(func=C._cmd_figures)
    return p


def _add_export(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("export", help="write a run as a rerun recording (.rrd) and/or a ROS 2 bag (.mcap)")
    p.add_argument("log", help="run folder (with log.h5) or a log file")
    p.add_argument("--rerun", metavar="OUT.rrd", help="rerun recording: robot, obstacles, paths, time series")
    p.add_argument("--mcap", metavar="OUT.mcap", help="ROS 2 bag: JointState, TF, MarkerArray, PoseStamped")
    p.add_argument("--rate", type=float, default=50.0, help="rate of the 3D data / messages [Hz] (default 50)")
    p.set_defaults(func=C._cmd_export)
    return p


def _add_bench(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("bench", help="time the control tick and the closed loop (median, p99)")
    p.add_argument(
        "--ticks",
        type=int_at_least(1),
        default=5000,
        help="timed ticks per row (>= 1; other obstacle counts: max(N // 5, 500))",
    )
    p.add_argument("--spheres", type=int_at_least(0), default=20, help="obstacle spheres (>= 0)")
    p.add_argument("--loop-duration", type=float, help="simulated seconds per closed loop (default 10; S1: its own)")
    p.add_argument("--no-scenario", action="store_true", help="skip the S1 scenario's closed loop")
    p.add_argument("--json", metavar="PATH", help="also write the numbers to this JSON file")
    p.set_defaults(func=C._cmd_bench)
    return p


def _add_campaign(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "campaign", help="compare controllers on randomized trials (--trials), or sweep perception seeds (--seeds)"
    )
    p.add_argument("scenario", help=SCENARIO_HELP + " (--trials: the task every trial keeps)")
    p.add_argument("--seeds", type=int_at_least(1), help="sweep: number of perception seeds 0..N-1 (>= 1, default 5)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    p.add_argument("--json", help="sweep: write the per-seed numbers to this file")
    p.add_argument("--trials", type=int_at_least(1), help="comparison: number of randomized trials (>= 1)")
    p.add_argument("--seed", type=int_at_least(0), default=0, help="comparison: the campaign seed (default 0)")
    p.add_argument("--controllers", help="comparison: comma-separated controllers (default compliant,stiff,proposed)")
    p.add_argument("--workers", type=int_at_least(1), help="comparison: local worker processes (default: CPU count)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="comparison: a Dask scheduler (tcp://host:port)")
    p.add_argument("--out", help="comparison: folder for results.parquet, report.md, figures/")
    p.add_argument("--resume", action="store_true", help="comparison: skip the runs already in OUT/results.parquet")
    p.add_argument("--keep-logs", action="store_true", help="comparison: keep every run's log under OUT/logs")
    p.add_argument("--undetected-fraction", type=float, default=0.3, help="share of trials with an undetected body")
    p.add_argument("--payload", type=float, default=0.0, help="largest random unmodelled payload [kg] (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=C._cmd_campaign)
    return p


def _add_collide(sub: Subparsers) -> argparse.ArgumentParser:
    def speed(text: str) -> float:  # a link speed [m/s]: a finite number > 0
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a speed in m/s, got {text!r}") from None
        if not 0.0 < value < float("inf"):
            raise argparse.ArgumentTypeError(f"expected a speed > 0 m/s, got {text!r}")
        return value

    p = sub.add_parser("collide", help="collision campaign: impacts and clamps of ISO/TS 15066 body regions")
    p.add_argument("--regions", nargs="+", metavar="REGION", help="body regions (default: all 12 of Table A.3)")
    p.add_argument("--speeds", nargs="+", type=speed, metavar="M_PER_S", help="link speeds (default 0.1..1.0)")
    p.add_argument("--out", default="runs/collide", help="folder for collisions.md, .csv, .json")
    p.add_argument("--quick", action="store_true", help="speeds 0.25, 0.5, 0.75, 1.0 only (without --speeds)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=C._cmd_collide)
    return p


def _add_warmup(sub: Subparsers) -> argparse.ArgumentParser:
    from pliant.warmup import DEFAULT_TICKS

    p = sub.add_parser("warmup", help="compile the numba kernels of the shipped scenarios into the cache (once)")
    p.add_argument("--only", nargs="+", metavar="SCENARIO", help="these scenarios only (names or .yaml files)")
    p.add_argument("--ticks", type=int_at_least(1), default=DEFAULT_TICKS, help="control ticks per scenario (>= 1)")
    p.add_argument("--campaign", action="store_true", help="also the campaign's controller variants (on S1)")
    p.add_argument(
        "--rebuild",
        action="store_true",
        help="delete all of pliant's cached kernels first, then compile (after editing a kernel, editable install)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=C._cmd_warmup)
    return p


#: The subcommands, in `pliant --help` order: add a registration function to add one.
COMMANDS: list[Callable[[Subparsers], argparse.ArgumentParser]] = [
    _add_info,
    _add_list,
    _add_validate,
    _add_run,
    _add_drive,
    _add_view,
    _add_figures,
    _add_export,
    _add_bench,
    _add_campaign,
    _add_collide,
    _add_warmup,
]
