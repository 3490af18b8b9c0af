"""The velocity-aware barrier (docs/algorithm.md §6.9): ∂m/∂t from the obstacle velocities against finite
differences in time, the CBF-like rate condition on a head-on sphere, bit-identity with the option off, NaN
velocities dropped."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from avoidance_chain import RandomChain, clear_scene

from pliant.avoidance.law import avoidance_velocity
from pliant.avoidance.params import AvoidanceParams
from pliant.avoidance.signal import AvoidanceField, is_finite_signal
from pliant.errors import ConfigError
from pliant.geometry.box import capsule_box
from pliant.geometry.obstacles import Obstacles
from pliant.geometry.quaternion import quat_exp, quat_to_rotmat

H = 1e-6  # time step of the central differences [s]


def _boxes_near(chain: RandomChain, q: np.ndarray, n: int, rng: np.random.Generator, clear: float):
    """n random boxes around the arm, at least ``clear`` [m] from every capsule."""
    caps = chain.kin(q).capsules
    out: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    while len(out) < n:
        k = rng.integers(0, 6)
        c = caps.A[k] + rng.uniform() * (caps.B[k] - caps.A[k]) + rng.normal(0.0, 0.25, 3)
        R = quat_to_rotmat(quat_exp(rng.normal(0.0, 1.0, 3)))
        h = rng.uniform(0.02, 0.15, 3)
        if capsule_box(caps.A, caps.B, caps.radius, [c], [R], [h]).distance.min() > clear:
            out.append((c, R, h))
    return tuple(np.array(a) for a in zip(*out, strict=True))


def _moved(ob: Obstacles, dt: float) -> Obstacles:
    """Every obstacle moved by its velocity for ``dt`` [s] (boxes translate, capsule endpoints move apart)."""
    assert ob.sphere_velocities is not None and ob.box_velocities is not None
    assert ob.capsule_velocities_A is not None and ob.capsule_velocities_B is not None
    return replace(
        ob,
        sphere_centers=ob.sphere_centers + dt * ob.sphere_velocities,
        capsule_A=ob.capsule_A + dt * ob.capsule_velocities_A,
        capsule_B=ob.capsule_B + dt * ob.capsule_velocities_B,
        box_centers=ob.box_centers + dt * ob.box_velocities,
    )


def _moving_scene(chain: RandomChain, q: np.ndarray, rng: np.random.Generator, kinds: str) -> Obstacles:
    """Spheres, a limb capsule, the plane and (with "box" in kinds) boxes, each with random velocities [m/s]."""
    ob = clear_scene(chain, q, 4, rng)
    if "box" in kinds:
        ob = ob.with_boxes(*_boxes_near(chain, q, 3, rng, 0.01))
    return replace(
        ob,
        sphere_velocities=rng.normal(0.0, 0.5, (ob.n_spheres, 3)) if "sphere" in kinds else None,
        capsule_velocities_A=rng.normal(0.0, 0.5, (ob.n_capsules, 3)) if "capsule" in kinds else None,
        capsule_velocities_B=rng.normal(0.0, 0.5, (ob.n_capsules, 3)) if "capsule" in kinds else None,
        box_velocities=rng.normal(0.0, 0.5, (ob.n_boxes, 3)) if "box" in kinds else None,
    )


@pytest.mark.parametrize("kinds", ["sphere", "capsule", "box", "sphere capsule box"])
@pytest.mark.parametrize("saturation", ["hard", "soft"])
def test_dm_dt_matches_a_time_difference_of_m(chain: RandomChain, vel_limits: np.ndarray, kinds, saturation) -> None:
    """∂m/∂t = (m(t + h) - m(t - h)) / 2h with every obstacle moved by its velocity, robot fixed (self pairs on)."""
    rng = np.random.default_rng(hash(kinds) % 1000 + (saturation == "soft"))
    params = AvoidanceParams(saturation=saturation, self_collision=True)
    checked = 0
    for _ in range(12):
        q = rng.uniform(-2, 2, 7)
        kin = chain.kin(q)
        ob = _moving_scene(chain, q, rng, kinds)
        sig = AvoidanceField(params, vel_limits).evaluate(kin, ob)
        m_plus = AvoidanceField(params, vel_limits).evaluate(kin, _moved(ob, H)).m
        m_minus = AvoidanceField(params, vel_limits).evaluate(kin, _moved(ob, -H)).m
        fd = (m_plus - m_minus) / (2 * H)
        assert sig.dm_dt == pytest.approx(fd, rel=1e-5, abs=1e-8)
        checked += sig.dm_dt != 0.0
    assert checked >= 6  # most scenes have a moving obstacle in the influence zone


def test_static_obstacles_and_planes_give_no_rate(chain: RandomChain, vel_limits: np.ndarray) -> None:
    rng = np.random.default_rng(3)
    q = rng.uniform(-2, 2, 7)
    ob = clear_scene(chain, q, 5, rng).with_boxes(*_boxes_near(chain, q, 2, rng, 0.01))
    sig = AvoidanceField(AvoidanceParams(self_collision=True), vel_limits).evaluate(chain.kin(q), ob)
    assert sig.m < 0.38 and sig.dm_dt == 0.0


def _head_on(chain: RandomChain, speed: float, gap: float = 0.08) -> tuple[np.ndarray, Obstacles]:
    """A sphere of radius 5 cm ``gap`` [m] from the forearm capsule's middle, flying at it at ``speed`` [m/s]."""
    q = np.array([0.3, -0.5, 0.8, -1.0, 0.4, 0.9, -0.2])
    caps = chain.kin(q).capsules
    mid = 0.5 * (caps.A[3] + caps.B[3])
    axis = caps.B[3] - caps.A[3]
    away = np.cross(axis, [0.3, 0.2, 1.0])
    away /= np.linalg.norm(away)
    centre = mid + away * (caps.radius[3] + 0.05 + gap)
    ob = Obstacles().with_spheres([centre], [0.05], [-speed * away])
    return q, ob


