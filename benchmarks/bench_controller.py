"""The full control tick (model + avoidance + DMP + impedance + nullspace + safety) and the closed-loop RTF.

python benchmarks/bench_controller.py        (same as `pliant bench`)
"""

from pliant.benchmark import main

if __name__ == "__main__":
    main()
