"""AvoidanceField.evaluate: bookkeeping vs the geometry API, invalid rows, influence, slots, self-collision,
and the real iiwa model."""

from __future__ import annotations

import numpy as np
import pytest
from avoidance_chain import RandomChain, clear_scene

from pliant.avoidance.params import AvoidanceParams
from pliant.avoidance.signal import AvoidanceField, is_finite_signal
from pliant.errors import ConfigError
from pliant.geometry.distances import capsule_capsule, capsule_plane, capsule_sphere
from pliant.geometry.obstacles import Obstacles
from pliant.robot.model import RobotModel


def test_distances_and_closest_match_the_geometry_api(chain: RandomChain, vel_limits: np.ndarray) -> None:
    rng = np.random.default_rng(0)
    field = AvoidanceField(AvoidanceParams(self_collision=True), vel_limits)
    for trial in range(10):
        q = rng.uniform(-2, 2, 7)
        ob = clear_scene(chain, q, 1 + trial, rng)
        kin = chain.kin(q)
        c = kin.capsules
        sig = field.evaluate(kin, ob)
        ds = capsule_sphere(c.A, c.B, c.radius, ob.sphere_centers, ob.sphere_radii).distance
        dp = capsule_plane(c.A, c.B, c.radius, ob.plane_points, ob.plane_normals).distance
        dc = capsule_capsule(c.A, c.B, c.radius, ob.capsule_A, ob.capsule_B, ob.capsule_radii).distance
        dself = capsule_capsule(c.A, c.B, c.radius, c.A, c.B, c.radius).distance
        per = np.concatenate([ds, dp, dc], axis=1).min(axis=1)
        for a, b in [(0, 4), (0, 5), (1, 4), (1, 5)]:
            per[a] = min(per[a], dself[a, b])
            per[b] = min(per[b], dself[a, b])
        np.testing.assert_allclose(sig.capsule_min_distance, per, rtol=0, atol=1e-14)
        assert sig.d_min == pytest.approx(per.min(), abs=1e-14)
        i, kind, row = sig.closest
        ref = {"sphere": ds, "plane": dp, "capsule": dc}
        got = dself[i, row] if kind == "self" else ref[kind][i, row]
        assert got == pytest.approx(sig.d_min, abs=1e-14)
        np.testing.assert_allclose(sig.v_obs, kin.J @ sig.dq_obs, atol=1e-15)
        assert sig.contact == (sig.d_min <= 0.0) and sig.dropped == 0


def test_invalid_rows_are_dropped_counted_and_match_sanitized(chain: RandomChain, vel_limits: np.ndarray) -> None:
    rng = np.random.default_rng(1)
    q = rng.uniform(-2, 2, 7)
    kin = chain.kin(q)
    good = clear_scene(chain, q, 8, rng)
    c, r, v = good.sphere_centers.copy(), good.sphere_radii.copy(), good.sphere_velocities.copy()
    c[1, 0], c[4, 2], r[5], v[6, 1] = np.nan, np.inf, -0.1, np.nan
    bad = Obstacles(
        sphere_centers=c,
        sphere_radii=r,
        sphere_velocities=v,
        plane_points=np.vstack([good.plane_points, [[0, 0, np.nan]], [[0, 0, 0]], [[0, 0, 0]]]),
        plane_normals=np.vstack([good.plane_normals * 3.0, [[0, 0, 1]], [[0, 0, 0]], [[0, 0, 1]]]),
        plane_influence=np.concatenate([good.plane_influence, [np.nan, 0.1, np.inf]]),
        capsule_A=np.vstack([good.capsule_A, [[np.nan, 0, 0]]]),
        capsule_B=np.vstack([good.capsule_B, [[0, 0, 0]]]),
        capsule_radii=np.concatenate([good.capsule_radii, [0.1]]),
    )
    field = AvoidanceField(AvoidanceParams(), vel_limits)
    sig = field.evaluate(kin, bad)
    clean, dropped = bad.sanitized()
    assert sig.dropped == dropped == 8
    assert is_finite_signal(sig)
    ref = AvoidanceField(AvoidanceParams(), vel_limits).evaluate(kin, clean)
    assert sig.m == pytest.approx(ref.m, rel=1e-14) and sig.d_min == ref.d_min
    np.testing.assert_allclose(sig.dq_obs, ref.dq_obs, rtol=1e-12, atol=1e-15)
    assert sig.closest[1] == ref.closest[1]  # rows index the raw obstacles; kinds agree
    all_bad = Obstacles().with_spheres([[np.nan, 0, 0]], [0.1])
    empty = field.evaluate(kin, all_bad)
    assert empty.dropped == 1 and empty.m == 0.38 and np.all(empty.dq_obs == 0.0)


