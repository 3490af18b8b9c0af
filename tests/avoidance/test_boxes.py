"""Oriented boxes as obstacle rows of the per-tick kernel: distances vs the geometry API (thus MuJoCo), ∂d/∂q and
∂m/∂q vs central finite differences, invalid rows, contact and penetration (docs/algorithm.md §6.1, §6.8)."""

from __future__ import annotations

import numpy as np
import pytest
from avoidance_chain import RandomChain, clear_scene

from pliant.avoidance._kernels import avoidance_kernel
from pliant.avoidance.metric import harmonic_metric
from pliant.avoidance.params import AvoidanceParams
from pliant.avoidance.signal import AvoidanceField, is_finite_signal
from pliant.errors import ConfigError
from pliant.geometry.box import capsule_box
from pliant.geometry.obstacles import Obstacles
from pliant.geometry.quaternion import quat_exp, quat_to_rotmat

H = 1e-6
REL = 1e-5
W = np.array([1.0, 1.0, 2.0, 2.0, 2.0, 2.0])


def _boxes_near(chain: RandomChain, q: np.ndarray, n: int, rng: np.random.Generator, clear: float | None):
    """n random boxes around the arm; with ``clear`` only boxes at least that far from every capsule [m]."""
    caps = chain.kin(q).capsules
    out_c, out_r, out_h = [], [], []
    for _ in range(2000):
        k = rng.integers(0, 6)
        c = caps.A[k] + rng.uniform() * (caps.B[k] - caps.A[k]) + rng.normal(0.0, 0.25, 3)
        R = quat_to_rotmat(quat_exp(rng.normal(0.0, 1.0, 3)))
        h = rng.uniform(0.02, 0.15, 3)
        d = capsule_box(caps.A, caps.B, caps.radius, [c], [R], [h]).distance
        if clear is None or d.min() > clear:
            out_c.append(c)
            out_r.append(R)
            out_h.append(h)
        if len(out_c) == n:
            break
    assert len(out_c) == n
    return np.array(out_c), np.array(out_r), np.array(out_h)


def _scene(chain: RandomChain, q: np.ndarray, n_boxes: int, rng: np.random.Generator, clear: float | None = 0.01):
    base = clear_scene(chain, q, 3, rng)
    return base.with_boxes(*_boxes_near(chain, q, n_boxes, rng, clear))


def test_box_distances_match_capsule_box(chain: RandomChain, vel_limits: np.ndarray) -> None:
    """Every capsule x box pair of the kernel equals geometry.box.capsule_box (checked against MuJoCo)."""
    rng = np.random.default_rng(20)
    field = AvoidanceField(AvoidanceParams(), vel_limits)
    n_pen = n_pairs = 0
    for trial in range(20):
        q = rng.uniform(-2, 2, 7)
        ob = _scene(chain, q, 1 + trial % 6, rng, clear=None)
        kin = chain.kin(q)
        c = kin.capsules
        ref = capsule_box(c.A, c.B, c.radius, ob.box_centers, ob.box_rotations, ob.box_half_extents).distance
        table = field.pair_table(kin, ob)
        cols = np.array(table.kinds) == "box"
        assert table.rows[-ob.n_boxes :] == tuple(range(ob.n_boxes))
        np.testing.assert_allclose(table.distance[:, cols], ref, rtol=0, atol=1e-12)
        sig = field.evaluate(kin, ob)
        others = table.distance[:, ~cols].min(axis=1)
        np.testing.assert_allclose(sig.capsule_min_distance, np.minimum(others, ref.min(axis=1)), atol=1e-12)
        if ref.min() < others.min():
            i, kind, row = sig.closest
            assert kind == "box" and ref[i, row] == pytest.approx(sig.d_min, abs=1e-12)
        assert sig.dropped == 0 and is_finite_signal(sig)
        n_pen += int(np.sum(ref < 0))
        n_pairs += ref.size
    assert n_pen > 5 and n_pairs - n_pen > 50  # penetrating and separated pairs both checked


def test_box_distance_gradients_match_central_fd(chain: RandomChain) -> None:
    rng = np.random.default_rng(21)
    field = AvoidanceField(AvoidanceParams(), np.ones(7))
    checked = 0
    for _ in range(10):
        q = rng.uniform(-2, 2, 7)
        ob = _scene(chain, q, 4, rng)
        table = field.pair_table(chain.kin(q), ob)
        cols = np.array(table.kinds) == "box"
        fd = np.zeros_like(table.gradient)
        for k in range(7):
            e = np.zeros(7)
            e[k] = H
            dp = field.pair_table(chain.kin(q + e), ob).distance
            dm = field.pair_table(chain.kin(q - e), ob).distance
            fd[:, :, k] = (dp - dm) / (2 * H)
        err = np.linalg.norm(fd - table.gradient, axis=2)[:, cols]
        scale = np.linalg.norm(table.gradient, axis=2)[:, cols]
        assert np.all(err <= REL * scale + 1e-9), err.max()
        assert np.all(scale > 0.0)  # every capsule's witness moves with some joint
        checked += int(cols.sum()) * 6
    assert checked >= 200


