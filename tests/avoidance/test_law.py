"""Eq. (14): B' and A never decrease m, are exactly zero when nothing is near, stay finite at contact;
the printed law L fails the pincer case of docs/algorithm.md §6.5."""

from __future__ import annotations

import numpy as np
import pytest
from avoidance_chain import RandomChain, clear_scene

from pliant.avoidance.law import avoidance_velocity
from pliant.avoidance.params import AvoidanceParams
from pliant.avoidance.signal import AvoidanceField, is_finite_signal
from pliant.errors import ConfigError
from pliant.geometry.obstacles import Obstacles


def _near_scene(chain: RandomChain, q: np.ndarray, rng: np.random.Generator, n: int, gap: float) -> Obstacles:
    """n spheres at surface distance ``gap`` +- from random capsule points (may overlap others)."""
    caps = chain.kin(q).capsules
    i = rng.integers(0, 6, n)
    p = caps.A[i] + rng.uniform(0, 1, (n, 1)) * (caps.B[i] - caps.A[i])
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    ro = rng.uniform(0.03, 0.1, n)
    c = p + u * (caps.radius[i] + ro + gap * rng.uniform(0.2, 1.5, n))[:, None]
    low = min(caps.A[:, 2].min(), caps.B[:, 2].min()) - 0.3
    return Obstacles.workbench(height=low).with_spheres(c, ro)


@pytest.mark.parametrize("law", ["B'", "A"])
@pytest.mark.parametrize("gap", [0.2, 0.05, 0.005, -0.05])
def test_safe_laws_never_decrease_m(chain: RandomChain, vel_limits: np.ndarray, law: str, gap: float) -> None:
    rng = np.random.default_rng(int(abs(gap) * 1000) + 7)
    field = AvoidanceField(AvoidanceParams(law=law), vel_limits)  # type: ignore[arg-type]
    active = 0
    for _ in range(40):
        q = rng.uniform(-2, 2, 7)
        sig = field.evaluate(chain.kin(q), _near_scene(chain, q, rng, int(rng.integers(1, 8)), gap))
        assert is_finite_signal(sig)
        assert sig.dm_dq @ sig.dq_obs >= 0.0
        assert np.all(np.abs(sig.dq_obs) <= 0.5 * vel_limits * (1 + 1e-12))
        if sig.dm_dq @ sig.dq_obs > 1e-9:
            active += 1
    assert active >= 30


def test_safe_laws_raise_m_along_the_step(chain: RandomChain, vel_limits: np.ndarray) -> None:
    """Not only q̇_cᵀ q̇_obs >= 0: m measured after a small step along q̇_obs is larger."""
    rng = np.random.default_rng(3)
    for law in ("B'", "A"):
        field = AvoidanceField(AvoidanceParams(law=law), vel_limits)  # type: ignore[arg-type]
        raised = 0
        for _ in range(20):
            q = rng.uniform(-2, 2, 7)
            ob = clear_scene(chain, q, 3, rng)
            sig = field.evaluate(chain.kin(q), ob)
            if sig.d_min <= 2 * field.params.d_min:  # floored pairs do not move m
                continue
            predicted = 1e-5 * sig.dm_dq @ sig.dq_obs
            if predicted < 1e-9:
                continue
            after = field.evaluate(chain.kin(q + 1e-5 * sig.dq_obs), ob)
            assert after.m - sig.m == pytest.approx(predicted, rel=0.05)
            raised += 1
        assert raised >= 10


@pytest.mark.parametrize("law", ["B'", "A", "L"])
def test_zero_signal_when_far_or_empty(chain: RandomChain, vel_limits: np.ndarray, law: str) -> None:
    params = AvoidanceParams(law=law)  # type: ignore[arg-type]
    field = AvoidanceField(params, vel_limits)
    q = np.random.default_rng(0).uniform(-1, 1, 7)
    kin = chain.kin(q)
    empty = field.evaluate(kin, Obstacles.none())
    assert empty.m == params.rho and empty.d_min == np.inf and empty.closest == (-1, "none", -1)
    assert np.all(empty.dq_obs == 0.0) and np.all(empty.v_obs == 0.0) and np.all(empty.dm_dq == 0.0)
    caps = kin.capsules
    far_c = caps.A.mean(axis=0) + np.array([[3.0, 0, 0], [0, 3.0, 0], [0, 0, 4.0]])
    zmin = min(caps.A[:, 2].min(), caps.B[:, 2].min())
    low = Obstacles.workbench(height=zmin - 0.15 - caps.radius.max(), influence=0.1)
    far = field.evaluate(kin, low.with_spheres(far_c, [0.1, 0.1, 0.1]))
    assert far.m == params.rho  # exactly: every pair saturated
    assert np.all(far.dq_obs == 0.0) and np.all(far.dm_dq == 0.0)
    assert 0.0 < far.d_min < np.inf