def test_plane_influence_scales_the_distance(chain: RandomChain, vel_limits: np.ndarray) -> None:
    """The workbench (influence 0.10 m) is felt below 0.10 m and not above (docs/algorithm.md §6.2)."""
    q = np.random.default_rng(2).uniform(-1, 1, 7)
    kin = chain.kin(q)
    c = kin.capsules
    low = np.minimum(c.A[:, 2], c.B[:, 2]) - c.radius
    field = AvoidanceField(AvoidanceParams(), vel_limits)
    at = field.evaluate(kin, Obstacles.workbench(height=low.min() - 0.11))
    assert at.m == 0.38 and np.all(at.dm_dq == 0.0)
    near = field.evaluate(kin, Obstacles.workbench(height=low.min() - 0.05))
    # One active pair at d = 0.05 scaled to 0.05 * 0.38 / 0.1 = 0.19: 1/m = 1/ρ + (w_i/W)(1/0.19 - 1/ρ).
    i = int(np.argmin(low))
    expect = 1.0 / (1 / 0.38 + c.weight[i] / c.weight.sum() * (1 / 0.19 - 1 / 0.38))
    others = np.sort(low)[1] - (low.min() - 0.05)
    assert others > 0.1  # only one capsule within the plane's influence
    assert near.m == pytest.approx(expect, rel=1e-12)
    nan_infl = Obstacles(plane_points=[[0, 0, low.min() - 0.11]], plane_normals=[[0, 0, 1]])
    assert field.evaluate(kin, nan_infl).m < 0.38  # NaN influence -> ρ: felt at 0.11 m


def test_fixed_slots_dilute_without_jumps(chain: RandomChain, vel_limits: np.ndarray) -> None:
    rng = np.random.default_rng(3)
    q = rng.uniform(-2, 2, 7)
    kin = chain.kin(q)
    ob = clear_scene(chain, q, 3, rng)
    far = ob.with_spheres(np.vstack([ob.sphere_centers, [[50.0, 0, 0]]]), np.append(ob.sphere_radii, 0.1))
    free = AvoidanceField(AvoidanceParams(), vel_limits)
    fixed = AvoidanceField(AvoidanceParams(obstacle_slots=8), vel_limits)
    assert fixed.evaluate(kin, ob).m == pytest.approx(fixed.evaluate(kin, far).m, rel=1e-14)
    assert free.evaluate(kin, ob).m != pytest.approx(free.evaluate(kin, far).m, rel=1e-6)  # N changes: a jump
    assert fixed.evaluate(kin, ob).m > free.evaluate(kin, ob).m  # more slots at ρ raise m


def test_self_collision_pairs_only_when_enabled(chain: RandomChain, vel_limits: np.ndarray) -> None:
    q = np.zeros(7)
    kin = chain.kin(q)
    off = AvoidanceField(AvoidanceParams(), vel_limits).pair_table(kin, Obstacles.none())
    assert off.distance.shape == (6, 0)
    on = AvoidanceField(AvoidanceParams(self_collision=True), vel_limits).pair_table(kin, Obstacles.none())
    assert on.kinds == ("self", "self") and on.rows == (4, 5)
    finite = np.isfinite(on.distance)
    assert finite.sum() == 4 and set(zip(*np.nonzero(finite), strict=True)) == {(0, 0), (1, 0), (0, 1), (1, 1)}
    c = kin.capsules
    ref = capsule_capsule(c.A, c.B, c.radius, c.A, c.B, c.radius).distance
    np.testing.assert_allclose(on.distance[:2], ref[:2, 4:6], atol=1e-15)


def test_real_iiwa_signal(vel_limits: np.ndarray) -> None:
    """On the shipped iiwa: the workbench is felt by no capsule at q0 (influence 0.1 m), a sphere near the
    elbow gives a B' signal that raises m, and ∂m/∂q matches FD through RobotModel's kinematics."""
    robot = RobotModel()
    q0 = np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
    field = AvoidanceField(AvoidanceParams(), robot.velocity_limit)
    kin = robot.update(q0, np.zeros(7))
    assert field.evaluate(kin, Obstacles.workbench()).m == 0.38
    elbow = kin.capsules.B[1]
    ob = Obstacles.workbench().with_spheres([elbow + np.array([0.0, 0.3, 0.0])], [0.1])
    sig = field.evaluate(kin, ob)
    assert sig.closest[1] == "sphere" and 0.0 < sig.d_min < 0.1 and sig.m < 0.38
    assert sig.dm_dq @ sig.dq_obs > 0.0
    h = 1e-6
    fd = np.array(
        [
            (
                field.evaluate(robot.update(q0 + h * e, np.zeros(7)), ob).m
                - field.evaluate(robot.update(q0 - h * e, np.zeros(7)), ob).m
            )
            / (2 * h)
            for e in np.eye(7)
        ]
    )
    np.testing.assert_allclose(fd, sig.dm_dq, rtol=1e-5, atol=1e-10)


