"""Command line: ``pliant info | list | validate | run | drive | view | figures | export | bench | campaign | collide |
warmup``.

A scenario is a shipped name (``pliant list``) or the path of a YAML scenario file (docs/scenarios.md):
a name has no ``.yaml``/``.yml`` suffix and no path separator.

Exit codes: 0 = the checks passed (or the command did its job), 1 = a check failed, 2 = bad input or
usage (one line on stderr that names the problem), 3 = an internal error. ``--debug`` also prints the
traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pliant.errors import ConfigError, PliantError

if TYPE_CHECKING:
    from pliant.sim.log import RunLog

#: The exit codes of the contract.
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3
SCENARIO_HELP = "a shipped scenario name (see `pliant list`) or a path to a .yaml scenario file"


# -- shared helpers ---------------------------------------------------------------------------------
def load_log(path: str | Path) -> RunLog:
    """The run log at ``path`` (a run folder with ``log.h5``, or the log file itself).

    Raises:
        ConfigError: no such file, not an HDF5 file, or an HDF5 file that is not a pliant run log.
    """
    from pliant.sim.log import RunLog

    given = Path(path)
    file = given / "log.h5" if given.is_dir() else given
    if not file.is_file():
        raise ConfigError(f"log file not found: expected an HDF5 file at {file}")
    import h5py

    try:
        hdf5 = h5py.is_hdf5(file)
    except OSError as exc:
        raise ConfigError(f"{file}: cannot read the log file ({exc})") from None
    if not hdf5:
        raise ConfigError(f"{file}: not an HDF5 file (expected the log.h5 a run writes)")
    try:
        return RunLog.load(file)
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise ConfigError(f"{file}: not a pliant run log ({type(exc).__name__}: {exc})") from None


def check_out_file(path: str | Path) -> Path:
    """Check before a long command that ``path`` can be written (its folder is created). Raises ConfigError."""
    from pliant.scenarios.registry import check_out_dir

    out = Path(path)
    if out.is_dir():
        raise ConfigError(f"output file {out}: expected a file name, found a folder")
    check_out_dir(out.parent)
    return out


def int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse type: an integer >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {value}")
        return value

    return parse


def _flatten(key: str, value: Any) -> list[tuple[str, str]]:
    """Report rows ``(key, text)``; nested mappings become ``key.sub`` rows."""
    if isinstance(value, bool) or value is None or isinstance(value, int | str):
        return [(key, str(value))]
    if isinstance(value, float):
        return [(key, f"{value:.4g}")]
    if isinstance(value, dict):
        if not value:
            return [(key, "{}")]
        return [row for sub, v in value.items() for row in _flatten(f"{key}.{sub}", v)]
    if isinstance(value, list | tuple) and all(isinstance(v, float | int | None) for v in value):
        return [(key, "[" + ", ".join("None" if v is None else f"{v:.4g}" for v in value) + "]")]
    return [(key, json.dumps(value, default=str))]


def _print_report(report: dict[str, Any]) -> None:
    """The report as aligned ``key  value`` rows: contacts and checks summarised, nested entries dotted."""
    rows: list[tuple[str, str]] = []
    for key, value in report.items():
        if key == "contact" and isinstance(value, dict):
            for body, c in value.items():
                rows.append(
                    (
                        f"contact[{body}]",
                        f"peak {c['peak_N']:.1f} N (transient limit {c['transient_limit_N']}), "
                        f"steady {c['steady_N']:.1f} N (quasi-static limit {c['quasi_static_limit_N']})",
                    )
                )
        elif key == "passed" and isinstance(value, dict):
            rows.append(("checks", ", ".join(f"{k}: {'PASS' if v else 'FAIL'}" for k, v in value.items())))
        else:
            rows += _flatten(key, value)
    if not rows:
        return
    width = max(len(k) for k, _ in rows)
    for key, text in rows:
        print(f"  {key:{width}s}  {text}")


# -- commands ---------------------------------------------------------------------------------------
def _cmd_info(args: argparse.Namespace) -> int:
    """Load the robot in Pinocchio and MuJoCo and print its kinematics at a nominal pose."""
    import numpy as np

    from pliant.robot.model import RobotModel
    from pliant.sim.cell import build_cell

    robot = RobotModel(args.robot)
    q = np.asarray(args.q if args.q is not None else robot.description.start_q, dtype=float)
    kin = robot.update(q, np.zeros(robot.dof))
    plant = build_cell([], robot=robot.description).make_plant(0.001, q)  # at rest: bias = gravity
    p_mj, g_mj, M = plant.flange_position(), plant.bias_torque(), plant.mass_matrix()
    np.set_printoptions(precision=4, suppress=True)
    print(
        f"robot        : {robot.name}, {robot.description.urdf_path.name} ({robot.dof} joints, "
        f"armature {robot.armature[0]} kg m^2, flange {robot.description.flange_frame})"
    )
    print(f"q [rad]      : {q}")
    print(f"flange p [m] : {kin.p}   (MuJoCo {p_mj}, |diff| {np.linalg.norm(kin.p - p_mj):.1e})")
    print(f"flange Q     : {kin.Q}  [w, x, y, z]")
    print(f"g(q) [Nm]    : {kin.g}   (MuJoCo |diff| {np.abs(kin.g - g_mj).max():.1e})")
    print(f"diag M       : {np.diag(kin.M)}   (MuJoCo |diff| {np.abs(kin.M - M).max():.1e})")
    print(f"sigma_min(J) : {np.linalg.svd(kin.J, compute_uv=False)[-1]:.4f}")
    print("capsules     :")
    for i, spec in enumerate(robot.description.capsules):
        a, b = kin.capsules.A[i], kin.capsules.B[i]
        print(f"  {spec.name} {spec.link:12s} r={spec.radius:.3f} w={spec.weight:g}  A={a}  B={b}")
    return EXIT_OK


def _cmd_list(args: argparse.Namespace) -> int:
    from pliant.scenarios import registry

    for name in registry.names():
        mod = registry.module(name)
        cfg = registry.load(name)
        print(f"{name:18s} {cfg.duration:5.1f} s  {mod.TITLE}")
    return EXIT_OK


def _cmd_validate(args: argparse.Namespace) -> int:
    """Validate a scenario (schema, overrides, demonstration files) without simulating it."""
    from pliant.scenarios import registry
    from pliant.scenarios.build import demo_path

    config = registry.load(args.scenario, args.set)
    for i, movement in enumerate(config.task):
        try:
            demo_path(movement.demo)
        except PliantError as exc:
            raise ConfigError(f"task.{i}.demo: {exc}") from None
    mod = registry.report_module(config)
    human = ", a human worker" if config.human is not None else ""
    print(
        f"{args.scenario}: valid scenario {config.name!r}: {config.duration:g} s, {len(config.task)} movement(s), "
        f"{len(config.obstacles)} obstacle(s){human}; checked by the {mod.NAME!r} report"
    )
    return EXIT_OK


def _default_out(spec: str) -> Path:
    from pliant.scenarios import registry

    return Path("runs") / (spec if registry.is_name(spec) else Path(spec).stem)


def _cmd_run(args: argparse.Namespace) -> int:
    from pliant.scenarios import registry

    registry.load(args.scenario, args.set)  # bad input fails here, before the output folder is touched
    out = registry.check_out_dir(Path(args.out) if args.out else _default_out(args.scenario))
    result = registry.run(
        args.scenario, args.set, out_dir=out, progress=not args.quiet, figures=not args.no_figures, video=args.video
    )
    print(f"{args.scenario}: wrote {len(result.files)} files to {out}/")
    _print_report(result.report)
    return EXIT_OK if all(result.report.get("passed", {}).values()) else EXIT_FAILED


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _cmd_drive(args: argparse.Namespace) -> int:
    """Run a scenario's task on a real robot (or franka-sim) through FrankaDriver; one summary line."""
    from pliant.drivers.drive import drive
    from pliant.drivers.franka import FrankaDriver, import_pylibfranka
    from pliant.scenarios import registry
    from pliant.scenarios.build import build

    import_pylibfranka()  # pylibfranka missing: one line, before anything is built
    config = registry.load(args.scenario, args.set)
    if config.robot != args.robot:
        raise ConfigError(f"scenario {config.name!r}: expected a task for robot {args.robot!r}, got {config.robot!r}")
    if args.duration is not None and not args.duration > 0:
        raise ConfigError(f"--duration: expected a time > 0 s, got {args.duration}")
    out = check_out_file(Path(args.out) / "log.h5") if args.out else None
    setup = build(config)
    safety = setup.controller.safety
    driver = FrankaDriver(
        args.host, setup.robot, safety=safety, hold_damping=safety.params.hold_damping, realtime=args.rt_priority
    )
    try:
        driver.connect()  # an unreachable robot: ConfigError naming the host
        duration = args.duration if args.duration is not None else config.duration
        notice = f"pliant drive: {config.name} on {args.host}: running for {duration:g} s (Ctrl-C stops)"
        result = drive(setup, driver, args.duration, go_home=not args.no_home, on_start=lambda: _stderr(notice))
    finally:
        driver.close()
    print(f"{config.name} on {args.host}: {result.summary()}")
    if out is not None:
        result.log.save(out)
    if result.interrupted:
        return 130
    return EXIT_FAILED if result.faults else EXIT_OK


