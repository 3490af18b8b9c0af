"""The fixed-step closed loop: world -> plant, robot state -> controller -> torque -> physics (zero-order hold).

Data flows one way, as values. Each control period at time t:

1. ``world(t)`` returns a :class:`WorldSample`: what perception delivers to the controller, the true obstacles,
   the positions of the scene's boxes and the force that pushes the flange;
2. the sim layer applies it: :meth:`GroundTruth.place` moves the obstacle bodies, the plant holds the push;
3. the controller computes the torque from the state read now, the plant steps ``control_dt``;
4. the tick is written into the log (:class:`~pliant.sim.tick_record.TickRecorder`: what :func:`record_tick`
   writes, in fewer row writes), and the ground truth's measurement of the new physics state
   (:meth:`GroundTruth.measure`'s values) beside it (:class:`~pliant.sim.truth_record.TruthRecorder`: one
   compiled call per tick).

Nothing writes into the plant's MuJoCo data but the sim layer, and nothing reaches back into the loop.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import NamedTuple

import numpy as np
from tqdm import tqdm

from pliant._types import FloatArray
from pliant.control.controller import Controller, ControlOutput
from pliant.control.state import RobotState
from pliant.errors import RunTimeout
from pliant.geometry.obstacles import Obstacles
from pliant.sim.ground_truth import GroundTruth
from pliant.sim.log import RunLog
from pliant.sim.plant import MuJoCoPlant
from pliant.sim.tick_record import TickRecorder
from pliant.sim.truth_record import TruthRecorder

_NO_PUSH = np.zeros(3)
_NO_PUSH.setflags(write=False)


class WorldSample(NamedTuple):
    """The world at one control tick, as values (a function of time alone makes it; a named tuple: one is made
    per tick, and a tuple costs a fifth of a frozen dataclass).

    Attributes:
        seen: What perception delivers to the controller now; ``None``: no new observation this tick.
        truth: The true obstacles now (sphere, capsule and box rows in the ground truth's row orders), or ``None``.
        boxes: Positions (B, 3) [m] of the ground truth's boxes (e.g. a chassis on a conveyor), or ``None``.
        push: World-frame force on the flange point (3,) [N], held for the period; ``None``: no push.
    """

    seen: Obstacles | None = None
    truth: Obstacles | None = None
    boxes: FloatArray | None = None
    push: FloatArray | None = None


#: The world as a function of time [s].
WorldFn = Callable[[float], WorldSample]


def run_closed_loop(
    controller: Controller,
    plant: MuJoCoPlant,
    duration: float,
    *,
    world: WorldFn | None = None,
    ground_truth: GroundTruth | None = None,
    progress: bool = False,
    stop_when_done: bool = False,
    desc: str = "simulating",
    deadline: float | None = None,
) -> RunLog:
    """Run ``duration`` seconds of simulated time and return the log.

    The controller must already be reset at the plant's state (``controller.reset(plant.read())``); a moving
    goal enters through the controller's ``goals``. Without ``world`` the controller sees no new observation
    and nothing pushes; without ``ground_truth`` (or a sample without ``truth``) the obstacle bodies stay
    where they are and no ground truth is logged. MuJoCo warnings are stored in ``log.meta["warnings"]``.

    Args:
        controller: The controller, reset at the plant's state.
        plant: The plant.
        duration: Simulated time [s]; ``round(duration / control_dt)`` ticks.
        world: ``t -> WorldSample``, called once per tick before the controller (a ``WorldSample`` or a tuple of
            its four fields in its order: the loop unpacks it).
        ground_truth: Places the true obstacles and measures clearances and contacts (its channels are logged).
        progress: Show a progress bar.
        stop_when_done: End when the controller's task is done.
        desc: Progress-bar label.
        deadline: ``time.perf_counter()`` value after which the run stops with :class:`RunTimeout` (checked every
            500 ticks); ``None``: no limit.

    Raises:
        RunTimeout: the deadline passed.
    """
    n_ticks = round(duration / plant.control_dt)
    # one column per capsule of this robot's cover (CHANNELS holds the iiwa14's 6)
    extra = {"capsule_min_distance": (len(controller.robot.capsule_radius),)}
    log = RunLog.allocate(n_ticks, {**extra, **(ground_truth.channels if ground_truth is not None else {})})
    bar = tqdm(total=n_ticks, desc=desc, unit="tick", disable=not progress, mininterval=0.5, leave=False)
    wall = time.perf_counter()
    empty = WorldSample()
    reuse, controller.reuse_outputs = controller.reuse_outputs, True  # record_tick copies each output at once
    try:
        _loop(controller, plant, n_ticks, world, ground_truth, log, bar, empty, stop_when_done, deadline, desc)
    finally:
        controller.reuse_outputs = reuse
    bar.update(log.length - bar.n)  # the remainder below 500 (a run stopped when done ends short of total)
    bar.close()
    log.meta["wall_time_s"] = time.perf_counter() - wall
    log.meta["warnings"] = plant.warnings()
    log.meta["real_time_factor"] = log.length * plant.control_dt / max(log.meta["wall_time_s"], 1e-9)
    return log.finish()


def _loop(
    controller: Controller,
    plant: MuJoCoPlant,
    n_ticks: int,
    world: WorldFn | None,
    ground_truth: GroundTruth | None,
    log: RunLog,
    bar: tqdm,
    empty: WorldSample,
    stop_when_done: bool,
    deadline: float | None,
    desc: str,
) -> None:
    """The ticks of :func:`run_closed_loop` (the methods called per tick bound once: no attribute chains)."""
    recorder = TruthRecorder(ground_truth, plant, log.channels) if ground_truth is not None else None
    ticks = TickRecorder(log)
    read, push_flange, send, step, record = plant.read, plant.push_flange, plant.send, controller.step, ticks.record
    try:
        for k in range(n_ticks):
            state = read()
            seen, truth, boxes, push = world(state.t) if world is not None else empty
            if truth is not None and ground_truth is not None:
                ground_truth.place(plant, truth.sphere_centers, boxes, truth)
            else:
                truth = None  # no ground truth: nothing placed or measured
            if push is None:
                push = _NO_PUSH
            push_flange(push)
            out = step(state, seen)
            send(out.tau_cmd)
            record(k, out, state, push)
            if truth is not None and recorder is not None:
                recorder.record(k, truth)  # GroundTruth.measure's values, into the recorder's rows of the log
            if (k + 1) % 500 == 0:
                bar.update(500)
                if deadline is not None and time.perf_counter() > deadline:
                    bar.close()
                    raise RunTimeout(
                        f"{desc}: expected to end within its wall-clock limit, stopped at t = {state.t:.2f} s"
                    )
            if stop_when_done and controller.done:
                break
    finally:  # the rows still held: sources unchanged since they were last written, the truth recorder's block
        ticks.flush()
        if recorder is not None:
            recorder.flush()


def record_tick(log: RunLog, i: int, out: ControlOutput, state: RobotState, push: FloatArray) -> None:
    """Write control tick ``i`` into the log's :data:`~pliant.sim.log.CHANNELS` and set its length to ``i + 1``.

    Args:
        log: A log allocated for at least ``i + 1`` ticks.
        i: Tick index.
        out: What the controller returned.
        state: The measured state the controller was given (``q``, ``dq`` are logged from it).
        push: The force that pushed the flange during the period [N].
    """
    c = log.channels  # by name: a single tick (a run's loop writes its ticks through TickRecorder, the same rows)
    ref = out.reference
    c["t"][i] = out.t
    c["q"][i] = state.q
    c["dq"][i] = state.dq
    c["tau_cmd"][i] = out.tau_cmd
    c["tau_gravity"][i] = out.tau_gravity
    c["tau_task"][i] = out.tau_task
    c["tau_null"][i] = out.tau_null
    c["p"][i] = out.p
    c["Q"][i] = out.Q
    c["y"][i] = ref.y
    c["dy"][i] = ref.dy
    c["Q_d"][i] = ref.Q_d
    c["e_p"][i] = out.e_p
    c["e_o"][i] = out.e_o
    c["time_scale"][i] = ref.time_scale
    c["phase"][i] = ref.x
    c["flags"][i] = out.flags
    c["dmp_index"][i] = out.dmp_index
    c["goal"][i] = out.goal
    c["push_force"][i] = push
    sig = out.avoidance
    if sig is not None:
        c["m"][i] = sig.m
        c["d_min"][i] = sig.d_min
        c["capsule_min_distance"][i] = sig.capsule_min_distance
        c["dq_obs"][i] = sig.dq_obs
        c["v_obs"][i] = sig.v_obs
        c["dropped"][i] = sig.dropped
    log.length = i + 1


def store(log: RunLog, i: int, values: Mapping[str, FloatArray | float]) -> None:
    """Write named per-tick values (e.g. a ground-truth measurement) into tick ``i`` of the log's channels."""
    c = log.channels
    for name, value in values.items():
        c[name][i] = value