@pytest.mark.parametrize("speed", [0.3, 1.0, 2.0])
@pytest.mark.parametrize("gain", [0.0, 2.0])
def test_head_on_sphere_keeps_the_rate_condition(
    chain: RandomChain, vel_limits: np.ndarray, speed: float, gain: float
) -> None:
    """With the option, ṁ = q̇_cᵀ q̇_obs + ∂m/∂t >= -γ m when q̇_obs is not saturated (a loose joint velocity
    bound here; the default one is checked below); B' alone violates it at 2 m/s."""
    q, ob = _head_on(chain, speed, gap=0.25)
    kin = chain.kin(q)
    on = AvoidanceParams(velocity_aware=True, velocity_fraction=10.0, velocity_gain=gain)
    sig = AvoidanceField(on, vel_limits).evaluate(kin, ob)
    assert not sig.saturated and sig.dm_dt < 0.0
    assert np.linalg.norm(sig.dm_dq) >= on.velocity_lambda
    m_dot = float(sig.dm_dq @ sig.dq_obs) + sig.dm_dt
    alpha = on.velocity_gain * sig.m
    assert m_dot >= -alpha * (1 + 1e-12)
    off = AvoidanceField(replace(on, velocity_aware=False), vel_limits).evaluate(kin, ob)
    m_dot_off = float(off.dm_dq @ off.dq_obs) + off.dm_dt
    assert off.dm_dt == sig.dm_dt and off.m == sig.m
    if -sig.dm_dt > alpha:  # the obstacles alone break the bound: the compensation adds exactly what is missing
        assert m_dot == pytest.approx(m_dot_off - sig.dm_dt - alpha, rel=1e-12)
    if speed == 2.0:
        assert m_dot_off < -alpha  # B' alone lets the fast sphere shrink m faster than α(m)


def test_receding_obstacle_gets_no_compensation(chain: RandomChain, vel_limits: np.ndarray) -> None:
    q, ob = _head_on(chain, -0.5)  # flying away
    kin = chain.kin(q)
    on = AvoidanceField(AvoidanceParams(velocity_aware=True), vel_limits).evaluate(kin, ob)
    off = AvoidanceField(AvoidanceParams(), vel_limits).evaluate(kin, ob)
    assert on.dm_dt > 0.0
    assert np.array_equal(on.dq_obs, off.dq_obs)


def test_option_off_is_the_law_alone_bit_for_bit(chain: RandomChain, vel_limits: np.ndarray) -> None:
    """Off: velocities change nothing but ``dm_dt``, and q̇_obs is eq. (14) of the same m and q̇_c exactly."""
    rng = np.random.default_rng(5)
    for law in ("B'", "A", "L"):
        params = AvoidanceParams(law=law, self_collision=True)
        for _ in range(5):
            q = rng.uniform(-2, 2, 7)
            kin = chain.kin(q)
            ob = _moving_scene(chain, q, rng, "sphere capsule box")
            still = replace(
                ob, sphere_velocities=None, capsule_velocities_A=None, capsule_velocities_B=None, box_velocities=None
            )
            a = AvoidanceField(params, vel_limits).evaluate(kin, ob)
            b = AvoidanceField(params, vel_limits).evaluate(kin, still)
            for name in ("m", "d_min", "denominator_min", "saturated", "closest", "dropped"):
                assert getattr(a, name) == getattr(b, name), name
            for name in ("dm_dq", "dq_obs", "v_obs", "capsule_min_distance"):
                assert np.array_equal(getattr(a, name), getattr(b, name)), name
            ref, _, _ = avoidance_velocity(a.dm_dq, a.m, params, vel_limits, dm_dt=a.dm_dt)
            assert np.array_equal(a.dq_obs, ref)
            assert b.dm_dt == 0.0