def _cmd_view(args: argparse.Namespace) -> int:
    """Replay a run in MuJoCo's interactive viewer (needs a display)."""
    import numpy as np

    from pliant.scenarios.build import build
    from pliant.scenarios.config import validate
    from pliant.sim.viewer import require_display, view_log

    log = load_log(args.log)
    require_display()
    config = validate(log.config)
    setup = build(config)
    tracks = {}
    if config.conveyor is not None:  # the chassis rides the belt: start + velocity t
        t = log["t"][:, None]
        tracks["chassis"] = np.asarray(config.conveyor.start) + np.asarray(config.conveyor.velocity) * t
    missing = view_log(setup.model, log, tracks=tracks, speed=args.speed, loop=not args.once)
    if missing:
        print(f"pliant view: note: not drawn (no body in the scene): {missing}", file=sys.stderr)
    return EXIT_OK


def _cmd_figures(args: argparse.Namespace) -> int:
    from pliant.analysis.figures import save_figures
    from pliant.scenarios.registry import check_out_dir

    run_dir = Path(args.run)
    log = load_log(run_dir)
    out = check_out_dir(Path(args.out) if args.out else (run_dir if run_dir.is_dir() else run_dir.parent) / "figures")
    files = save_figures(log, out)
    print(f"wrote {len(files)} figure files to {out}/")
    return EXIT_OK


