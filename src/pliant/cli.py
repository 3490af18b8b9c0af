"""Command line: ``pliant info | list | run | figures | bench | campaign``."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pliant.errors import PliantError


def _cmd_info(args: argparse.Namespace) -> int:
    """Load the iiwa14 in Pinocchio and MuJoCo and print its kinematics at a nominal pose."""
    from pliant.robot.description import Q_START
    from pliant.robot.model import RobotModel
    from pliant.sim.cell import build_cell

    q = np.asarray(args.q if args.q is not None else Q_START, dtype=float)
    robot = RobotModel()
    kin = robot.update(q, np.zeros(robot.dof))
    plant = build_cell([]).make_plant(0.001, q)  # at rest: MuJoCo's bias force is its gravity torque
    p_mj, g_mj, M = plant.flange_position(), plant.bias_torque(), plant.mass_matrix()
    np.set_printoptions(precision=4, suppress=True)
    print(
        f"robot        : {robot.description.urdf_path.name} ({robot.dof} joints, armature {robot.armature[0]} kg m^2)"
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
    return 0


def _cmd_list(args: argparse.Namespace) -> int:
    from pliant.scenarios import registry

    for name in registry.names():
        mod = registry.module(name)
        cfg = registry.load(name)
        print(f"{name:18s} {cfg.duration:5.1f} s  {mod.TITLE}")
    return 0


def _print_report(report: dict[str, Any]) -> None:
    rows = []
    for key, value in report.items():
        if isinstance(value, float):
            rows.append((key, f"{value:.4g}"))
        elif isinstance(value, bool | int | str) or value is None:
            rows.append((key, str(value)))
        elif key == "contact":
            for body, c in value.items():
                rows.append(
                    (
                        f"contact[{body}]",
                        f"peak {c['peak_N']:.1f} N (transient limit {c['transient_limit_N']}), "
                        f"steady {c['steady_N']:.1f} N (quasi-static limit {c['quasi_static_limit_N']})",
                    )
                )
        elif key == "passed":
            rows.append(("checks", ", ".join(f"{k}: {'PASS' if v else 'FAIL'}" for k, v in value.items())))
        elif isinstance(value, list) and all(isinstance(v, float | None) for v in value):
            rows.append((key, "[" + ", ".join("None" if v is None else f"{v:.4g}" for v in value) + "]"))
    width = max(len(k) for k, _ in rows)
    for key, text in rows:
        print(f"  {key:{width}s}  {text}")


def _cmd_run(args: argparse.Namespace) -> int:
    from pliant.scenarios import registry

    out = Path(args.out) if args.out else Path("runs") / args.scenario
    result = registry.run(
        args.scenario, args.set, out_dir=out, progress=not args.quiet, figures=not args.no_figures, video=args.video
    )
    print(f"{args.scenario}: wrote {len(result.files)} files to {out}/")
    _print_report(result.report)
    return 0 if all(result.report.get("passed", {}).values()) else 1


def _cmd_figures(args: argparse.Namespace) -> int:
    from pliant.analysis.figures import save_figures
    from pliant.sim.log import RunLog

    run_dir = Path(args.run)
    log = RunLog.load(run_dir / "log.h5" if run_dir.is_dir() else run_dir)
    out = Path(args.out) if args.out else (run_dir if run_dir.is_dir() else run_dir.parent) / "figures"
    files = save_figures(log, out)
    print(f"wrote {len(files)} figure files to {out}/")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from pliant.benchmark import main as bench_main

    bench_main(ticks=args.ticks, spheres=args.spheres)
    return 0


def _cmd_campaign(args: argparse.Namespace) -> int:
    """Run one scenario over several perception seeds and print its key numbers per seed."""
    from pliant.scenarios import registry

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
    if args.json:
        Path(args.json).write_text(
            json.dumps([dict(zip(("seed", "clearance", "goal", "peak", "ok"), r, strict=True)) for r in rows])
        )
    return 0 if all(r[4] for r in rows) else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pliant", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    info = sub.add_parser("info", help="load the robot in Pinocchio and MuJoCo and print its kinematics")
    info.add_argument("--q", type=float, nargs=7, default=None, help="joint configuration [rad]")
    info.set_defaults(func=_cmd_info)
    sub.add_parser("list", help="list the paper scenarios").set_defaults(func=_cmd_list)
    run = sub.add_parser("run", help="run a scenario: log, report, figures (and a video)")
    run.add_argument("scenario", help="scenario name (see `pliant list`)")
    run.add_argument("--out", help="output folder (default runs/<scenario>)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    run.add_argument("--video", action="store_true", help="also render video.mp4 (MUJOCO_GL=egl)")
    run.add_argument("--no-figures", action="store_true", help="skip the figures")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=_cmd_run)
    fig = sub.add_parser("figures", help="regenerate the figures of a run from its log")
    fig.add_argument("run", help="run folder (with log.h5) or a log file")
    fig.add_argument("--out", help="figure folder (default <run>/figures)")
    fig.set_defaults(func=_cmd_figures)
    bench = sub.add_parser("bench", help="time the control tick and the closed loop (median, p99)")
    bench.add_argument("--ticks", type=int, default=5000)
    bench.add_argument("--spheres", type=int, default=20)
    bench.set_defaults(func=_cmd_bench)
    camp = sub.add_parser("campaign", help="run a scenario over several perception seeds")
    camp.add_argument("scenario")
    camp.add_argument("--seeds", type=int, default=5)
    camp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    camp.add_argument("--json", help="write the per-seed numbers to this file")
    camp.set_defaults(func=_cmd_campaign)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except PliantError as exc:
        print(f"pliant {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