def test_option_on_changes_only_the_law(chain: RandomChain, vel_limits: np.ndarray) -> None:
    """On: m, q̇_c and ∂m/∂t are those of the option off; q̇_obs adds a non-negative multiple of q̇_c."""
    rng = np.random.default_rng(6)
    params = AvoidanceParams(velocity_fraction=10.0, velocity_gain=0.0)  # γ = 0: every approach is compensated
    while True:
        q = rng.uniform(-2, 2, 7)
        kin = chain.kin(q)
        ob = _moving_scene(chain, q, rng, "sphere capsule box")
        off = AvoidanceField(params, vel_limits).evaluate(kin, ob)
        if off.dm_dt < 0.0:
            break
    on = AvoidanceField(replace(params, velocity_aware=True), vel_limits).evaluate(kin, ob)
    assert on.m == off.m and on.dm_dt == off.dm_dt and np.array_equal(on.dm_dq, off.dm_dq)
    g = on.dm_dq
    extra = on.dq_obs - off.dq_obs
    c = float(extra @ g) / float(g @ g)
    assert c > 0.0
    np.testing.assert_allclose(extra, c * g, rtol=0, atol=1e-12 * np.abs(extra).max())


def test_compensation_is_bounded_by_the_joint_velocity_bound(chain: RandomChain, vel_limits: np.ndarray) -> None:
    q, ob = _head_on(chain, 20.0)
    params = AvoidanceParams(velocity_aware=True)
    sig = AvoidanceField(params, vel_limits).evaluate(chain.kin(q), ob)
    assert sig.saturated and is_finite_signal(sig)
    assert np.max(np.abs(sig.dq_obs) / (params.velocity_fraction * vel_limits)) == pytest.approx(1.0, rel=1e-12)


def test_nan_velocities_drop_the_row(chain: RandomChain, vel_limits: np.ndarray) -> None:
    rng = np.random.default_rng(7)
    q = rng.uniform(-2, 2, 7)
    kin = chain.kin(q)
    ob = _moving_scene(chain, q, rng, "sphere capsule box")
    sv, va, vb, vx = (a.copy() for a in (ob.sphere_velocities, ob.capsule_velocities_A, ob.capsule_velocities_B,
                                         ob.box_velocities))  # fmt: skip
    sv[0, 1], va[0, 2], vx[1, 0] = np.nan, np.inf, np.nan
    bad = replace(ob, sphere_velocities=sv, capsule_velocities_A=va, capsule_velocities_B=vb, box_velocities=vx)
    clean, dropped = bad.sanitized()
    assert dropped == 3
    params = AvoidanceParams(velocity_aware=True)
    sig = AvoidanceField(params, vel_limits).evaluate(kin, bad)
    ref = AvoidanceField(params, vel_limits).evaluate(kin, clean)
    assert sig.dropped == 3 and is_finite_signal(sig)
    assert sig.m == pytest.approx(ref.m, rel=1e-14) and sig.dm_dt == pytest.approx(ref.dm_dt, rel=1e-12, abs=1e-15)
    np.testing.assert_allclose(sig.dq_obs, ref.dq_obs, rtol=1e-12, atol=1e-15)
    vb[0, 0] = np.nan  # endpoint B alone
    assert AvoidanceField(params, vel_limits).evaluate(kin, replace(ob, capsule_velocities_B=vb)).dropped == 1


@pytest.mark.parametrize(
    ("field", "value"),
    [("velocity_aware", 1), ("velocity_gain", -1.0), ("velocity_gain", np.inf), ("velocity_gain", True),
     ("velocity_lambda", 0.0), ("velocity_lambda", np.nan)],
)  # fmt: skip
def test_bad_velocity_aware_params_are_rejected(field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=f"AvoidanceParams.{field}"):
        AvoidanceParams(**{field: value})  # type: ignore[arg-type]


def test_avoidance_velocity_rejects_a_non_finite_rate(vel_limits: np.ndarray) -> None:
    with pytest.raises(ConfigError, match="dm_dt"):
        avoidance_velocity(np.ones(7) * 0.1, 0.2, AvoidanceParams(velocity_aware=True), vel_limits, dm_dt=np.nan)