def _cmd_export(args: argparse.Namespace) -> int:
    """Write a saved run as a rerun recording (--rerun) and/or a ROS 2 MCAP bag (--mcap)."""
    import math

    from pliant.export._deps import require

    if not args.rerun and not args.mcap:
        raise ConfigError("expected --rerun OUT.rrd and/or --mcap OUT.mcap (what to write)")
    if not (math.isfinite(args.rate) and args.rate > 0.0):
        raise ConfigError(f"--rate: expected a finite export rate > 0 Hz, got {args.rate}")
    if args.rerun:
        require("rerun", "rerun-sdk")
    if args.mcap:
        require("mcap.writer", "mcap")
    log = load_log(args.log)
    outs = [check_out_file(x) if x else None for x in (args.rerun, args.mcap)]
    from pliant.export import export_mcap, export_rerun

    for out, export in zip(outs, (export_rerun, export_mcap), strict=True):
        if out is not None:
            counts = export(log, out, rate=args.rate)
            print(f"wrote {out} ({len(counts)} streams, {sum(counts.values())} messages/rows at {args.rate:g} Hz)")
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from pliant.benchmark import main as bench_main

    if args.loop_duration is not None and not 0.0 < args.loop_duration < float("inf"):
        raise ConfigError(f"--loop-duration: expected a time > 0 s, got {args.loop_duration}")
    json_out = check_out_file(args.json) if args.json else None
    bench_main(
        ticks=args.ticks,
        spheres=args.spheres,
        loop_duration=args.loop_duration,
        scenario=None if args.no_scenario else "s1_three_spheres",
        json_path=json_out,
    )
    return EXIT_OK


