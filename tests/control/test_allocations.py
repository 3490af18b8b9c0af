"""Heap allocations inside the per-tick kernels (issue 15: no per-tick allocation; each numba array costs ~25 ns).

NRT's counters also count the wrapping of every array argument at the call boundary, so each kernel is called from
a compiled loop: the allocations of ``k`` calls less those of none are the kernel's own.
"""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit
from numba.core.runtime import _nrt_python as nrt

from pliant import benchmark as B
from pliant.control._fused import fused_tick_packed
from pliant.control.state import RobotState
from pliant.dmp import _kernels as K


@njit
def _dmp_steps(k, st, cfg, mw, e, de, v, g, dg, ddg, dt):
    for _ in range(k):
        K.dmp_step(st, cfg, mw, e, de, e, de, v, g, dg, ddg, dt, 0)


@njit
def _fused_ticks(k, q, dq, M, g, arena, table, prev, scratch, rows, st, cfg, mw, z, last, stepping):
    for _ in range(k):
        fused_tick_packed(
            q, dq, M, g, arena, table, prev, scratch, rows, st, cfg, mw, z, z, last, True, stepping, 1e-3, 0
        )


def _allocations(call, k: int) -> int:
    call(0)  # compiled and warm
    before = nrt.memsys_get_stats_alloc()
    call(k)
    return int(nrt.memsys_get_stats_alloc() - before)


@pytest.fixture(autouse=True)
def _counting():
    enabled = nrt.memsys_stats_enabled()
    nrt.memsys_enable_stats()
    yield
    if not enabled:
        nrt.memsys_disable_stats()


def test_the_dmp_step_allocates_nothing():
    _, _, dmp, _ = B._setup(0)
    z3 = np.zeros(3)
    e = np.array([0.01, -0.02, 0.005])  # a tracking error: the coupling and the time scaling work
    args = (dmp._st, dmp._cfg, dmp._mw, e, e, np.full(6, 0.01), z3, z3, z3, 1e-3)
    assert _allocations(lambda k: _dmp_steps(k, *args), 50) - _allocations(lambda k: _dmp_steps(k, *args), 0) == 0


@pytest.mark.parametrize(("stepping", "spheres", "banded"), [(False, 20, False), (True, 20, False), (True, 100, False),
                                                           (True, 20, True)])  # fmt: skip
def test_the_fused_tick_allocates_nothing(stepping, spheres, banded):
    """Every buffer is the arena's (the null vector's minors and the own-torque discount's scratch too); 100
    spheres: the data-parallel sphere pass (avoidance/_sphere_pass.py) allocates nothing either."""
    _, ctrl, _, obs = B._setup(spheres, reuse_outputs=True)
    q, dq = B.Q_START.copy(), np.full(7, 0.05)
    if banded:  # joint 4 inside its soft band: the limit torque and the own-torque discount of the DMP step
        q[3] = ctrl.robot.position_limits[0][3] + 0.08
    ctrl.step(RobotState(1e-3, q, dq), obs)  # the observation's rows prepared
    assert ctrl._tau_jl.any() == banded
    fused = ctrl._fused
    assert fused is not None
    M, g = ctrl.robot.mass_and_gravity(q)
    dmp = ctrl.dmp
    args = (q, dq, M, g, fused._arena, fused._table, fused._prev, fused._scratch, fused._rows, dmp._st, dmp._cfg)
    args += (dmp._mw, np.zeros(3), fused._tau_cmd_rw, stepping)

    def call(k: int) -> None:
        _fused_ticks(k, *args)

    ticks = 20
    assert _allocations(call, ticks) - _allocations(call, 0) == 0
