"""Write RELIABILITY.md: every item of the reliability catalogue (docs/safety.md §3), what was injected, what was
measured, the limit, and whether it held, with the commit it ran on.

    python scripts/reliability_report.py > RELIABILITY.md          # full (about 10 min on 2 cores)
    python scripts/reliability_report.py --quick --out RELIABILITY.md
    python scripts/reliability_report.py --update-golden           # rewrite the golden logs of #26, then stop

Each item is measured one of two ways (pliant.reliability.catalogue): by a measurement function (the one the
catalogue tests assert), or, where existing tests hold the item fully, by running those tests with pytest and
recording their outcome. ``--quick`` measures smaller grids, runs a shorter soak and fuzz, and skips the pytest rows
(they say so). #19 and #20 come from ``pliant.reliability.collision.measure_catalogue()`` when that module exists.
The 1-hour soak is ``python scripts/soak.py``; its row here is the shorter soak this script runs.
"""

from __future__ import annotations

import argparse
import datetime as dt
import importlib
import importlib.util
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def commit() -> str:
    """``git rev-parse --short HEAD``, plus ``+dirty`` when tracked files differ from it."""
    head = _git("rev-parse", "--short", "HEAD") or "unknown"
    return head + ("+dirty" if _git("status", "--porcelain", "--untracked-files=no") else "")


def machine() -> str:
    import mujoco
    import numpy

    cpu = platform.processor() or platform.machine()
    return (
        f"{platform.node()} ({platform.system()} {platform.release()}, {cpu}, {os.cpu_count()} CPUs), "
        f"Python {platform.python_version()}, numpy {numpy.__version__}, MuJoCo {mujoco.__version__}"
    )


