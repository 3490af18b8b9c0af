"""A scenario's world as a function of time, with its scripted truth tabulated ahead of the ticks.

The closed loop asks the world once per control tick, at the plant's time. Those times are known before the
run: MuJoCo adds its time step to ``data.time`` once per physics step, so tick ``k + 1`` comes at tick ``k``'s
time plus ``substeps`` such additions (the same float64 sums, done here). :class:`ScenarioWorld` tabulates the
true obstacles and the chassis for a block of predicted times in compiled code
(:mod:`pliant.perception.tabulate`) and hands out a row per tick; a time off the table (another caller, or a
prediction that missed) is evaluated directly, so the values are the same either way, bit for bit.
"""

from __future__ import annotations

import numpy as np

from pliant._types import FloatArray
from pliant.geometry.obstacles import Obstacles
from pliant.perception.tabulate import TruthTable, truth_table
from pliant.scenarios.build import ScenarioSetup
from pliant.sim.loop import WorldSample

#: Ticks tabulated at a time after the first block (which covers the whole run).
BLOCK = 1000

#: ``WorldSample`` from its four fields as one tuple (NamedTuple's own ``__new__`` is a Python call more).
_new_sample = tuple.__new__


class ScenarioWorld:
    """``t -> WorldSample``: true obstacles, what perception delivers, chassis, push (call once per tick, in time
    order, after ``setup.scene.reset()``: the perception keeps state).

    Args:
        setup: The built scenario.
        tabulate: Tabulate the truth ahead (``False``: evaluate it at each call, e.g. on a robot's clock, which the
            simulator's tick times do not predict).
    """

    def __init__(self, setup: ScenarioSetup, tabulate: bool = True) -> None:
        cfg, self._scene = setup.config, setup.scene
        conv = cfg.conveyor
        self._chassis0 = np.array(conv.start, dtype=float).reshape(1, 3) if conv is not None else None
        self._belt = np.array(conv.velocity, dtype=float).reshape(1, 3) if conv is not None else None
        self._pushes = [(p.start, p.end, np.array(p.force, dtype=float)) for p in cfg.pushes]
        for _, _, f in self._pushes:
            f.setflags(write=False)  # the plant skips an unchanged push by identity (read-only: never changed)
        plant = setup.plant
        self._step, self._substeps = float(plant.model.opt.timestep), int(plant.substeps)
        self._first_block = max(round(cfg.duration / plant.control_dt), 0) + 1
        self._table: TruthTable | None = None
        self._boxes: FloatArray | None = None
        self._k = 0
        self._next = plant.time  # the time the next call is expected at, when it is off the table
        self._tabulate = tabulate  # False once a motion turned out to have no kernel
        if tabulate:
            self._new_table(plant.time)  # the whole run, before its first tick

    def __call__(self, t: float) -> WorldSample:
        # A table row when t is the tabulated time of this tick, else _miss; the perception is stepped without
        # ObstacleScene.perceived's call (once per tick, each Python call or attribute chain costs ~0.1 us).
        tab, k = self._table, self._k
        if tab is not None and k < tab.n and tab.time_list[k] == t:
            self._k = k + 1
            truth, boxes = tab.obstacles(k), (self._boxes[k] if self._boxes is not None else None)
        else:
            truth, boxes = self._miss(t)
        push = _push(self._pushes, t) if self._pushes else None
        return _new_sample(WorldSample, (self._scene.perception.step(t, truth), truth, boxes, push))

    def _advance(self, t: float) -> float:
        """The plant's time one control period after ``t`` (its physics steps' sums)."""
        for _ in range(self._substeps):
            t += self._step
        return t

    def _miss(self, t: float) -> tuple[Obstacles, FloatArray | None]:
        """A time off the table: the next tick of a loop (tabulate a block from it) or another time (evaluate)."""
        tab = self._table
        after = self._next if tab is None or self._k < tab.n else self._advance(tab.time_list[-1])
        self._next = self._advance(t)
        # a new block only when the loop followed the last one to its end: a caller on another clock (a driver's
        # robot time) would otherwise hit the prediction by chance and tabulate 1000 ticks every few ticks
        if self._tabulate and t == after and (tab is None or self._k >= tab.n):
            tab = self._new_table(t)
            if tab is not None:
                self._k = 1
                return tab.obstacles(0), self._boxes[0] if self._boxes is not None else None
        boxes = self._chassis0 + self._belt * t if self._chassis0 is not None and self._belt is not None else None
        return self._scene.truth(t), boxes

    def _new_table(self, t: float) -> TruthTable | None:
        """Tabulate the truth (and the chassis) at the next ticks' times from ``t`` on; None: no kernel for it."""
        n = self._first_block if self._table is None else BLOCK
        steps = np.full((n - 1) * self._substeps + 1, self._step)
        steps[0] = t
        # cumsum adds in sequence, (t + step) + step ..., as MuJoCo's data.time += timestep does per physics step
        times = np.cumsum(steps)[:: self._substeps]
        table = truth_table(self._scene, times)
        if table is None:
            self._tabulate = False
            return None
        self._table = table
        if self._chassis0 is not None and self._belt is not None:  # per row: chassis0 + belt * t, as per tick
            self._boxes = self._chassis0[None, :, :] + self._belt[None, :, :] * times[:, None, None]
        return table


def _push(pushes: list[tuple[float, float, FloatArray]], t: float) -> FloatArray | None:
    """The sum of the pushes active at ``t`` [N] (start <= t < end), or None."""
    force = None
    for start, end, f in pushes:
        if start <= t < end:
            force = f if force is None else force + f
    return force
