"""The soak of catalogue #27 (docs/safety.md §3): hours of simulated closed loop with random crossing spheres, a
perception blackout and a push every few minutes (pliant.reliability.soak has the details).

    python scripts/soak.py                      # the documented run: 1 h simulated (about 10 min on 2 cores)
    python scripts/soak.py --duration 120       # the CI's 2-minute version

Prints the measured figures against catalogue #27's limits and exits 1 when one is missed.
"""

from __future__ import annotations

import argparse
import sys

from pliant.cli import int_at_least
from pliant.reliability.soak import measurement, soak


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=3600.0, help="simulated seconds (default 3600)")
    ap.add_argument("--seed", type=int_at_least(0), default=27, help="random seed, an integer >= 0 (default 27)")
    ap.add_argument("--push-every", type=float, default=180.0, help="seconds between pushes (0: none)")
    ap.add_argument("--blackout-every", type=float, default=150.0, help="seconds between blackouts (0: none)")
    args = ap.parse_args(argv)
    if not args.duration > 0:
        print(f"soak: --duration: expected a positive number of seconds, got {args.duration}", file=sys.stderr)
        return 2
    rep = soak(args.duration, args.seed, push_every=args.push_every, blackout_every=args.blackout_every, progress=True)
    m = measurement(rep, f"{args.duration:g} s simulated, seed {args.seed}")
    for name, value in m.values.items():
        limit = m.limits.get(name)
        bound = "" if limit is None else f"  ({'>=' if name in m.lower_bounds else '<='} {limit:g})"
        print(f"{name:>22} = {value:.6g}{bound}")
    print(m.notes)
    if not m.held:
        print("SOAK FAILED: " + "; ".join(m.failures()), file=sys.stderr)
        return 1
    print("soak held")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