def test_metric_gradient_with_boxes_matches_central_fd(chain: RandomChain) -> None:
    rng = np.random.default_rng(22)
    params = AvoidanceParams()
    field = AvoidanceField(params, np.ones(7))
    tested = 0
    for trial in range(30):
        q = rng.uniform(-2, 2, 7)
        ob = _scene(chain, q, 1 + trial % 5, rng)
        kin = chain.kin(q)
        table = field.pair_table(kin, ob)
        scale = np.where(np.array(table.kinds) == "plane", params.rho / 0.3, 1.0)
        dp = table.distance * scale[None, :]
        if (np.abs(dp - params.rho) < 1e-4).any() or (dp < params.d_min + 1e-4).any():
            continue  # saturation kink or floor: m is not differentiable there
        box_cols = np.array(table.kinds) == "box"
        if not (table.distance[:, box_cols] < params.rho).any():
            continue  # the boxes would not enter m
        sig = field.evaluate(kin, ob)
        fd = np.zeros(7)
        for k in range(7):
            e = np.zeros(7)
            e[k] = H
            fd[k] = (field.evaluate(chain.kin(q + e), ob).m - field.evaluate(chain.kin(q - e), ob).m) / (2 * H)
        assert np.linalg.norm(fd - sig.dm_dq) <= REL * np.linalg.norm(sig.dm_dq) + 1e-10, trial
        # and the boxes' share of ∂m/∂q is not zero: without them m and its gradient differ
        without = field.evaluate(kin, ob.with_boxes(np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros((0, 3))))
        assert np.linalg.norm(without.dm_dq - sig.dm_dq) > 1e-6
        tested += 1
    assert tested >= 15, tested


def _bad_rotation(kind: str) -> np.ndarray:
    R = np.eye(3)
    if kind == "nan":
        R[1, 2] = np.nan
    elif kind == "scaled":
        R = 1.01 * R
    elif kind == "sheared":
        R[0, 1] = 1e-3
    elif kind == "reflection":
        R[2, 2] = -1.0
    elif kind == "zero":
        R = np.zeros((3, 3))
    return R


def test_invalid_box_rows_are_dropped_counted_and_match_sanitized(chain: RandomChain, vel_limits: np.ndarray) -> None:
    rng = np.random.default_rng(23)
    q = rng.uniform(-2, 2, 7)
    kin = chain.kin(q)
    good = _scene(chain, q, 3, rng)
    field = AvoidanceField(AvoidanceParams(), vel_limits)
    ref = field.evaluate(kin, good)
    c, R, h = good.box_centers, good.box_rotations, good.box_half_extents
    near = kin.capsules.A[3]  # a bad row on the arm: it would dominate m if it were used
    bad_c = [near, [np.nan, 0.0, 0.0], near, near, near, near, near, near, near]
    bad_r = [_bad_rotation(k) for k in ("nan", "none", "scaled", "sheared", "reflection", "zero", "none", "none")]
    bad_r.append(np.eye(3))
    bad_h = [[0.1] * 3] * 6 + [[0.1, -0.01, 0.1], [0.1, np.inf, 0.1], [0.1, 0.1, np.nan]]
    bad = good.with_boxes(
        np.vstack([c[:1], bad_c, c[1:]]), np.vstack([R[:1], bad_r, R[1:]]), np.vstack([h[:1], bad_h, h[1:]])
    )
    clean, dropped = bad.sanitized()
    assert dropped == 9 and clean.n_boxes == 3
    np.testing.assert_array_equal(clean.box_centers, good.box_centers)
    sig = field.evaluate(kin, bad)
    assert sig.dropped == 9 and is_finite_signal(sig)
    assert sig.m == ref.m
    np.testing.assert_array_equal(sig.dm_dq, ref.dm_dq)
    np.testing.assert_array_equal(sig.capsule_min_distance, ref.capsule_min_distance)
    i, kind, row = ref.closest  # rows keep their index: good rows 1, 2 sit after the 9 bad ones
    assert sig.closest == (i, kind, row if kind != "box" or row == 0 else row + 9)


def test_box_contact_iff_a_distance_is_not_positive(chain: RandomChain, vel_limits: np.ndarray) -> None:
    """A box moved onto a capsule: the unfloored metric on the kernel's distances is > 0 exactly while every
    distance is > 0, and the kernel's contact flag says the same."""
    rng = np.random.default_rng(24)
    q = rng.uniform(-2, 2, 7)
    kin = chain.kin(q)
    c = kin.capsules
    field = AvoidanceField(AvoidanceParams(), vel_limits)
    R = quat_to_rotmat(quat_exp(rng.normal(0.0, 1.0, 3)))
    h = np.array([0.05, 0.08, 0.03])
    target = 0.5 * (c.A[3] + c.B[3])
    away = np.cross(c.B[3] - c.A[3], rng.normal(size=3))
    away /= np.linalg.norm(away)
    seen = set()
    for s in np.linspace(0.6, -0.1, 36):
        ob = Obstacles().with_boxes([target + s * away], [R], [h])
        table = field.pair_table(kin, ob)
        m, _ = harmonic_metric(table.distance, W)
        all_pos = bool(np.all(table.distance > 0.0))
        assert (m > 0.0) == all_pos
        sig = field.evaluate(kin, ob)
        assert sig.contact == (not all_pos) and sig.m > 0.0 and is_finite_signal(sig)
        seen.add(all_pos)
    assert seen == {True, False}


