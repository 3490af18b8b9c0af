"""The control tick and the S1 closed loop of whichever pliant is imported, as JSON: to compare two commits.

Run it once per checkout, back to back on the same host, e.g. for the commit before a change::

    git worktree add /tmp/before <commit>
    PYTHONPATH=/tmp/before/src python benchmarks/bench_tick_compare.py > before.json
    python benchmarks/bench_tick_compare.py [--reuse] > after.json

Medians and p99 [µs] of ``Controller.step`` with 1, 20, 100 and 1000 spheres (a new observation every tick) and with
20 spheres at 30 Hz (also with joint 4 inside its soft band: ``tick_20_30Hz_banded``), the median of a bare
``mujoco.mj_step`` of the empty cell (the arm unpowered: it falls onto the bench, a slower step than ``pliant
bench``'s held arm) as the yardstick, and the real-time factor of two S1 runs. Only API that both sides have is used
(``--reuse``: ``Controller(reuse_outputs=True)``, issue 15 on).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable

import mujoco
import numpy as np

from pliant.benchmark import _setup, timeit
from pliant.control.controller import Controller
from pliant.control.state import RobotState
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.scenarios import registry
from pliant.scenarios.runner import run_config
from pliant.sim.cell import build_cell


def _tick(ctrl: Controller, obs: Obstacles, every: int = 1, q0: np.ndarray = Q_START) -> Callable[[], None]:
    # pliant.benchmark._tick_fn's body, kept here: the checkouts before issue 15 have no ``every`` argument there
    q, dq = q0.copy(), np.full(7, 0.05)
    count = [0]

    def tick() -> None:
        count[0] += 1
        ctrl.step(RobotState(count[0] * 1e-3, q, dq), obs if count[0] % every == 0 else None)

    return tick


def main() -> None:
    plant = build_cell([]).make_plant(0.001, Q_START)
    model, data = plant.model, plant.data
    res: dict[str, object] = {"mj_step": timeit(lambda: mujoco.mj_step(model, data), 20000)}
    kw = {"reuse_outputs": True} if "--reuse" in sys.argv else {}
    for n in (1, 20, 100, 1000):
        _, ctrl, _, obs = _setup(n, **kw)
        res[f"tick_{n}"] = timeit(_tick(ctrl, obs), 5000 if n <= 100 else 1000)
    _, ctrl, _, obs = _setup(20, **kw)
    res["tick_20_30Hz"] = timeit(_tick(ctrl, obs, 33), 5000)
    robot, ctrl, _, obs = _setup(20, **kw)  # joint 4 inside its soft band: the own-torque discount (§3.9)
    q = Q_START.copy()
    q[3] = robot.position_limits[0][3] + 0.08
    ctrl.reset(RobotState(0.0, q, np.zeros(7)))
    res["tick_20_30Hz_banded"] = timeit(_tick(ctrl, obs, 33, q), 5000)
    cfg = registry.load("s1_three_spheres")
    run_config(cfg.model_copy(update={"duration": 1.0}))  # imports and caches outside the timed runs
    res["s1_rtf"] = [float(run_config(cfg)[0].meta["real_time_factor"]) for _ in range(2)]
    print(json.dumps(res))


if __name__ == "__main__":
    main()