def test_task_speed_bound_scales_only_v_obs(chain: RandomChain, vel_limits: np.ndarray) -> None:
    """max_task_speed: v_obs = f J q̇_obs with f = min(1, v_max / ||(J q̇_obs)_P||); q̇_obs itself is unchanged."""
    rng = np.random.default_rng(5)
    free = AvoidanceField(AvoidanceParams(), vel_limits)
    capped = AvoidanceField(AvoidanceParams(max_task_speed=0.05), vel_limits)
    n_scaled = 0
    for trial in range(20):
        q = rng.uniform(-2, 2, 7)
        kin = chain.kin(q)
        ob = clear_scene(chain, q, 1 + trial % 5, rng)
        a, b = free.evaluate(kin, ob), capped.evaluate(kin, ob)
        np.testing.assert_array_equal(b.dq_obs, a.dq_obs)
        twist = kin.J @ a.dq_obs
        f = min(1.0, 0.05 / np.linalg.norm(twist[:3])) if np.any(twist[:3]) else 1.0
        np.testing.assert_allclose(b.v_obs, f * twist, atol=1e-15)
        assert np.linalg.norm(b.v_obs[:3]) <= 0.05 + 1e-15
        n_scaled += f < 1.0
        assert b.saturated == (a.saturated or f < 1.0)
    assert n_scaled >= 3  # the bound acted in the sample


def test_params_validation(vel_limits: np.ndarray) -> None:
    for bad in [
        {"kappa": -1.0},
        {"rho": 0.0},
        {"d_min": 0.5},
        {"law": "X"},
        {"saturation": "x"},
        {"influence": -0.1},
        {"obstacle_slots": -1},
        {"self_pairs": ((1, 1),)},
        {"self_pairs": ((1, 5), (5, 1))},
        {"lambda_c": float("nan")},
        {"max_task_speed": 0.0},
        {"max_task_speed": float("inf")},
    ]:
        with pytest.raises(ConfigError):
            AvoidanceParams(**bad)  # type: ignore[arg-type]
    with pytest.raises(ConfigError):
        AvoidanceField(AvoidanceParams(), -vel_limits)
    field = AvoidanceField(AvoidanceParams(self_collision=True, self_pairs=((1, 9),)), vel_limits)
    with pytest.raises(ConfigError):
        field.evaluate(RandomChain(0).kin(np.zeros(7)), Obstacles.none())


def test_centre_crossing_the_axis_keeps_last_normal(chain: RandomChain, vel_limits: np.ndarray) -> None:
    """δ -> 0 (docs/algorithm.md §6.1): the field reuses the previous tick's normal, so the push keeps its direction."""
    q = np.array([0.3, -0.6, 0.4, 1.1, -0.2, 0.5, 0.1])
    kin = chain.kin(q)
    c = kin.capsules
    mid = 0.5 * (c.A[3] + c.B[3])
    axis = (c.B[3] - c.A[3]) / np.linalg.norm(c.B[3] - c.A[3])
    fresh_dirs = []
    for v in (np.cross(axis, [1.0, 0, 0]), np.cross(axis, [0, 1.0, 0]), np.cross(axis, [0, 0, 1.0])):
        v /= np.linalg.norm(v)
        field = AvoidanceField(AvoidanceParams(), vel_limits)
        before = field.pair_table(kin, Obstacles().with_spheres([mid - 1e-3 * v], [0.02]))
        on_axis = Obstacles().with_spheres([mid], [0.02])
        after = field.pair_table(kin, on_axis)
        g0, g1 = before.gradient[3, 0], after.gradient[3, 0]
        assert g0 @ g1 == pytest.approx(np.linalg.norm(g0) * np.linalg.norm(g1), rel=1e-6)
        fresh_dirs.append(AvoidanceField(AvoidanceParams(), vel_limits).pair_table(kin, on_axis).gradient[3, 0])
        assert is_finite_signal(field.evaluate(kin, on_axis))
    # Without a history the fallback is one fixed perpendicular: it cannot match all three directions.
    assert np.allclose(fresh_dirs[0], fresh_dirs[1]) and np.allclose(fresh_dirs[1], fresh_dirs[2])