def _cmd_campaign(args: argparse.Namespace) -> int:
    """``--trials N``: the comparison campaign (pliant.campaign); otherwise the scenario over perception seeds."""
    if args.trials is not None:
        if args.seeds is not None or args.json:
            raise ConfigError("campaign: expected either --trials (a comparison) or --seeds/--json, got both")
        if not args.out:
            raise ConfigError("campaign --trials: expected --out DIR for the results table and report")
        from pliant.campaign.command import run_from_args

        return run_from_args(args)
    args.seeds = 5 if args.seeds is None else args.seeds
    return _seed_sweep(args)


def _seed_sweep(args: argparse.Namespace) -> int:
    """Run one scenario over several perception seeds and print its key numbers per seed."""
    import numpy as np

    from pliant.scenarios import registry

    registry.load(args.scenario, [*args.set, "perception.seed=0"])  # bad input fails before the first run
    json_out = check_out_file(args.json) if args.json else None
    rows = []
    for seed in range(args.seeds):
        result = registry.run(args.scenario, [*args.set, f"perception.seed={seed}"], figures=False)
        r = result.report
        peak = max((c["peak_N"] for c in r["contact"].values()), default=0.0)
        rows.append((seed, r["min_true_clearance_m"], r["final_goal_error_m"], peak, all(r["passed"].values())))
        print(
            f"seed {seed:3d}: min clearance {rows[-1][1]:+.4f} m, goal error {rows[-1][2]:.4f} m, "
            f"peak contact {peak:.1f} N, checks {'PASS' if rows[-1][4] else 'FAIL'}",
            flush=True,
        )
    clear = np.array([r[1] for r in rows])
    print(f"min clearance over {len(rows)} seeds: {clear.min():+.4f} m (median {np.median(clear):+.4f})")
    if json_out is not None:
        json_out.write_text(
            json.dumps([dict(zip(("seed", "clearance", "goal", "peak", "ok"), r, strict=True)) for r in rows])
        )
    return EXIT_OK if all(r[4] for r in rows) else EXIT_FAILED


def _cmd_collide(args: argparse.Namespace) -> int:
    """The collision campaign (catalogue #19, #20): impacts and clamps per body region, two controllers."""
    from pliant.reliability import collision
    from pliant.scenarios.registry import check_out_dir

    regions = args.regions or [r.value for r in collision.REGIONS]
    speeds = args.speeds or list(collision.QUICK_SPEEDS if args.quick else collision.SPEEDS)
    collision.check_inputs(regions, speeds)  # bad input fails before the first trial
    out = check_out_dir(Path(args.out))
    total = len(regions) * len(collision.SCHEMES) * (len(speeds) + 1)
    try:
        from tqdm import tqdm  # optional: a progress bar when installed
    except ImportError:
        bar = None
    else:
        bar = tqdm(total=total, unit="trial", disable=args.quiet)
    results = collision.campaign(regions, speeds, progress=None if bar is None else bar.update)
    if bar is not None:
        bar.close()
    paths = collision.write(results, out)
    if not args.quiet:
        print(collision.markdown(results))
        print("wrote " + ", ".join(str(p) for p in paths))
    return EXIT_OK


def _cmd_warmup(args: argparse.Namespace) -> int:
    """Compile the numba kernels of the shipped scenarios (or ``--only`` these) into the cache."""
    from pliant.warmup import warmup

    progress = None if args.quiet else print
    warmup(args.only or (), ticks=args.ticks, campaign=args.campaign, rebuild=args.rebuild, progress=progress)
    return EXIT_OK


# -- the parser: one registration function per subcommand -------------------------------------------
class _Parser(argparse.ArgumentParser):
    """argparse with a one-line usage error (exit 2) instead of the usage block."""

    def error(self, message: str) -> Any:  # argparse's signature returns NoReturn
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


Subparsers = Any  # argparse's private _SubParsersAction


