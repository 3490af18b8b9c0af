"""The fixed-step closed loop: robot state -> controller -> torque -> physics (zero-order hold)."""

from __future__ import annotations

import time
from collections.abc import Callable

from tqdm import tqdm

from pliant._types import FloatArray
from pliant.control.controller import Controller
from pliant.geometry.obstacles import Obstacles
from pliant.sim.log import RunLog
from pliant.sim.plant import MuJoCoPlant

#: Called before each control tick with (t, plant); returns the obstacles the controller sees, or None.
TickHook = Callable[[float, MuJoCoPlant], "Obstacles | None"]
#: Returns (goal position [m], goal velocity [m/s]) at time t, for a moving goal.
GoalFn = Callable[[float], "tuple[FloatArray, FloatArray]"]
#: Called after each physics step with (tick index, plant, log) to record extra channels.
RecordHook = Callable[[int, MuJoCoPlant, RunLog], None]


def run_closed_loop(
    controller: Controller,
    plant: MuJoCoPlant,
    duration: float,
    *,
    on_tick: TickHook | None = None,
    goal: GoalFn | None = None,
    record: RecordHook | None = None,
    extra_channels: dict[str, tuple[int, ...]] | None = None,
    progress: bool = False,
    stop_when_done: bool = False,
    desc: str = "simulating",
) -> RunLog:
    """Run ``duration`` seconds of simulated time and return the log.

    The controller must already be reset at the plant's state (``controller.reset(plant.read())``).
    Each control period: ``on_tick`` moves obstacles/pushes and returns what perception delivers; the
    controller computes the torque from the state read now; the plant steps ``control_dt`` under zero-order
    hold. MuJoCo warnings are stored in ``log.meta["warnings"]``.
    """
    n_ticks = round(duration / plant.control_dt)
    log = RunLog.allocate(n_ticks, extra_channels)
    bar = tqdm(total=n_ticks, desc=desc, unit="tick", disable=not progress, mininterval=0.5, leave=False)
    wall = time.perf_counter()
    for k in range(n_ticks):
        state = plant.read()
        obstacles = on_tick(state.t, plant) if on_tick is not None else None
        if goal is not None:
            g, dg = goal(state.t)
            out = controller.step(state, obstacles, goal_p=g, dgoal_p=dg)
        else:
            out = controller.step(state, obstacles)
        plant.send(out.tau_cmd)
        log.record(out, state.q, state.dq)
        if record is not None:
            record(k, plant, log)
        if progress and (k + 1) % 500 == 0:
            bar.update(500)
        if stop_when_done and controller.done:
            break
    bar.update(log.length - bar.n)  # the remainder below 500 (a run stopped when done ends short of total)
    bar.close()
    log.meta["wall_time_s"] = time.perf_counter() - wall
    log.meta["warnings"] = plant.warnings()
    log.meta["real_time_factor"] = log.length * plant.control_dt / max(log.meta["wall_time_s"], 1e-9)
    return log.finish()