@pytest.mark.parametrize("law", ["B'", "A", "L"])
def test_finite_at_contact_and_in_penetration(chain: RandomChain, vel_limits: np.ndarray, law: str) -> None:
    field = AvoidanceField(AvoidanceParams(law=law), vel_limits)  # type: ignore[arg-type]
    q = np.random.default_rng(1).uniform(-1, 1, 7)
    caps = chain.kin(q).capsules
    mid = 0.5 * (caps.A[3] + caps.B[3])
    axis = caps.B[3] - caps.A[3]
    perp = np.cross(axis, [0.3, 0.1, 1.0])
    perp /= np.linalg.norm(perp)
    for depth in [0.0, 1e-4, 0.05, caps.radius[3] + 0.05]:  # contact ... centre on the axis
        c = mid + perp * (caps.radius[3] + 0.05 - depth)
        for _ in range(2):  # twice: the second tick uses the stored normal
            sig = field.evaluate(chain.kin(q), Obstacles().with_spheres([c], [0.05]))
            assert is_finite_signal(sig) and sig.contact
            assert sig.d_min == pytest.approx(-depth, abs=1e-12)
            # The floored pair dominates: m ~ (W / w_i) d_min = 5 d_min for a weight-2 capsule.
            assert field.params.d_min <= sig.m <= 5e-3
        if law != "L":
            assert sig.dm_dq @ sig.dq_obs >= 0.0


def _pincer(chain: RandomChain, law: str, vel_limits: np.ndarray):
    """Two spheres squeezing capsule C4 from opposite sides, 2 mm and 20 mm away (docs/algorithm.md §6.5)."""
    q = np.array([0.3, -0.6, 0.4, 1.1, -0.2, 0.5, 0.1])
    kin = chain.kin(q)
    caps = kin.capsules
    i = 3
    mid = 0.5 * (caps.A[i] + caps.B[i])
    axis = caps.B[i] - caps.A[i]
    v = np.cross(axis, [0.2, 1.0, 0.3])
    v /= np.linalg.norm(v)
    ro = 0.06
    c = np.array([mid + v * (caps.radius[i] + ro + 0.002), mid - v * (caps.radius[i] + ro + 0.02)])
    ob = Obstacles().with_spheres(c, [ro, ro])
    field = AvoidanceField(AvoidanceParams(law=law), vel_limits)  # type: ignore[arg-type]
    return field, q, ob


def test_printed_law_fails_the_pincer(chain: RandomChain, vel_limits: np.ndarray) -> None:
    field, q, ob = _pincer(chain, "L", vel_limits)
    sig = field.evaluate(chain.kin(q), ob)
    assert sig.d_min > 0.0 and sig.closest[0] == 3
    assert sig.denominator_min < 0.0  # 1 + ξ ||q̇_c||² < 0
    assert sig.dm_dq @ sig.dq_obs < 0.0  # it lowers m ...
    after = field.evaluate(chain.kin(q + 0.01 * sig.dq_obs / np.abs(sig.dq_obs).max()), ob)
    assert after.m < sig.m
    assert after.d_min < sig.d_min  # ... and pushes the link into the nearer sphere
    for law in ("B'", "A"):  # the same configuration with the safe laws
        f2, _, _ = _pincer(chain, law, vel_limits)
        s2 = f2.evaluate(chain.kin(q), ob)
        assert s2.denominator_min == pytest.approx(sig.denominator_min)
        a2 = f2.evaluate(chain.kin(q + 0.01 * s2.dq_obs / np.abs(s2.dq_obs).max()), ob)
        assert a2.m > s2.m and a2.d_min > s2.d_min


def test_law_function_matches_formulas(vel_limits: np.ndarray) -> None:
    rng = np.random.default_rng(5)
    g = rng.normal(0, 0.05, 7)
    m, rho, kappa = 0.3, 0.38, 8.0
    xi, eps = (m - rho) / rho, np.log(m / rho)
    big = np.full(7, 1e9)
    for law, expect in [
        ("B'", -kappa * eps * g / (1 + abs(xi) * g @ g)),
        ("A", -kappa * eps * g / ((1 + xi) * (g @ g + 0.1**2))),
        ("L", -kappa * eps * g / (1 + xi * g @ g)),
    ]:
        dq, printed, sat = avoidance_velocity(g, m, AvoidanceParams(law=law), big)  # type: ignore[arg-type]
        np.testing.assert_allclose(dq, expect, rtol=1e-13)
        assert printed == pytest.approx(1 + xi * g @ g) and not sat
    dq, _, sat = avoidance_velocity(100 * g, 0.01, AvoidanceParams(), vel_limits)
    assert sat and np.max(np.abs(dq) / (0.5 * vel_limits)) == pytest.approx(1.0)
    unsat, _, _ = avoidance_velocity(100 * g, 0.01, AvoidanceParams(), big)
    np.testing.assert_allclose(dq / np.linalg.norm(dq), unsat / np.linalg.norm(unsat))  # uniform scaling
    assert np.all(avoidance_velocity(g, 0.38, AvoidanceParams(), big)[0] == 0.0)
    assert np.all(avoidance_velocity(g, 0.5, AvoidanceParams(), big)[0] == 0.0)  # one-sided
    with pytest.raises(ConfigError):
        avoidance_velocity(g, 0.0, AvoidanceParams(), big)
    with pytest.raises(ConfigError):
        avoidance_velocity(g, 0.1, AvoidanceParams(), -big)
