"""``pliant campaign SCENARIO --trials N``: the comparison campaign behind the command line (cli.py parses)."""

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
    try:
        run = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5)
        dirty = subprocess.run(["git", "status", "--porcelain"], capture_output=True, text=True, timeout=5).stdout
        return (run.stdout.strip() or "unknown") + ("+dirty" if dirty.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def run_from_args(args: argparse.Namespace) -> int:
    """Run the campaign the arguments describe; write results.parquet, report.md and figures/ under ``--out``."""
    controllers = parse_controllers(args.controllers)
    if args.trials < 1:
        raise ConfigError(f"--trials: expected an integer >= 1, got {args.trials}")
    workers = args.workers if args.workers is not None else max(1, os.cpu_count() or 1)
    if not 0.0 <= args.undetected_fraction <= 1.0:
        raise ConfigError(f"--undetected-fraction: expected a fraction in [0, 1], got {args.undetected_fraction}")
    if not args.payload >= 0.0:
        raise ConfigError(f"--payload: expected a mass >= 0 kg, got {args.payload}")
    ranges = TrialRanges(undetected_fraction=args.undetected_fraction, payload=(0.0, args.payload))
    spec = CampaignSpec(args.scenario, args.seed, args.trials, controllers, ranges, tuple(args.set))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table = out / TABLE
    done = read_table(table) if args.resume and table.is_file() else []
    if table.is_file() and not args.resume:
        raise ConfigError(f"--out {out}: expected a folder without {TABLE} (or --resume), found one")
    (out / "campaign.json").write_text(
        json.dumps(
            {"scenario": args.scenario, "seed": args.seed, "trials": args.trials, "controllers": controllers}
            | {"undetected_fraction": args.undetected_fraction, "payload": args.payload, "set": args.set},
            indent=2,
        )
    )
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
        f"({result.trials_per_minute:.1f} runs per minute). Command: `pliant campaign {args.scenario} "
        f"--trials {args.trials} --seed {args.seed} --controllers {','.join(controllers)}`."
    )
    labels = {n: VARIANTS[n].label for n in controllers}
    write_report(result.rows, out, header, labels)
    print(summary_markdown(summarise(result.rows, list(controllers)), labels))
    print(f"{result.ran} runs, {result.trials_per_minute:.1f} per minute; {out / TABLE}, {out / 'report.md'}")
    return 0 if not any(r.get("error") for r in result.rows) else 1
