"""The full control tick (model + avoidance + DMP + impedance + nullspace + safety) and the closed loops, each also
in bare ``mj_step`` medians of the same run.

python benchmarks/bench_controller.py [--ticks N] [--json PATH] ...     (the same as `pliant bench ...`)
"""

import sys

from pliant.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
