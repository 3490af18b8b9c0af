"""The fused control tick (one compiled call) against the staged reference path (each stage its own call).

Two controllers of the same configuration, one fused and one staged, get the same randomized states and obstacle
observations tick after tick (so the rate limit's memory, the orientation hysteresis and the DMP state are
compared too); every output must agree to 1e-12.
"""

from __future__ import annotations

import copy
import tracemalloc
from collections.abc import Callable

import numpy as np
import pytest

from pliant.avoidance.params import AvoidanceParams
from pliant.body.flags import SafetyFlag
from pliant.control.controller import Controller
from pliant.control.params import ControllerParams, SafetyParams
from pliant.control.state import RobotState
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.errors import ShapeError
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel

TOL = 1e-12
VECTORS = ("tau_cmd", "tau_gravity", "tau_task", "tau_null", "e_p", "e_o", "p", "Q", "goal")
REFERENCE = ("y", "dy", "ddy", "Q_d", "w_d", "dw_d")


def _demo(robot: RobotModel, q0: np.ndarray, offset: tuple[float, float, float] = (-0.17, 0.45, -0.015)):
    kin = robot.update(q0, np.zeros(robot.dof))
    return min_jerk_demo(kin.p, kin.p + np.array(offset), q0=kin.Q, q_goal=kin.Q, duration=2.0)


def _observation(rng: np.random.Generator, p: np.ndarray, t: float) -> Obstacles:
    """Spheres, a capsule and a box near the flange (some in the influence zone, one row invalid), plus the bench."""
    n = int(rng.integers(1, 8))
    d = rng.normal(size=(n, 3))
    centers = p + d / np.linalg.norm(d, axis=1, keepdims=True) * rng.uniform(0.1, 0.5, (n, 1))
    radii = rng.uniform(0.02, 0.1, n)
    radii[0] = np.nan if rng.random() < 0.2 else radii[0]  # a row the kernel drops and counts
    a = p + rng.uniform(-0.4, 0.4, 3)
    rot = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    rot *= np.sign(np.linalg.det(rot))
    return Obstacles(
        sphere_centers=centers,
        sphere_radii=radii,
        sphere_velocities=rng.normal(0, 0.3, (n, 3)),
        plane_points=np.zeros((1, 3)),
        plane_normals=np.array([[0.0, 0.0, 1.0]]),
        capsule_A=a[None],
        capsule_B=(a + rng.uniform(-0.2, 0.2, 3))[None],
        capsule_radii=np.array([0.05]),
        box_centers=(p + rng.uniform(-0.5, 0.5, 3))[None],
        box_rotations=rot[None],
        box_half_extents=rng.uniform(0.02, 0.1, (1, 3)),
        timestamp=t - float(rng.uniform(0.0, 0.05)),
    )


def _pair(robot: RobotModel, q0: np.ndarray, **kwargs) -> tuple[Controller, Controller]:
    make = kwargs.pop("dmps", None)
    out = []
    for fused in (True, False):
        dmps = make() if make is not None else VirtualDMP.learn(_demo(robot, q0))
        ctrl = Controller(robot, dmps, fused=fused, **kwargs)
        ctrl.reset(RobotState(0.0, q0.copy(), np.zeros(robot.dof)))
        out.append(ctrl)
    assert out[0]._fused is not None, out[0].fused_off_reason
    assert out[1]._fused is None
    return out[0], out[1]


