"""Start-up cost of ``pliant run``: seconds from process start to the end of the first control tick.

    python scripts/startup_time.py [SCENARIO] [--cold] [--warmup] [--repeat N]

Each measurement is a fresh Python process that runs ``pliant run SCENARIO --quiet --no-figures`` (the CLI's own
code path) and exits right after its first ``Controller.step`` returns; the time runs from just before the process
is started (interpreter start-up, imports, scenario build and every numba compile the first tick needs included).

``--cold`` points ``NUMBA_CACHE_DIR`` at a new empty folder, i.e. a fresh install whose numba cache is empty (the
numba caches next to the sources are neither read nor written). With ``--warmup`` another empty folder is filled by
``pliant warmup`` (timed, then timed again warm), and the first tick is measured with it. Without ``--cold`` the
current cache is used (warm start). Also printed: ``import pliant.cli`` and ``pliant --help``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

_CHILD = """
import os, sys, time
t0 = float(os.environ["_PLIANT_T0"])
import pliant.control.controller as controller
step = controller.Controller.step
def first(self, *args, **kwargs):
    out = step(self, *args, **kwargs)
    print(f"FIRST_TICK {time.time() - t0:.3f}", flush=True)
    os._exit(0)
controller.Controller.step = first
from pliant.cli import main
sys.exit(main(["run", sys.argv[1], "--out", sys.argv[2], "--quiet", "--no-figures"]))
"""


def _env(cache: str | None) -> dict[str, str]:
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"), MPLBACKEND="Agg")
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    return env


def first_tick(scenario: str, cache: str | None) -> float:
    """Seconds from process start to the end of the first control tick of ``pliant run scenario``."""
    with tempfile.TemporaryDirectory() as out:
        env = _env(cache)
        env["_PLIANT_T0"] = repr(time.time())
        done = subprocess.run(
            [sys.executable, "-c", _CHILD, scenario, out], env=env, capture_output=True, text=True, check=False
        )
    for line in done.stdout.splitlines():
        if line.startswith("FIRST_TICK "):
            return float(line.split()[1])
    raise RuntimeError(f"no first tick (exit {done.returncode}): {done.stderr.strip()[-2000:]}")


def wall(cmd: list[str], cache: str | None = None) -> float:
    """Wall time of a command [s]."""
    t0 = time.perf_counter()
    subprocess.run(cmd, env=_env(cache), capture_output=True, check=True)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario", nargs="?", default="s1_three_spheres")
    parser.add_argument("--cold", action="store_true", help="an empty numba cache (NUMBA_CACHE_DIR)")
    parser.add_argument("--warmup", action="store_true", help="with --cold: run `pliant warmup` first, then measure")
    parser.add_argument("--repeat", type=int, default=3, help="warm measurements (median)")
    args = parser.parse_args()
    py = sys.executable
    imports = [wall([py, "-c", "import pliant.cli"]) for _ in range(args.repeat)]
    helps = [wall([py, "-m", "pliant", "--help"]) for _ in range(args.repeat)]
    print(f"import pliant.cli            {statistics.median(imports):6.2f} s  (python start-up included)")
    print(f"pliant --help                {statistics.median(helps):6.2f} s")
    if args.cold:
        with tempfile.TemporaryDirectory(prefix="numba_cold_") as cache:
            print(f"first tick, empty cache      {first_tick(args.scenario, cache):6.2f} s")
        if args.warmup:
            warmup = [py, "-m", "pliant", "warmup", "--quiet"]
            with tempfile.TemporaryDirectory(prefix="numba_warmup_") as cache:
                print(f"pliant warmup, empty cache   {wall(warmup, cache):6.2f} s")
                print(f"pliant warmup, again (warm)  {wall(warmup, cache):6.2f} s")
                ticks = [first_tick(args.scenario, cache) for _ in range(args.repeat)]
                print(f"first tick, after warmup     {statistics.median(ticks):6.2f} s  (runs: {ticks})")
    else:
        ticks = [first_tick(args.scenario, None) for _ in range(args.repeat)]
        print(f"first tick, warm cache       {statistics.median(ticks):6.2f} s  (runs: {ticks})")


if __name__ == "__main__":
    main()