def _add_info(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("info", help="load the robot in Pinocchio and MuJoCo and print its kinematics")
    p.add_argument("--q", type=float, nargs=7, default=None, help="joint configuration [rad] (default: start_q)")
    p.add_argument("--robot", default="iiwa14", help="a shipped robot (iiwa14, fr3) or a robot description YAML")
    p.set_defaults(func=_cmd_info)
    return p


def _add_list(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("list", help="list the shipped scenarios (the paper's experiments)")
    p.set_defaults(func=_cmd_list)
    return p


def _add_validate(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("validate", help="check a scenario file (or a shipped scenario) without running it")
    p.add_argument("scenario", help=SCENARIO_HELP)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    p.set_defaults(func=_cmd_validate)
    return p


def _add_run(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("run", help="run a scenario: log, report, figures (and a video)")
    p.add_argument("scenario", help=SCENARIO_HELP)
    p.add_argument("--out", help="output folder (default runs/<scenario name or file stem>)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    p.add_argument("--video", action="store_true", help="also render video.mp4 (MUJOCO_GL=egl)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_run)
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
    p.set_defaults(func=_cmd_drive)
    return p


def _add_view(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("view", help="replay a run in MuJoCo's interactive viewer (needs a display)")
    p.add_argument("log", help="run folder (with log.h5) or a log file")
    p.add_argument("--speed", type=float, default=1.0, help="playback speed [x simulated time]")
    p.add_argument("--once", action="store_true", help="hold the last frame instead of looping")
    p.set_defaults(func=_cmd_view)
    return p


def _add_figures(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("figures", help="regenerate the figures of a run from its log")
    p.add_argument("run", help="run folder (with log.h5) or a log file")
    p.add_argument("--out", help="figure folder (default <run>/figures)")
    p.set_defaults(func=_cmd_figures)
    return p


def _add_export(sub: Subparsers) -> argparse.ArgumentParser:
    p = sub.add_parser("export", help="write a run as a rerun recording (.rrd) and/or a ROS 2 bag (.mcap)")
    p.add_argument("log", help="run folder (with log.h5) or a log file")
    p.add_argument("--rerun", metavar="OUT.rrd", help="rerun recording: robot, obstacles, paths, time series")
    p.add_argument("--mcap", metavar="OUT.mcap", help="ROS 2 bag: JointState, TF, MarkerArray, PoseStamped")
    p.add_argument("--rate", type=float, default=50.0, help="rate of the 3D data / messages [Hz] (default 50)")
    p.set_defaults(func=_cmd_export)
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
    p.set_defaults(func=_cmd_bench)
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
    p.set_defaults(func=_cmd_campaign)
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
    p.set_defaults(func=_cmd_collide)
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
    p.set_defaults(func=_cmd_warmup)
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


def build_parser() -> argparse.ArgumentParser:
    """The ``pliant`` parser: ``--version``, ``--debug`` and one subparser per entry of :data:`COMMANDS`."""
    from pliant import __version__

    parser = _Parser(prog="pliant", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"pliant {__version__}")
    parser.add_argument("--debug", action="store_true", help="print the traceback of an error")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for register in COMMANDS:
        p = register(sub)
        # after the command too (SUPPRESS: an absent flag does not reset the top-level one)
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="print the traceback")
    return parser


def _one_line(exc: BaseException) -> str:
    """An error message on one line (a multi-line validation error joins its lines with '; ')."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    if not lines:
        return type(exc).__name__
    head, rest = lines[0], lines[1:]
    return head + (" " + "; ".join(rest) if rest else "")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (argparse exits with 2 itself on a usage error)."""
    args = build_parser().parse_args(argv)
    debug = bool(getattr(args, "debug", False))
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        return 130
    except Exception as exc:
        if isinstance(exc, PliantError | OSError):  # bad input: a config, a path, a file
            code, text = EXIT_BAD_INPUT, f"error: {_one_line(exc)}"
        else:
            code = EXIT_INTERNAL
            text = f"internal error: {type(exc).__name__}: {_one_line(exc)} (rerun with --debug for the traceback)"
        if debug:
            traceback.print_exception(exc)
        print(f"pliant {args.command}: {text}", file=sys.stderr)
        return code


if __name__ == "__main__":
    sys.exit(main())