def _compare(fused: Controller, staged: Controller, q0: np.ndarray, ticks: int = 300, seed: int = 0, spread=0.05):
    rng = np.random.default_rng(seed)
    ob = None
    p = fused.robot.update(q0, np.zeros(fused.robot.dof)).p
    t = 0.0
    for k in range(1, ticks + 1):
        t += 1e-3 * (1.0 + 0.5 * (rng.random() < 0.05))  # now and then a late cycle (the DMP's measured dt)
        q = q0 + rng.normal(0.0, spread, q0.shape)
        dq = rng.normal(0.0, 0.4, q0.shape)
        if k % 7 == 1:
            ob = _observation(rng, p, t)
        seen = ob if k % 7 == 1 else None
        a = fused.step(RobotState(t, q.copy(), dq.copy()), seen)
        b = staged.step(RobotState(t, q.copy(), dq.copy()), seen)
        assert a.flags == b.flags, (k, a.flags, b.flags)
        assert (a.dmp_index, a.nullspace_column, a.obstacles_rejected) == (
            b.dmp_index,
            b.nullspace_column,
            b.obstacles_rejected,
        )
        for name in VECTORS:
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=TOL, err_msg=f"{name} @ {k}")
        for name in REFERENCE:
            np.testing.assert_allclose(getattr(a.reference, name), getattr(b.reference, name), rtol=0, atol=TOL)
        assert a.reference.time_scale == pytest.approx(b.reference.time_scale, abs=TOL)
        assert (a.avoidance is None) == (b.avoidance is None)
        if a.avoidance is not None and b.avoidance is not None:
            sa, sb = a.avoidance, b.avoidance
            assert (sa.closest, sa.dropped, sa.contact, sa.saturated) == (
                sb.closest,
                sb.dropped,
                sb.contact,
                sb.saturated,
            )
            for name in ("m", "d_min", "denominator_min", "dm_dt"):
                assert getattr(sa, name) == pytest.approx(getattr(sb, name), abs=TOL, rel=0), name
            for name in ("dm_dq", "dq_obs", "v_obs", "capsule_min_distance"):
                np.testing.assert_allclose(getattr(sa, name), getattr(sb, name), rtol=0, atol=TOL)
    assert fused._fused is not None and fused._fused.ticks == ticks  # every tick ran fused (none fell back)
    np.testing.assert_allclose(fused.dmp._st, staged.dmp._st, rtol=TOL, atol=TOL)  # τ̇ is ~1e3 with random dq
    assert not fused.safety.fault and not staged.safety.fault


@pytest.mark.parametrize(("seed", "reuse"), [(0, False), (1, False), (2, True)])
def test_fused_matches_staged_with_random_states_and_obstacles(robot, seed, reuse):
    fused, staged = _pair(robot, Q_START, avoidance=AvoidanceParams(), reuse_outputs=reuse)
    _compare(fused, staged, Q_START, seed=seed)


def test_fused_matches_staged_at_the_soft_joint_limits(robot):
    """Joints inside the soft band: the limit torque and the own-torque discount of the time scaling (§3.9)."""
    lo, hi = robot.position_limits
    q0 = Q_START.copy()
    q0[1] = hi[1] - 0.05  # inside the 0.15 rad band
    q0[3] = lo[3] + 0.08
    fused, staged = _pair(robot, q0, avoidance=AvoidanceParams())
    _compare(fused, staged, q0, spread=0.01)
    assert fused._tau_jl.any()


def test_fused_matches_staged_with_a_moving_goal_and_a_task_of_two_movements(robot):
    demo = _demo(robot, Q_START, (0.0, 0.05, 0.0))
    g0 = demo.position[-1]

    def goal(t: float) -> tuple[np.ndarray, np.ndarray]:
        return g0 + np.array([0.0, 0.05 * t, 0.0]), np.array([0.0, 0.05, 0.0])

    def dmps() -> list[VirtualDMP]:
        return [VirtualDMP.learn(demo), VirtualDMP.learn(demo)]

    goals: list[Callable | None] = [goal, None]
    fused, staged = _pair(robot, Q_START, dmps=dmps, goals=goals, avoidance=AvoidanceParams())
    _compare(fused, staged, Q_START, ticks=400, spread=0.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"avoidance": None},
        {"avoidance": AvoidanceParams(), "params": ControllerParams(use_nullspace=False)},
        {"avoidance": AvoidanceParams(), "params": ControllerParams(joint_limit_margin=0.0, velocity_limit_onset=0.0)},
        {"avoidance": AvoidanceParams(), "safety": SafetyParams(obstacle_inflation="age")},
        {"avoidance": AvoidanceParams(law="A"), "estimator": None},
    ],
    ids=["no-avoidance", "no-nullspace", "no-limits", "age-rule", "law-A"],
)
def test_fused_matches_staged_in_other_configurations(robot, kwargs):
    fused, staged = _pair(robot, Q_START, **kwargs)
    _compare(fused, staged, Q_START, ticks=150)


def test_fused_matches_staged_on_the_fr3():
    fr3 = RobotModel("fr3")
    q0 = 0.5 * (fr3.position_limits[0] + fr3.position_limits[1])
    fused, staged = _pair(fr3, q0, avoidance=AvoidanceParams())
    _compare(fused, staged, q0, ticks=150, spread=0.02)