@pytest.mark.parametrize("law", ["B'", "A", "L"])
def test_capsule_inside_a_box_is_negative_with_a_finite_gradient(
    chain: RandomChain, vel_limits: np.ndarray, law: str
) -> None:
    q = np.array([0.3, -0.6, 0.4, 1.1, -0.2, 0.5, 0.1])
    kin = chain.kin(q)
    c = kin.capsules
    k = 2
    axis = c.B[k] - c.A[k]
    length = float(np.linalg.norm(axis))
    # a box whose x axis is the capsule's, larger than the capsule in every direction: the capsule is inside
    x = axis / length
    y = np.cross(x, [0.3, 0.5, 0.8])
    y /= np.linalg.norm(y)
    R = np.column_stack([x, y, np.cross(x, y)])
    h = np.array([0.5 * length + 0.2, 0.3, 0.25])
    ob = Obstacles().with_boxes([0.5 * (c.A[k] + c.B[k])], [R], [h])
    field = AvoidanceField(AvoidanceParams(law=law), vel_limits)
    table = field.pair_table(kin, ob)
    # the deepest axis point is 0.25 m below the nearest face (the z faces), so d = -0.25 - r
    assert table.distance[k, 0] == pytest.approx(-0.25 - c.radius[k], abs=1e-12)
    sig = field.evaluate(kin, ob)
    assert sig.contact and sig.d_min < 0.0 and sig.closest[1] == "box"
    assert is_finite_signal(sig) and np.all(np.isfinite(table.gradient))
    assert np.linalg.norm(sig.dm_dq) > 0.0 and np.linalg.norm(sig.dq_obs) > 0.0
    # ∂d/∂q is nᵀ J_P with n the nearest face's normal (the box's ±z axis) at a point P of the axis
    g = table.gradient[k, 0]
    ends = np.stack([sign * R[:, 2] @ J for sign in (1.0, -1.0) for J in (c.J_A[k], c.J_B[k])])
    t_fit = [np.linalg.lstsq(np.stack([ends[2 * s], ends[2 * s + 1]]).T, g, rcond=None)[0] for s in (0, 1)]
    resid = [np.linalg.norm(np.stack([ends[2 * s], ends[2 * s + 1]]).T @ t_fit[s] - g) for s in (0, 1)]
    s_best = int(np.argmin(resid))
    assert resid[s_best] < 1e-12 and t_fit[s_best].sum() == pytest.approx(1.0, abs=1e-9)
    assert np.all(t_fit[s_best] >= -1e-9)
    if law != "L":  # the safe laws raise m (docs/algorithm.md §6.5)
        assert float(np.dot(sig.dq_obs, sig.dm_dq)) > 0.0


def test_box_influence_scales_box_pairs_only(chain: RandomChain, vel_limits: np.ndarray) -> None:
    rng = np.random.default_rng(25)
    q = rng.uniform(-2, 2, 7)
    kin = chain.kin(q)
    ob = Obstacles().with_boxes(*_boxes_near(chain, q, 1, rng, clear=0.02))
    d = float(AvoidanceField(AvoidanceParams(), vel_limits).evaluate(kin, ob).d_min)
    inside = AvoidanceField(AvoidanceParams(box_influence=d + 0.05, influence=1e-3), vel_limits).evaluate(kin, ob)
    outside = AvoidanceField(AvoidanceParams(box_influence=0.5 * d, influence=1.0), vel_limits).evaluate(kin, ob)
    assert inside.m < 0.38 and np.linalg.norm(inside.dm_dq) > 0.0
    assert outside.m == 0.38 and np.all(outside.dm_dq == 0.0)
    with pytest.raises(ConfigError, match="box_influence"):
        AvoidanceParams(box_influence=0.0)
    with pytest.raises(ConfigError, match="box_influence"):
        AvoidanceParams(box_influence=float("nan"))


def test_one_kernel_signature_with_and_without_boxes(chain: RandomChain, vel_limits: np.ndarray) -> None:
    rng = np.random.default_rng(26)
    q = rng.uniform(-2, 2, 7)
    kin = chain.kin(q)
    field = AvoidanceField(AvoidanceParams(), vel_limits)
    e3, e1 = np.zeros((0, 3)), np.zeros(0)
    trusted = Obstacles.trusted(e3, e1, e3, e3, e3, e1, e3, e3, e1, None)  # the shared empty box rows
    field.evaluate(kin, Obstacles())
    first = set(avoidance_kernel.signatures)  # signatures are per process: other test files may have added some
    for ob in (trusted, _scene(chain, q, 2, rng), Obstacles.workbench()):
        field.evaluate(kin, ob)
    assert set(avoidance_kernel.signatures) == first, "boxes (or their absence) compiled another kernel signature"
