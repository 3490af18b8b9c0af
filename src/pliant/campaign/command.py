"""``pliant campaign SCENARIO --trials N``: the comparison campaign behind the command line (pliant.cli parses)."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import time
from pathlib import Path

from pliant.campaign.controllers import VARIANTS, parse_controllers
from pliant.campaign.engine import CampaignSpec, run_campaign
from pliant.campaign.report import TABLE, read_table, summarise, summary_markdown, write_report, write_table
from pliant.campaign.trials import TrialRanges
from pliant.errors import ConfigError


def _commit() -> str:
    """The commit of the pliant checkout that runs (``+dirty`` with local changes), or ``unknown`` (an install)."""
    here = str(Path(__file__).resolve().parent)
    try:
        run = subprocess.run(["git", "-C", here, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
        dirty = subprocess.run(["git", "-C", here, "status", "--porcelain"], capture_output=True, text=True).stdout
        return (run.stdout.strip() or "unknown") + ("+dirty" if dirty.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _command(args: argparse.Namespace, controllers: tuple[str, ...]) -> str:
    """The command line that reproduces the table."""
    parts = ["pliant campaign", args.scenario, f"--trials {args.trials}", f"--seed {args.seed}"]
    parts += [f"--controllers {','.join(controllers)}"]
    parts += [f"--undetected-fraction {args.undetected_fraction:g}", f"--payload {args.payload:g}"]
    parts += [f"--set {s}" for s in args.set]
    return " ".join(parts)


def run_from_args(args: argparse.Namespace) -> int:
    """Run the campaign the arguments describe; write results.parquet, report.md and figures/ under ``--out``."""
    controllers = parse_controllers(args.controllers)
    workers = args.workers if args.workers is not None else max(1, os.cpu_count() or 1)
    if not 0.0 <= args.undetected_fraction <= 1.0:
        raise ConfigError(f"--undetected-fraction: expected a fraction in [0, 1], got {args.undetected_fraction}")
    if not args.payload >= 0.0:
        raise ConfigError(f"--payload: expected a mass >= 0 kg, got {args.payload}")
    ranges = TrialRanges(undetected_fraction=args.undetected_fraction, payload=(0.0, args.payload))
    spec = CampaignSpec(args.scenario, args.seed, args.trials, controllers, ranges, tuple(args.set))
    spec.base()  # a bad scenario or --set fails before anything is written
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: expected a folder, found a file in the way")
    out.mkdir(parents=True, exist_ok=True)
    table, inputs_file = out / TABLE, out / "campaign.json"
    inputs = {"scenario": args.scenario, "seed": args.seed, "controllers": list(controllers)}
    inputs |= {"undetected_fraction": args.undetected_fraction, "payload": args.payload, "set": list(args.set)}
    done = []
    if table.is_file():
        if not args.resume:
            raise ConfigError(f"--out {out}: expected a folder without {TABLE} (or --resume), found one")
        before = json.loads(inputs_file.read_text()) if inputs_file.is_file() else {}
        before.pop("trials", None)  # more trials may be added to a campaign; nothing else may change
        if before != inputs:
            raise ConfigError(f"--resume: expected the inputs of {inputs_file} ({before}), got {inputs}")
        done = read_table(table)
        if done and not {"trial", "controller"} <= set(done[0]):
            raise ConfigError(f"--resume: expected a campaign table with trial and controller columns in {table}")
    inputs_file.write_text(json.dumps(inputs | {"trials": args.trials}, indent=2))
    t0 = time.perf_counter()
    result = run_campaign(
        spec,
        workers=workers,
        scheduler=args.scheduler,
        done=done,
        logs=out / "logs" if args.keep_logs else None,
        progress=not args.quiet,
        on_row=lambda rows: write_table(rows, table),
    )
    write_table(result.rows, table)
    where = args.scheduler or f"{workers} local worker{'s' if workers > 1 else ''}"
    header = (
        f"# Campaign: {args.trials} trials of {args.scenario}, seed {args.seed}\n\n"
        f"Commit {_commit()}; {result.ran} runs in {time.perf_counter() - t0:.0f} s on {where} "
        f"({result.trials_per_minute:.1f} runs per minute). Command: `{_command(args, controllers)}`."
    )
    labels = {n: VARIANTS[n].label for n in controllers}
    write_report(result.rows, out, header, labels)
    print(summary_markdown(summarise(result.rows, list(controllers)), labels))
    print(f"{result.ran} runs, {result.trials_per_minute:.1f} per minute; {out / TABLE}, {out / 'report.md'}")
    return 0 if not any(r.get("error") for r in result.rows) else 1