@pytest.mark.parametrize(
    ("params", "reason"),
    [
        (ControllerParams(mode="ideal"), "impedance mode"),
        (ControllerParams(obstacle_coupling="flange_steering"), "flange-steering"),
        (ControllerParams(obstacle_split="nullspace_first"), "obstacle split"),
    ],
)
def test_configurations_the_fused_call_does_not_cover_run_staged(robot, params, reason):
    ctrl = Controller(robot, VirtualDMP.learn(_demo(robot, Q_START)), params, avoidance=AvoidanceParams())
    assert ctrl._fused is None and reason in ctrl.fused_off_reason


def test_arrays_the_fused_call_cannot_take_run_the_tick_staged(robot, monkeypatch):
    """An observation whose arrays the avoidance cannot read: the tick runs staged (nothing changed before), which
    rejects the observation and keeps controlling."""
    fused, _ = _pair(robot, Q_START, avoidance=AvoidanceParams())
    field = fused.avoidance
    assert field is not None

    def unreadable(*args: object) -> None:
        raise ShapeError("box rows: mismatched")

    monkeypatch.setattr(field, "kernel_tuples", unreadable)
    seen = Obstacles.workbench().with_spheres(np.array([[0.5, 0.0, 0.6]]), np.array([0.05]))
    out = fused.step(RobotState(1e-3, Q_START.copy(), np.zeros(7)), seen)
    assert np.all(np.isfinite(out.tau_cmd)) and not out.faulted
    assert fused.obstacles_rejected == 1 and "avoidance rejected" in fused.last_rejection
    assert fused._fused is not None and fused._fused.ticks == 0  # the tick ran staged


def test_the_fused_tick_accumulates_no_memory(robot):
    """10^4 ticks with an observation every 33 ticks: the traced memory does not grow (no per-tick array is kept)."""
    fused, _ = _pair(robot, Q_START, avoidance=AvoidanceParams(), reuse_outputs=True)
    q, dq = Q_START.copy(), np.full(7, 0.05)
    ob = Obstacles.workbench().with_spheres(np.array([[0.5, 0.0, 0.6], [0.4, 0.3, 0.5]]), np.array([0.05, 0.08]))
    for k in range(1, 501):  # warm-up: caches, the estimator's tracks
        fused.step(RobotState(k * 1e-3, q, dq), ob if k % 33 == 0 else None)
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        for k in range(501, 10501):
            fused.step(RobotState(k * 1e-3, q, dq), ob if k % 33 == 0 else None)
        after, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert after - before < 4096, f"grew by {after - before} B over 10^4 ticks"
    assert peak - before < 64 * 1024, f"peak {peak - before} B above the start"


def test_outputs_keep_their_values_and_reused_ones_move_on(robot):
    """The default hands out arrays of each tick's own; ``reuse_outputs`` views that the next tick overwrites (a
    copy keeps)."""
    fused, _ = _pair(robot, Q_START, avoidance=AvoidanceParams())
    seen = Obstacles.workbench().with_spheres(np.array([[0.5, 0.0, 0.6]]), np.array([0.05]))
    first = fused.step(RobotState(1e-3, Q_START.copy(), np.zeros(7)), seen)
    tau = first.tau_cmd.copy()
    fused.step(RobotState(2e-3, Q_START + 0.01, np.full(7, 0.1)), seen)
    np.testing.assert_array_equal(first.tau_cmd, tau)
    fused.reuse_outputs = True
    seen = Obstacles.workbench().with_spheres(np.array([[0.5, 0.0, 0.6]]), np.array([0.05]))
    first = fused.step(RobotState(3e-3, Q_START.copy(), np.zeros(7)), seen)
    kept = first.copy()
    tau, y = kept.tau_cmd.copy(), kept.reference.y.copy()
    fused.step(RobotState(4e-3, Q_START + 0.02, np.full(7, 0.2)), seen)
    np.testing.assert_array_equal(kept.tau_cmd, tau)
    np.testing.assert_array_equal(kept.reference.y, y)
    assert not np.array_equal(first.tau_cmd, tau)  # the view itself moved on: the documented contract


