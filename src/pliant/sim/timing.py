"""The bare physics step of a plant, timed: the yardstick of ``pliant bench`` (its "x mj_step" column)."""

from __future__ import annotations

import time

import mujoco
import numpy as np

from pliant._types import FloatArray
from pliant.sim.plant import MuJoCoPlant


def mj_step_times(plant: MuJoCoPlant, steps: int, warmup: int = 200, hold: int = 1000) -> FloatArray:
    """Wall time [s] of each of ``steps`` bare ``mujoco.mj_step(model, data)`` calls on the plant's model.

    The robot starts where the plant is now and is held by its gravity torque there (the bias torque at rest,
    applied as the motor command), so the physics does what it does in a closed loop near the start pose: no
    controller, no logging, no state copies. Every ``hold`` steps the start state is restored (not timed), so the
    arm never drifts far. The plant's state is restored at the end.

    Args:
        plant: The plant (its model and data are used; one physics step per call, whatever its control period).
        steps: Timed steps (>= 1).
        warmup: Untimed steps first.
        hold: Steps between restorations of the start state.
    """
    model, data = plant.model, plant.data
    qpos, qvel, t0 = data.qpos.copy(), data.qvel.copy(), float(data.time)
    ctrl, applied = data.ctrl.copy(), data.qfrc_applied.copy()
    mujoco.mj_forward(model, data)
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    data.ctrl[: plant.n] = data.qfrc_bias[plant.vadr]
    data.qfrc_applied[:] = 0.0
    start = data.qpos.copy()

    def restore() -> None:
        data.qpos[:], data.qvel[:] = start, 0.0
        mujoco.mj_forward(model, data)

    clock, step = time.perf_counter, mujoco.mj_step
    for i in range(warmup):
        if i % hold == 0:
            restore()
        step(model, data)
    samples = np.empty(steps)
    for i in range(steps):
        if i % hold == 0:
            restore()
        c0 = clock()
        step(model, data)
        samples[i] = clock() - c0
    data.qpos[:], data.qvel[:], data.time = qpos, qvel, t0
    data.ctrl[:], data.qfrc_applied[:] = ctrl, applied
    mujoco.mj_forward(model, data)
    return samples
