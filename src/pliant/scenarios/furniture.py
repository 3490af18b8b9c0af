"""The drawn furniture of a scenario's cell (:mod:`pliant.sim.furniture`), read from its config.

- a conveyor: the belt under the chassis path, and a stack of boards under every pick point, i.e. every
  fixed goal point of a movement that is followed by a movement to a conveyor slot (one board per slot
  movement);
- a worker whose floor lies below the bench (``human.floor`` < 0): the shop floor at that height, and the
  bench drawn up to the worker's side only, so the worker's legs are seen standing in front of it.
"""

from __future__ import annotations

import numpy as np

from pliant.scenarios.config import ScenarioConfig
from pliant.sim.furniture import Fixture, Furniture, board_stack, conveyor_belt, shop_floor

#: Gap [m] between the front of the worker's lowest spheres and the drawn bench edge.
BENCH_GAP = 0.02


def scenario_furniture(cfg: ScenarioConfig) -> Furniture | None:
    """The fixtures of ``cfg``'s cell, or ``None`` when it has neither a conveyor nor a worker below the bench."""
    fixtures: list[Fixture] = []
    bench = None
    conv = cfg.conveyor
    if conv is not None:
        fixtures += conveyor_belt(conv.start, conv.velocity, conv.size, cfg.duration)
        slots = sum(m.goal.conveyor_slot is not None for m in cfg.task)
        picks = [
            a.goal.point
            for a, b in zip(cfg.task, cfg.task[1:], strict=False)
            if a.goal.point is not None and b.goal.conveyor_slot is not None
        ]
        for k, pick in enumerate(dict.fromkeys(tuple(p) for p in picks)):
            fixtures += [_renamed(f, f"stack{k}_") for f in board_stack(np.array(pick), slots)]
    human = cfg.human
    if human is not None and human.floor < 0.0:
        x_front = min(human.work_position[0], human.start[0]) - 0.15 - BENCH_GAP  # the pelvis sphere's front
        if x_front > 0.3:  # a worker on the robot's +x side, as in S4; elsewhere the bench stays as it is
            bench = (-0.6, float(x_front), -1.2, 1.2)
            fixtures += shop_floor(human.floor, bench)
    if not fixtures and bench is None:
        return None
    return Furniture(tuple(fixtures), bench)


def _renamed(f: Fixture, prefix: str) -> Fixture:
    return Fixture(prefix + f.name, f.pos, f.size, f.rgba, f.plane)