@pytest.mark.parametrize("moving_goal", [False, True], ids=["fixed-goal", "moving-goal"])
def test_reused_outputs_are_one_record_that_holds_each_ticks_values(robot, moving_goal):
    """``reuse_outputs`` hands out the same ControlOutput (and reference, avoidance signal) every fused tick, written
    in place: each tick it reads exactly what a controller that builds new records hands out, through rejected
    observations, lost packets (holds: records of their own) and a moving goal."""
    demo = _demo(robot, Q_START, (0.0, 0.05, 0.0))
    g0 = demo.position[-1]

    def goal(t: float) -> tuple[np.ndarray, np.ndarray]:
        return g0 + np.array([0.0, 0.05 * t, 0.0]), np.array([0.0, 0.05, 0.0])

    kwargs = {"dmps": lambda: VirtualDMP.learn(demo), "goals": [goal] if moving_goal else None}
    reuse, _ = _pair(robot, Q_START, avoidance=AvoidanceParams(), reuse_outputs=True, **kwargs)
    fresh, _ = _pair(robot, Q_START, avoidance=AvoidanceParams(), **kwargs)
    rng = np.random.default_rng(11)
    p = robot.update(Q_START, np.zeros(7)).p
    far = Obstacles.workbench().with_spheres(np.array([[5e3, 0.0, 0.0]]), np.array([0.05]))  # rejected: > bound
    fused_records = set()
    for k in range(1, 201):
        q, dq = Q_START + rng.normal(0, 0.02, 7), rng.normal(0, 0.2, 7)
        seen = far if k % 25 == 0 else (_observation(rng, p, k * 1e-3) if k % 7 == 1 else None)
        state = None if k % 60 == 0 else RobotState(k * 1e-3, q, dq)  # a lost packet: the hold
        ticks = reuse._fused.ticks if reuse._fused is not None else 0
        a, b = reuse.step(state, seen), fresh.step(state, seen)
        if reuse._fused is not None and reuse._fused.ticks > ticks:
            fused_records.add(id(a))
        for name in ("t", "flags", "dmp_index", "nullspace_column", "obstacles_rejected"):
            assert getattr(a, name) == getattr(b, name), (k, name)
        for name in ("tau_cmd", "tau_gravity", "tau_task", "tau_null", "e_p", "e_o", "p", "Q", "goal"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=f"tick {k}: {name}")
        assert (a.reference.time_scale, a.reference.x) == (b.reference.time_scale, b.reference.x)
        for name in ("y", "dy", "ddy", "Q_d", "w_d", "dw_d"):
            np.testing.assert_array_equal(getattr(a.reference, name), getattr(b.reference, name), err_msg=name)
        assert (a.avoidance is None) == (b.avoidance is None)
        if a.avoidance is not None and b.avoidance is not None:
            for name in ("m", "d_min", "closest", "dropped", "denominator_min", "contact", "saturated", "dm_dt"):
                assert getattr(a.avoidance, name) == getattr(b.avoidance, name), (k, name)
            for name in ("dm_dq", "dq_obs", "v_obs", "capsule_min_distance"):
                np.testing.assert_array_equal(getattr(a.avoidance, name), getattr(b.avoidance, name), err_msg=name)
    assert fresh.obstacles_rejected == 8 and fresh.safety.missed >= 0
    assert len(fused_records) == 1 and reuse._fused is not None and reuse._fused.ticks > 190


def test_kept_records_and_a_hold_keep_their_gravity_when_pinocchio_runs_again(robot):
    """The fused tick reads M and g from Pinocchio's own buffers (no copies): a kept record's g, and the gravity a
    hold compensates (the last good configuration's, §7.4), must not change when Pinocchio or the tick runs again."""
    ctrl = Controller(robot, VirtualDMP.learn(_demo(robot, Q_START)))
    ctrl.reset(RobotState(0.0, Q_START.copy(), np.zeros(7)))
    assert ctrl._fused is not None
    q1, q2 = Q_START + 0.2, Q_START - 0.1
    g0, g1 = robot.mass_and_gravity(Q_START)[1], robot.mass_and_gravity(q1)[1]
    first = ctrl.step(RobotState(1e-3, Q_START.copy(), np.zeros(7)))
    ctrl.step(RobotState(2e-3, q1, np.zeros(7)))
    robot.mass_and_gravity_in_place(Q_START - 0.3)  # another pass on the same buffers
    held = ctrl.step(None)  # a lost packet: the hold compensates g of q1
    ctrl.step(RobotState(4e-3, q2, np.zeros(7)))  # the next fused tick writes its buffer anew
    assert held.flags & SafetyFlag.PACKET_LOST and not held.faulted and ctrl._fused.ticks == 3
    np.testing.assert_array_equal(first.tau_gravity, g0)
    np.testing.assert_array_equal(held.tau_gravity, g1)


