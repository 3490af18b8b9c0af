"""The subcommands of ``pliant``: one ``_cmd_NAME(args) -> exit code`` each (pliant.cli.parser registers them).

Heavy imports stay inside the commands, so ``pliant --help`` and a usage error answer at once.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

from pliant.cli._common import EXIT_FAILED, EXIT_OK, _print_report, check_out_file, load_log
from pliant.errors import ConfigError, PliantError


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
    # Ctrl-C (SIGINT) ends the motion cleanly, also when a shell started this process in the background: it then
    # inherits SIGINT ignored, Python keeps that, and a `kill -INT` would be lost while the robot moves on.
    signal.signal(signal.SIGINT, signal.default_int_handler)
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
