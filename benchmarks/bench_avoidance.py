"""µs per avoidance evaluation (distances + metric + gradient + law) on the iiwa, 6 capsules vs N spheres
plus the workbench plane (and with 5 oriented boxes added): the full ``AvoidanceField.evaluate`` and the bare
numba kernel (its four named structures, ``AvoidanceField.kernel_args``), and the number of compiled kernel
signatures (one is expected).

Run: ``.venv/bin/python benchmarks/bench_avoidance.py``. Targets: <= 10 µs (N = 20), <= 100 µs (N = 1000).
"""

from __future__ import annotations

import time

import numpy as np

from pliant.avoidance._kernels import avoidance_kernel
from pliant.avoidance.params import AvoidanceParams
from pliant.avoidance.signal import AvoidanceField
from pliant.geometry.obstacles import Obstacles
from pliant.geometry.quaternion import quat_exp, quat_to_rotmat
from pliant.robot.model import RobotModel


def _time(fn, seconds: float = 0.3) -> tuple[float, float]:
    """Median and p99 [µs] over single calls (after warm-up)."""
    for _ in range(200):
        fn()
    samples = []
    clock = time.perf_counter
    t_end = clock() + seconds
    while clock() < t_end or len(samples) < 2000:
        t0 = clock()
        fn()
        samples.append(clock() - t0)
    us = np.array(samples) * 1e6
    return float(np.median(us)), float(np.percentile(us, 99))


def main() -> None:
    robot = RobotModel()
    q0 = np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
    kin = robot.update(q0, np.zeros(7))
    rng = np.random.default_rng(0)
    field = AvoidanceField(AvoidanceParams(), robot.velocity_limit)
    # Five boxes (fixtures, a conveyor's parts) around the arm, random orientations.
    box_rng = np.random.default_rng(1)  # its own stream: the sphere scenes stay those of the runs without boxes
    box_c = box_rng.uniform([-0.2, -0.8, 0.1], [1.2, 0.8, 1.2], (5, 3))
    box_r = quat_to_rotmat(quat_exp(box_rng.normal(0.0, 1.0, (5, 3))))
    box_h = box_rng.uniform(0.05, 0.2, (5, 3))
    print(f"{'N spheres':>10} | {'evaluate median':>15} {'p99':>8} | {'kernel median':>13} {'p99':>8} | active pairs")
    for n, n_box in ((1, 0), (10, 0), (20, 0), (100, 0), (1000, 0), (0, 5), (20, 5), (1000, 5)):
        # Spheres around the arm's workspace: a share of them inside the 0.38 m influence zone.
        centres = rng.uniform([-0.2, -0.8, 0.1], [1.2, 0.8, 1.2], (n, 3))
        ob = Obstacles.workbench().with_spheres(centres, rng.uniform(0.03, 0.1, n))
        if n_box:
            ob = ob.with_boxes(box_c, box_r, box_h)
        sig = field.evaluate(kin, ob)
        table = field.pair_table(kin, ob)
        active = int(np.sum(table.distance * np.where(np.array(table.kinds) == "plane", 3.8, 1.0) < 0.38))
        ev_med, ev_p99 = _time(lambda ob=ob: field.evaluate(kin, ob))
        args = field.kernel_args(kin, ob)
        k_med, k_p99 = _time(lambda args=args: avoidance_kernel(*args))
        label = f"{n}" + (f" +{n_box} box" if n_box else "")
        print(f"{label:>10} | {ev_med:>15.2f} {ev_p99:>8.2f} | {k_med:>13.2f} {k_p99:>8.2f} | {active} (m={sig.m:.3f})")
    print(f"compiled kernel signatures: {len(avoidance_kernel.signatures)}")


if __name__ == "__main__":
    main()