def test_a_copied_controller_gets_its_own_arena_and_goes_on_as_the_original(robot):
    """A deep copy mid-run builds its own arena from the copied state (the stages' state views it, not the
    original's), and the copy and the original agree tick for tick afterwards."""
    fused, _ = _pair(robot, Q_START, avoidance=AvoidanceParams())
    rng = np.random.default_rng(3)
    p = robot.update(Q_START, np.zeros(7)).p
    for k in range(1, 51):
        q, dq = Q_START + rng.normal(0, 0.02, 7), rng.normal(0, 0.2, 7)
        fused.step(RobotState(k * 1e-3, q, dq), _observation(rng, p, k * 1e-3))
    twin = copy.deepcopy(fused)
    assert twin._fused is not None and fused._fused is not None and twin._fused._arena is not fused._fused._arena
    for owned in (twin.impedance._eo_prev, twin.nullspace._Z, twin._tau_jl, twin.avoidance._work.dm_dq):
        assert owned.base is twin._fused._arena
    for k in range(51, 151):
        q, dq = Q_START + rng.normal(0, 0.02, 7), rng.normal(0, 0.2, 7)
        seen = _observation(rng, p, k * 1e-3) if k % 5 == 0 else None
        a = fused.step(RobotState(k * 1e-3, q.copy(), dq.copy()), seen)
        b = twin.step(RobotState(k * 1e-3, q.copy(), dq.copy()), seen)
        np.testing.assert_array_equal(a.tau_cmd, b.tau_cmd)
        assert a.flags == b.flags
    assert twin._fused.ticks == 100


def test_limits_and_gains_changed_at_run_time_hold_on_both_paths(robot):
    """The torque clip, the rate limit and the nullspace damping set on a running controller (by assignment or in
    place) act on the fused tick as on the staged one; the gains are fixed (``params`` cannot be replaced)."""
    fused, staged = _pair(robot, Q_START, avoidance=AvoidanceParams())
    p = robot.update(Q_START, np.zeros(7)).p
    seen = Obstacles().with_spheres([p + np.array([0.12, 0.0, 0.0])], [0.05])
    rng = np.random.default_rng(4)
    for k in range(1, 61):
        if k == 10:
            for c in (fused, staged):
                c.safety.tau_max = 2.0
        if k == 25:
            for c in (fused, staged):
                c.safety.tau_max[:] = 30.0  # in place
                c.safety.max_step = 0.05
                c.nullspace.damping = 0.0
        q, dq = Q_START + 0.002 * k, rng.normal(0.0, 0.3, 7)
        a = fused.step(RobotState(k * 1e-3, q.copy(), dq.copy()), seen)
        b = staged.step(RobotState(k * 1e-3, q.copy(), dq.copy()), seen)
        np.testing.assert_allclose(a.tau_cmd, b.tau_cmd, rtol=0, atol=TOL, err_msg=f"tick {k}")
        np.testing.assert_allclose(a.tau_null, b.tau_null, rtol=0, atol=TOL)
        assert a.flags == b.flags
        if 10 <= k < 25:  # clipped to 2 Nm, then brought down at the rate limit
            assert a.flags & SafetyFlag.TORQUE_CLIPPED
    assert fused._fused is not None and fused._fused.ticks == 60
    with pytest.raises(AttributeError):
        fused.params = ControllerParams()  # type: ignore[misc]


def test_every_scalar_slot_of_the_arena_is_set(robot, monkeypatch):
    """The SC_* indices (control/_fused.py) and the arena's list of them (control/_arena.py) are kept in step by
    hand: a slot the list misses stops the build instead of reaching the kernel as 0."""
    from pliant.control import _fused as F

    n = F.N_SCALAR_PARAMS
    monkeypatch.setattr(F, "N_SCALAR_PARAMS", n + 1)  # one slot more than the list sets
    with pytest.raises(RuntimeError, match=rf"scalar slots \[{n}\]"):
        _pair(robot, Q_START, avoidance=AvoidanceParams())