def _fuzz_row(ticks: int, seed: int):
    from pliant.reliability.measurement import Measurement

    spec = importlib.util.spec_from_file_location("fuzz_step", ROOT / "scripts" / "fuzz_step.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["fuzz_step"] = module
    spec.loader.exec_module(module)
    rep = module.fuzz(ticks, seed)
    values = {
        "ticks": float(rep.ticks), "violations": float(bool(rep.violation)), "episodes": float(rep.resets),
        "fuzzed_setups": float(rep.setups), "refused_setups": float(rep.rejected_setups),
        "max_rate_ratio": rep.max_rate_ratio,
    }  # fmt: skip
    return Measurement(
        1, f"fuzz, {ticks} ticks, seed {seed}",
        "random states, obstacles, goals, DMP weights, params and dt (scripts/fuzz_step.py)", values,
        {"violations": 0.0, "max_rate_ratio": 1.0 + 1e-9, "ticks": float(ticks)},
        lower_bounds=frozenset({"ticks"}), notes=rep.violation[:300],
    )  # fmt: skip


def _soak_row(seconds: float):
    from pliant.reliability.soak import measurement, soak

    every = 180.0 if seconds >= 1800 else max(seconds / 4.0, 20.0)
    rep = soak(seconds, 27, push_every=every, blackout_every=0.8 * every)
    return measurement(rep, f"{seconds:g} s simulated (the 1 h run: scripts/soak.py)")


def _collision_rows(quick: bool):
    from pliant.reliability.measurement import Measurement

    try:
        collision = importlib.import_module("pliant.reliability.collision")
        measure = collision.measure_catalogue
    except (ImportError, AttributeError):
        return [Measurement(n, "not measured (collision module missing)", "-") for n in (19, 20)]
    return list(measure(quick=quick))


def _pytest_rows(items, extra: list[str]) -> dict[int, list]:
    """Run the tests of ``items`` in one pytest process; one Measurement per item from the JUnit outcomes."""
    from pliant.reliability.measurement import Measurement

    files = sorted({t for it in items for t in it.tests})
    with tempfile.TemporaryDirectory() as tmp:
        xml = Path(tmp) / "junit.xml"
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", f"--junitxml={xml}", *extra, *files]
        subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        cases = ET.parse(xml).getroot().iter("testcase") if xml.exists() else iter(())
        per_file: dict[str, dict[str, int]] = {}
        reasons: dict[str, list[str]] = {}
        for case in cases:
            path = case.get("classname", "").replace(".", "/")
            path = next((f for f in files if path.startswith(f[:-3])), path)
            counts = per_file.setdefault(path, {"passed": 0, "failed": 0, "xfailed": 0, "skipped": 0})
            skipped = case.find("skipped")
            if case.find("failure") is not None or case.find("error") is not None:
                counts["failed"] += 1
            elif skipped is not None and skipped.get("type") == "pytest.xfail":
                reasons.setdefault(path, []).append(f"{case.get('name')}: {skipped.get('message', '')[:160]}")
            elif skipped is not None:
                counts["skipped"] += 1
            else:
                counts["passed"] += 1
    out: dict[int, list] = {}
    for it in items:
        total = {"passed": 0, "failed": 0, "xfailed": 0, "skipped": 0}
        notes = []
        for f in it.tests:
            for k, v in per_file.get(f, {}).items():
                total[k] += v
            for reason in reasons.get(f, []):
                # a strict xfail is this item's gap unless its reason names other catalogue items only
                named = {int(n) for n in re.findall(r"#(\d+)", reason)}
                if not named or it.number in named:
                    total["xfailed"] += 1
                    notes.append(reason)
                else:
                    total["xfailed_for_other_items"] = total.get("xfailed_for_other_items", 0) + 1
        out[it.number] = [
            Measurement(
                it.number,
                "pytest: " + ", ".join(Path(f).name for f in it.tests),
                "the tests' own inputs",
                {k: float(v) for k, v in total.items()},
                {"failed": 0.0, "passed": 1.0},
                lower_bounds=frozenset({"passed"}),
                notes="; ".join(notes),
            )
        ]
    return out


def _verdict(m, gaps) -> str:
    if not m.limits:
        return "measured"
    if m.held and m.values.get("xfailed", 0.0) > 0:  # a pytest row whose strict xfails document a gap
        return "known gap: the strict xfail(s) in the notes"
    if m.held:
        return "yes"
    gap = gaps.get((m.item, m.case))
    return f"known gap: {gap}" if gap else "**no**"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render(rows: dict[int, list], header: dict[str, str], gaps: dict) -> str:
    from pliant.reliability.catalogue import ITEMS

    lines = [
        "# Reliability report",
        "",
        "Generated by `python scripts/reliability_report.py"
        + (" --quick" if header["mode"] == "quick" else "")
        + "`; do not edit by hand. The catalogue and its thresholds are docs/safety.md §3"
        " (docs/decisions.md where the project departs).",
        "",
        f"- commit: `{header['commit']}`",
        f"- date: {header['date']}",
        f"- machine: {header['machine']}",
        f"- mode: {header['mode']}; wall time {header['wall']}",
        "",
        "Held: **yes** every figure within its limit; **known gap** a documented strict xfail (its reason);",
        "**no** a limit missed; *measured* a figure without a stated limit. Timings depend on the machine's load.",
        "",
        "## Summary",
        "",
        "| # | item | how | rows | held |",
        "|---|---|---|---|---|",
    ]
    for it in ITEMS:
        rs = rows.get(it.number, [])
        verdicts = [_verdict(m, gaps) for m in rs]
        bad = sum(v == "**no**" for v in verdicts)
        gap = sum(v.startswith("known gap") for v in verdicts)
        ran = [m for m in rs if m.values]
        held = "not run" if not ran else ("**no**" if bad else ("known gap" if gap else "yes"))
        kinds = {"pytest" if m.case.startswith("pytest") else "measured" for m in rs}
        how = " + ".join(k for k in ("measured", "pytest") if k in kinds)
        lines.append(f"| {it.number} | {it.name} | {how} | {len(rs)} | {held} |")
    for it in ITEMS:
        lines += ["", f"## {it.number}. {it.name}", "", f"Requirement: {it.requirement}.", ""]
        if it.tests:
            lines += ["Tests: " + ", ".join(f"`{t}`" for t in it.tests) + ".", ""]
        lines += ["| case | injected | measured (limit) | held | notes |", "|---|---|---|---|---|"]
        for m in rows.get(it.number, []):
            lines.append(
                f"| {_cell(m.case)} | {_cell(m.injected)} | {_cell(m.summary()) or '-'} | "
                f"{_cell(_verdict(m, gaps)) if m.values else 'not run'} | {_cell(m.notes)} |"
            )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="smaller grids, 2-min soak, 10^4 fuzz ticks, no pytest rows")
    ap.add_argument("--out", type=Path, default=None, help="write here instead of stdout")
    ap.add_argument("--soak-seconds", type=float, default=None, help="simulated soak (default 600, quick 120)")
    ap.add_argument("--fuzz-ticks", type=int, default=None, help="fuzz ticks (default 10^5, quick 10^4)")
    ap.add_argument("--pytest-args", default="", help="extra pytest arguments for the pytest rows, e.g. '-n 2'")
    ap.add_argument("--update-golden", action="store_true", help="rewrite the golden logs of #26 and stop")
    args = ap.parse_args(argv)
    soak_s = args.soak_seconds if args.soak_seconds is not None else (120.0 if args.quick else 600.0)
    fuzz_ticks = args.fuzz_ticks if args.fuzz_ticks is not None else (10_000 if args.quick else 100_000)
    if not soak_s > 0 or fuzz_ticks < 1:
        print("reliability_report: expected --soak-seconds > 0 and --fuzz-ticks >= 1", file=sys.stderr)
        return 2
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("MPLBACKEND", "Agg")
    os.chdir(ROOT)
    from pliant.reliability import golden
    from pliant.reliability.catalogue import ITEMS, KNOWN_GAPS
    from pliant.robot.model import RobotModel

    if args.update_golden:
        for s in golden.SCENARIOS:
            print(f"wrote {golden.write(s, ROOT)}", file=sys.stderr)
        return 0
    start = time.perf_counter()
    robot = RobotModel()
    rows: dict[int, list] = {}
    for it in ITEMS:
        if it.measure is not None:
            t0 = time.perf_counter()
            rows[it.number] = list(it.measure(robot, args.quick))
            print(f"#{it.number}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    rows.setdefault(1, []).append(_fuzz_row(fuzz_ticks, 20261216))
    for m in _collision_rows(args.quick):
        rows.setdefault(m.item, []).append(m)
    rows.setdefault(27, []).append(_soak_row(soak_s))
    from pliant.reliability.measurement import Measurement

    by_tests = [it for it in ITEMS if it.measure is None and it.tests]
    if args.quick:
        for it in by_tests:
            rows.setdefault(it.number, []).append(
                Measurement(it.number, "pytest: not run in --quick", "-", notes="held by " + ", ".join(it.tests))
            )
    else:
        for n, ms in _pytest_rows(by_tests, args.pytest_args.split()).items():
            rows.setdefault(n, []).extend(ms)
    wall = time.perf_counter() - start
    header = {
        "commit": commit(),
        "date": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": machine(),
        "mode": "quick" if args.quick else "full",
        "wall": f"{wall:.0f} s",
    }
    text = render(rows, header, KNOWN_GAPS)
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
