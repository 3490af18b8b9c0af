"""∂d/∂q and ∂m/∂q of the fused kernel vs central finite differences through the chain's FK."""

from __future__ import annotations

import numpy as np
from avoidance_chain import RandomChain, clear_scene

from pliant.avoidance.params import AvoidanceParams
from pliant.avoidance.signal import AvoidanceField

H = 1e-6
REL = 1e-5


def test_endpoint_jacobians_of_the_fixture_match_fd(chain: RandomChain) -> None:
    q = np.random.default_rng(0).uniform(-2, 2, 7)
    kin = chain.kin(q)
    for k in range(7):
        e = np.zeros(7)
        e[k] = H
        fd = (chain.kin(q + e).capsules.A - chain.kin(q - e).capsules.A) / (2 * H)
        np.testing.assert_allclose(fd, kin.capsules.J_A[:, :, k], atol=1e-8)
        fd_p = (chain.kin(q + e).p - chain.kin(q - e).p) / (2 * H)
        np.testing.assert_allclose(fd_p, kin.J[:3, k], atol=1e-8)


def test_distance_gradients_match_central_fd(chain: RandomChain) -> None:
    rng = np.random.default_rng(10)
    field = AvoidanceField(AvoidanceParams(self_collision=True), np.ones(7))
    checked = 0
    for trial in range(12):
        q = rng.uniform(-2, 2, 7)
        ob = clear_scene(chain, q, 1 + trial, rng)
        table = field.pair_table(chain.kin(q), ob)
        fd = np.zeros_like(table.gradient)
        for k in range(7):
            e = np.zeros(7)
            e[k] = H
            dp = field.pair_table(chain.kin(q + e), ob).distance
            dm = field.pair_table(chain.kin(q - e), ob).distance
            with np.errstate(invalid="ignore"):  # inf - inf off-pair
                fd[:, :, k] = np.where(np.isfinite(table.distance), (dp - dm) / (2 * H), 0.0)
        ok = np.isfinite(table.distance)
        err = np.linalg.norm(fd - table.gradient, axis=2)
        scale = np.linalg.norm(table.gradient, axis=2)
        assert np.all(err[ok] <= REL * scale[ok] + 1e-9), (trial, err.max())
        checked += int(ok.sum())
        assert {"sphere", "plane", "capsule", "self"} <= set(table.kinds)
    assert checked > 500


def test_metric_gradient_matches_central_fd(chain: RandomChain) -> None:
    rng = np.random.default_rng(11)
    params = AvoidanceParams(self_collision=True)
    field = AvoidanceField(params, np.ones(7))
    tested = 0
    for trial in range(40):
        q = rng.uniform(-2, 2, 7)
        ob = clear_scene(chain, q, 1 + trial % 20, rng)
        kin = chain.kin(q)
        table = field.pair_table(kin, ob)
        scale = np.where(np.array(table.kinds) == "plane", params.rho / 0.3, 1.0)
        dp = table.distance * scale[None, :]
        near_kink = np.abs(dp - params.rho) < 1e-4
        near_kink |= dp < params.d_min + 1e-4  # floored pairs keep a straight-through gradient
        if near_kink.any():
            continue
        sig = field.evaluate(kin, ob)
        fd = np.zeros(7)
        for k in range(7):
            e = np.zeros(7)
            e[k] = H
            fd[k] = (field.evaluate(chain.kin(q + e), ob).m - field.evaluate(chain.kin(q - e), ob).m) / (2 * H)
        assert np.linalg.norm(fd - sig.dm_dq) <= REL * np.linalg.norm(sig.dm_dq) + 1e-10, trial
        if np.linalg.norm(sig.dm_dq) > 1e-3:
            tested += 1
    assert tested >= 20, tested


def test_soft_saturation_gradient_matches_fd(chain: RandomChain) -> None:
    rng = np.random.default_rng(12)
    field = AvoidanceField(AvoidanceParams(saturation="soft"), np.ones(7))
    for trial in range(5):
        q = rng.uniform(-2, 2, 7)
        ob = clear_scene(chain, q, 5, rng)
        sig = field.evaluate(chain.kin(q), ob)
        fd = np.zeros(7)
        for k in range(7):
            e = np.zeros(7)
            e[k] = H
            fd[k] = (field.evaluate(chain.kin(q + e), ob).m - field.evaluate(chain.kin(q - e), ob).m) / (2 * H)
        assert np.linalg.norm(fd - sig.dm_dq) <= REL * np.linalg.norm(sig.dm_dq) + 1e-10, trial
